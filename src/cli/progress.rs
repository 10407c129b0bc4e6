//! Progress of a run on the terminal: a bar (indicatif) with cases done,
//! cases per second and ETA; plain periodic lines when stderr is not a
//! terminal (logs of batch jobs); nothing with `--quiet`.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use gearscan::jobs::scan::Event;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Seconds between plain progress lines.
const LOG_EVERY: Duration = Duration::from_secs(10);

/// A progress reporter for one run; `report` is the [`Event`] callback.
pub struct Progress {
    bar: Option<ProgressBar>,
    quiet: bool,
    title: String,
    total: AtomicUsize,
    done: AtomicUsize,
    start: Instant,
    last_line: Mutex<Instant>,
}

impl Progress {
    /// A bar on a terminal, lines elsewhere, silence if `quiet`.
    pub fn new(quiet: bool, title: String) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} cases  {rate}  ETA {eta}  {msg}",
                )
                .expect("a valid template")
                .with_key(
                    "rate",
                    |st: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{}", rate(st.per_sec()));
                    },
                ),
            );
            b
        });
        Progress {
            bar,
            quiet,
            // A scenario name with a newline or an escape must not reach the terminal raw.
            title: gearscan::error::escape_controls(&title).into_owned(),
            total: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            start: Instant::now(),
            last_line: Mutex::new(Instant::now()),
        }
    }

    /// Take one event.
    pub fn report(&self, e: Event) {
        match e {
            Event::Planned {
                cases,
                chunks,
                skipped_chunks,
                total_chunks,
            } => {
                self.total.store(cases, Ordering::Relaxed);
                if let Some(b) = &self.bar {
                    b.set_length(cases as u64);
                }
                if !self.quiet {
                    let skip = if skipped_chunks > 0 {
                        format!(", {skipped_chunks} already done")
                    } else {
                        String::new()
                    };
                    self.line(format!(
                        "{}: {cases} cases in {chunks} of {total_chunks} chunks{skip}",
                        self.title
                    ));
                }
            }
            Event::Case => {
                let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(b) = &self.bar {
                    b.inc(1);
                } else if !self.quiet {
                    let mut last = self.last_line.lock().expect("no panic holds the lock");
                    if last.elapsed() >= LOG_EVERY {
                        *last = Instant::now();
                        drop(last);
                        self.plain(done);
                    }
                }
            }
            Event::Chunk { id } => {
                if let Some(b) = &self.bar {
                    b.set_message(format!("chunk {id} written"));
                }
            }
        }
    }

    fn plain(&self, done: usize) {
        let total = self.total.load(Ordering::Relaxed).max(1);
        let secs = self.start.elapsed().as_secs_f64();
        let rate = done as f64 / secs.max(1e-9);
        let eta = (total.saturating_sub(done)) as f64 / rate.max(1e-9);
        self.line(format!(
            "{done}/{total} cases ({:.1}%), {rate:.0} cases/s, ETA {eta:.0} s",
            100.0 * done as f64 / total as f64
        ));
    }

    /// A line that does not tear the bar.
    fn line(&self, text: String) {
        match &self.bar {
            Some(b) => b.println(format!("gearscan: {text}")),
            None => eprintln!("gearscan: {text}"),
        }
    }

    /// Remove the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// A rate as the bar shows it: whole cases per second with thousands
/// separators, `1,187 cases/s`.
pub fn rate(per_sec: f64) -> String {
    if !per_sec.is_finite() || per_sec < 0.0 {
        return "- cases/s".into();
    }
    let digits = format!("{:.0}", per_sec);
    let mut out = String::new();
    for (i, d) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(d);
    }
    format!("{out} cases/s")
}
