//! Chunked runs into an output directory: resumable, shardable, interruptible.
//!
//! A scenario's work is cut into chunks ([`crate::plan::chunks`]: lines of a
//! sweep map, or cases of a grid) whose ids depend only on the scenario.
//! A grid without starts streams: the chains of many chunks go to the lanes
//! as one queue (on threads of their own), and the calling thread writes
//! each chunk as soon as its last case is in. Sweep maps and grids with
//! starts, whose chunks are analysed after they run, go in waves large
//! enough to keep every lane of every thread busy (a sweep's lines are
//! analysed as they finish, by workers that have run out of chains:
//! [`sweep::run_until`]), and a wave's chunks are written side by side.
//! Either way each finished chunk is written as its own Parquet files
//! (`DIR/<table>/chunk-NNNNNN.parquet`, under temporary names, then renamed)
//! and only then listed in the shard's manifest ([`crate::io::manifest`]).
//! Memory is bounded by a wave, not by the scan. A run skips the chunks
//! listed as finished (`resume`), takes only every n-th chunk (`shard i/n`), and when
//! `stop` is set discards the chunks in flight, so the directory always holds
//! whole chunks and a consistent manifest.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use crate::analysis::sweep::{self, JumpRow, WindowRow};
use crate::engine::batch::{Chain, run_until};
use crate::engine::record::CaseRecord;
use crate::error::Result;
use crate::io::compact;
use crate::io::manifest::{Open, ScanDir, ScanInfo, chunk_part as part, fingerprint};
use crate::io::schema;
use crate::jobs::{self, Summary};
use crate::lanes::WIDTH;
use crate::models::Model;
use crate::plan;
use crate::plan::lines::{self, ChainId, Line};
use crate::plan::scenario::Scenario;

/// Something a run reports while it works.
#[derive(Clone, Copy, Debug)]
pub enum Event {
    /// The plan of this run: cases and chunks to do, and those already done.
    Planned {
        cases: usize,
        chunks: usize,
        skipped_chunks: usize,
        total_chunks: usize,
    },
    /// One more case finished.
    Case,
    /// A chunk's files are in place and in the manifest.
    Chunk { id: usize },
}

/// How to run.
pub struct RunOptions<'a> {
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Continue a scan in its directory, skipping finished chunks.
    pub resume: bool,
    /// This run's shard `(i, n)`: chunks with `id % n == i`.
    pub shard: (usize, usize),
    /// Resume a directory another gearscan version started.
    pub allow_version: bool,
    /// Set from outside (a signal) to stop at the next check.
    pub stop: &'a AtomicBool,
    pub progress: &'a (dyn Fn(Event) + Sync),
}

/// What a run did.
#[derive(Debug, Default)]
pub struct RunReport {
    pub summary: Summary,
    /// Jumps and windows of the chunks written by this run.
    pub jumps: Vec<JumpRow>,
    pub windows: Vec<WindowRow>,
    pub refine_cases: usize,
    pub chunks_written: usize,
    /// Chunks finished by any shard, including this run's.
    pub chunks_finished: usize,
    pub chunks_total: usize,
    /// The run stopped early (`stop` was set).
    pub interrupted: bool,
    /// Finished chunks found damaged and done again, one line each.
    pub redone: Vec<String>,
    /// The compaction at the end of a run that completed a large scan
    /// ([`crate::io::compact::AUTO_ABOVE_CHUNKS`]).
    pub compacted: Option<Compaction>,
}

/// What the compaction at the end of a run did, or why it did not run.
#[derive(Debug)]
pub enum Compaction {
    Done(compact::Report, std::time::Duration),
    /// Other shards hold the directory: the last of them compacts it.
    Left(String),
}

/// The tables each chunk of `s` writes.
fn tables<M: Model>(s: &Scenario<M>) -> Vec<&'static str> {
    let mut t = vec!["cases", "strobe"];
    if s.sweep.is_some() {
        t.extend([schema::jumps::TABLE, "windows"]);
    }
    if s.starts > 0 {
        t.push(crate::io::schema::starts::TABLE);
    }
    t
}

fn chunk_files_exist<M: Model>(dir: &Path, s: &Scenario<M>, id: usize) -> bool {
    tables(s)
        .iter()
        .all(|t| dir.join(t).join(format!("{}.parquet", part(id))).is_file())
}

/// Run the scenario's chunks of this shard into `dir`.
pub fn run<M: Model>(s: &Scenario<M>, dir: &Path, o: &RunOptions) -> Result<RunReport> {
    s.check_memory()?;
    let start = Instant::now();
    let chunks = plan::chunks(s);
    let info = ScanInfo {
        fingerprint: fingerprint(s),
        chunks: chunks.len(),
        cases: s.cases(),
        gearscan: env!("CARGO_PKG_VERSION").into(),
        scenario: s.clone(),
    };
    let (shard, shards) = o.shard;
    let mut sd = ScanDir::open(
        dir,
        info,
        Open {
            resume: o.resume,
            shard,
            shards,
            allow_version: o.allow_version,
        },
    )?;
    let mine: Vec<usize> = (0..chunks.len()).filter(|c| c % shards == shard).collect();
    // A finished chunk whose files are missing or damaged (truncated,
    // changed, swapped) is done again, and said so.
    let mut redone = Vec::new();
    let mut todo: Vec<usize> = Vec::new();
    for &c in &mine {
        // Merged chunks were checked when the directory was opened.
        let why = if sd.finished.contains(&c) && !sd.is_merged(c) {
            sd.damage(c).or_else(|| {
                (!chunk_files_exist(dir, s, c)).then(|| "a table's file is missing".to_string())
            })
        } else {
            None
        };
        if let Some(why) = &why {
            redone.push(format!("chunk {c}: {why}"));
        }
        if why.is_some() || !sd.finished.contains(&c) {
            todo.push(c);
        }
    }
    // A killed run's temporaries were cleaned when the directory was opened
    // (those of dead processes only: [`crate::io::temp`]).
    let lines = plan::sweep_lines(s);
    let chains_of = |c: usize| -> Vec<Chain<M::Params>> {
        match &s.sweep {
            Some(sw) => lines::chains(&lines[chunks[c].clone()], sw.direction),
            None => plan::grid_chunk_chains(s, chunks[c].clone()),
        }
    };
    let cases_of = |c: usize| -> usize {
        let n: usize = chains_of(c).iter().map(|ch| ch.points.len()).sum();
        // A sweep's up- and down-case at one ω share their starts.
        let points = match &s.sweep {
            Some(sw) if sw.direction == crate::plan::range::Direction::Both => n / 2,
            _ => n,
        };
        n + points * s.starts as usize
    };
    (o.progress)(Event::Planned {
        cases: todo.iter().map(|&c| cases_of(c)).sum(),
        chunks: todo.len(),
        skipped_chunks: mine.len() - todo.len(),
        total_chunks: chunks.len(),
    });
    let model = jobs::model(s);
    let threads = if o.threads == 0 {
        rayon::current_num_threads()
    } else {
        o.threads
    };
    // Enough chains per wave to refill every lane of every thread once.
    let target = 2 * threads * WIDTH;
    let mut out = RunReport {
        chunks_total: chunks.len(),
        redone,
        ..RunReport::default()
    };
    if s.sweep.is_none() && s.starts == 0 {
        stream_grid(s, &mut sd, &todo, &chunks, &model, o, &mut out)?;
    } else {
        let mut next = 0;
        while next < todo.len() {
            let mut wave = Vec::new();
            let mut chains = Vec::new();
            while next < todo.len() && (wave.is_empty() || chains.len() < target) {
                chains.extend(chains_of(todo[next]));
                wave.push(todo[next]);
                next += 1;
            }
            let written = match &s.sweep {
                Some(sw) => {
                    let wave_lines: Vec<Line<M::Params>> = wave
                        .iter()
                        .flat_map(|&c| lines[chunks[c].clone()].iter().cloned())
                        .collect();
                    let Some(r) = sweep::run_until(
                        &model,
                        &s.settings,
                        (&wave_lines, sw.direction),
                        jobs::analysis(s),
                        o.threads,
                        o.stop,
                        &|| (o.progress)(Event::Case),
                    ) else {
                        out.interrupted = true;
                        break;
                    };
                    out.refine_cases += r.refine_cases;
                    write_sweep_wave(s, &mut sd, &wave, &chunks, r, &mut out, o)?
                }
                // A grid here has starts (without, it streams).
                None => {
                    let got = Mutex::new(Vec::new());
                    let done = run_until::<crate::lanes::Wide, _>(
                        &model,
                        &s.settings,
                        &chains,
                        o.threads,
                        &|r| {
                            got.lock().expect("no panic holds the lock").push(r);
                            (o.progress)(Event::Case);
                        },
                        o.stop,
                    );
                    if !done {
                        out.interrupted = true;
                        break;
                    }
                    let mut records = got.into_inner().expect("no panic holds the lock");
                    records.sort_by_key(|r| (r.chain, r.index));
                    let points: Vec<crate::analysis::starts::Point<M::Params>> = records
                        .iter()
                        .map(|r| crate::analysis::starts::Point {
                            params: r.params.clone(),
                            anchors: vec![r],
                        })
                        .collect();
                    let Some(found) = crate::analysis::starts::run(
                        &model,
                        &s.settings,
                        &points,
                        s.starts,
                        o.threads,
                        o.stop,
                        &|| (o.progress)(Event::Case),
                    ) else {
                        out.interrupted = true;
                        break;
                    };
                    write_grid_wave(s, &mut sd, &wave, &chunks, (records, found), &mut out, o)?
                }
            };
            out.chunks_written += written;
        }
    }
    out.chunks_finished = sd.finished.len();
    if !out.interrupted
        && out.chunks_finished == chunks.len()
        && chunks.len() > compact::AUTO_ABOVE_CHUNKS
    {
        out.compacted = Some(compact_at_end(sd, dir)?);
    }
    out.summary.elapsed = start.elapsed();
    Ok(out)
}

/// Compact a complete scan at the end of the run that completed it. An
/// unsharded run holds the directory alone already; a shard lets its lock
/// go and takes the directory alone if no other shard runs (the last one
/// to finish compacts).
fn compact_at_end(sd: ScanDir, dir: &Path) -> Result<Compaction> {
    let o = compact::Options {
        min_cases: None,
        only_if_complete: true,
    };
    let t = Instant::now();
    if let Some(held) = sd.exclusive_lock() {
        let r = compact::compact_held(dir, held, o)?;
        return Ok(Compaction::Done(r, t.elapsed()));
    }
    drop(sd);
    match crate::io::lock::lock(dir, 0, 1) {
        Ok(held) => Ok(Compaction::Done(
            compact::compact_held(dir, &held, o)?,
            t.elapsed(),
        )),
        Err(e) => Ok(Compaction::Left(e.to_string())),
    }
}

/// Cases of a streamed grid's wave at most: its chains are built up front.
const STREAM_WAVE_CASES: usize = 1 << 16;

/// What a streamed grid hands its writer: a finished chunk's records.
type Finished<P> = (usize, Vec<CaseRecord<P>>);

/// Run a grid without starts as one stream of chunks: the chains of many
/// chunks (a wave of up to [`STREAM_WAVE_CASES`] cases, and at most half of
/// what [`Scenario::held_cases`] allows, since a wave's records may all be
/// held at once) go to the lanes as one queue, and the calling thread writes
/// each chunk and lists it in the manifest as soon as its last case is in.
/// So the lanes never wait for the slowest case of a chunk or for a chunk's files,
/// and a stopped run keeps every chunk that was finished before the stop.
fn stream_grid<M: Model>(
    s: &Scenario<M>,
    sd: &mut ScanDir,
    todo: &[usize],
    chunks: &[std::ops::Range<usize>],
    model: &M,
    o: &RunOptions,
    out: &mut RunReport,
) -> Result<()> {
    // Set by the writer when `o.stop` is (it looks every few milliseconds)
    // or when a write fails, so that the lanes stop within milliseconds.
    let halt = AtomicBool::new(false);
    let (tx, rx) = mpsc::sync_channel::<Finished<M::Params>>(2);
    let most = (s.held_cases() / 2).clamp(1, STREAM_WAVE_CASES);
    let chunk_of = |chain: u64| chunks.partition_point(|r| r.end <= chain as usize);
    let halt = &halt;
    let mut failed = None;
    std::thread::scope(|scope| {
        // The lanes run on their own thread (and rayon's) and this one
        // writes, so every file of the directory is written by the thread
        // that opened it. The lanes' thread owns `tx`: when it ends, even
        // by a panic, the writer's loop ends.
        let lanes = scope.spawn(move || {
            let mut next = 0;
            while next < todo.len() && !halt.load(Ordering::Relaxed) {
                let mut chains = Vec::new();
                // Cases still to come, by chunk, and those already in.
                let mut open = BTreeMap::new();
                while next < todo.len() && (open.is_empty() || chains.len() < most) {
                    let c = todo[next];
                    let mine = plan::grid_chunk_chains(s, chunks[c].clone());
                    let cases = mine.iter().map(|ch| ch.points.len()).sum::<usize>();
                    open.insert(c, (cases, Vec::new()));
                    chains.extend(mine);
                    next += 1;
                }
                let open = Mutex::new(open);
                run_until::<crate::lanes::Wide, _>(
                    model,
                    &s.settings,
                    &chains,
                    o.threads,
                    &|r| {
                        let c = chunk_of(r.chain);
                        let done = {
                            let mut open = open.lock().expect("no panic holds the lock");
                            let (left, records) = open.get_mut(&c).expect("a chunk of this wave");
                            records.push(r);
                            *left -= 1;
                            (*left == 0).then(|| open.remove(&c).expect("just seen").1)
                        };
                        if let Some(records) = done {
                            // Fails only when the writer has stopped; then
                            // the run halts and this chunk is not finished.
                            let _ = tx.send((c, records));
                        }
                        (o.progress)(Event::Case);
                    },
                    halt,
                );
            }
        });
        loop {
            match rx.recv_timeout(Duration::from_millis(5)) {
                Ok((c, mut records)) if failed.is_none() => {
                    records.sort_by_key(|r| (r.chain, r.index));
                    match write_grid_chunk(s, sd, c, &records, &[], out, o) {
                        Ok(()) => out.chunks_written += 1,
                        Err(e) => {
                            failed = Some(e);
                            halt.store(true, Ordering::Relaxed);
                        }
                    }
                }
                // After a failure the rest is drained, unwritten.
                Ok(_) | Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if o.stop.load(Ordering::Relaxed) {
                halt.store(true, Ordering::Relaxed);
            }
        }
        lanes.join().expect("the lanes do not panic");
    });
    if let Some(e) = failed {
        return Err(e);
    }
    // Chunks left undone mean a stop.
    out.interrupted = out.chunks_written < todo.len();
    Ok(())
}

fn in_lines(chain: u64, lines: &std::ops::Range<usize>) -> bool {
    lines.contains(&(ChainId(chain).line() as usize))
}

fn write_sweep_wave<M: Model>(
    s: &Scenario<M>,
    sd: &mut ScanDir,
    wave: &[usize],
    chunks: &[std::ops::Range<usize>],
    r: sweep::SweepResult<M::Params>,
    out: &mut RunReport,
    o: &RunOptions,
) -> Result<usize> {
    let mut pieces: Vec<sweep::SweepResult<M::Params>> = wave
        .iter()
        .map(|&c| {
            let lr = &chunks[c];
            let mine = |x: &CaseRecord<M::Params>| in_lines(x.chain, lr);
            sweep::SweepResult {
                records: r.records.iter().filter(|x| mine(x)).cloned().collect(),
                attractors: r
                    .records
                    .iter()
                    .zip(&r.attractors)
                    .filter(|(x, _)| mine(x))
                    .map(|(_, a)| *a)
                    .collect(),
                jumps: r
                    .jumps
                    .iter()
                    .filter(|j| lr.contains(&(j.line as usize)))
                    .cloned()
                    .collect(),
                windows: r
                    .windows
                    .iter()
                    .filter(|w| lr.contains(&(w.line as usize)))
                    .cloned()
                    .collect(),
                starts: r
                    .starts
                    .iter()
                    .filter(|st| lr.contains(&(st.group as usize)))
                    .cloned()
                    .collect(),
                refine_cases: 0,
            }
        })
        .collect();
    // The whole wave's lines are continued side by side; each chunk's
    // branches are numbered from its own base.
    let mut parts: Vec<_> = pieces
        .iter_mut()
        .zip(wave)
        .map(|(p, &c)| (&p.records[..], &mut p.jumps[..], (c as u32) << 16))
        .collect();
    let orbits = jobs::continuation::of_sweep(s, &mut parts, o.threads)?;
    let written = side_by_side(o.threads, wave, &pieces, |k, c, piece| {
        let orbit = orbits.as_ref().map(|v| &v[k]);
        jobs::write_sweep_part(&sd.dir, &part(c), s, piece, orbit)
    });
    for ((&c, piece), files) in wave.iter().zip(pieces).zip(written) {
        let files = files?;
        sd.finish(c, &files)?;
        piece.records.iter().for_each(|x| out.summary.add(x));
        out.summary.starts += piece.starts.len();
        out.summary.files.extend(files);
        out.jumps.extend(piece.jumps);
        out.windows.extend(piece.windows);
        (o.progress)(Event::Chunk { id: c });
    }
    Ok(wave.len())
}

/// The files of a wave's chunks (`wave[k]`, its part `parts[k]`), written
/// by `write(k, chunk, part)` side by side on `threads` threads (encoding
/// and syncing them took a third of a second of the default scan on one
/// core). The caller lists them in the manifest in order, up to the first
/// that failed.
fn side_by_side<T: Sync>(
    threads: usize,
    wave: &[usize],
    parts: &[T],
    write: impl Fn(usize, usize, &T) -> Result<Vec<std::path::PathBuf>> + Sync,
) -> Vec<Result<Vec<std::path::PathBuf>>> {
    use rayon::prelude::*;
    crate::engine::batch::pool(threads).install(|| {
        (wave, parts)
            .into_par_iter()
            .enumerate()
            .map(|(k, (&c, part))| write(k, c, part))
            .collect()
    })
}

/// A grid wave's records and, with starts, what each record's starts found.
type GridWave<P> = (
    Vec<CaseRecord<P>>,
    Vec<crate::analysis::starts::PointStarts<P>>,
);

fn write_grid_wave<M: Model>(
    s: &Scenario<M>,
    sd: &mut ScanDir,
    wave: &[usize],
    chunks: &[std::ops::Range<usize>],
    (records, found): GridWave<M::Params>,
    out: &mut RunReport,
    o: &RunOptions,
) -> Result<usize> {
    // Each record (and what its starts found, if they ran) to its chunk,
    // moved, not copied: memory is bounded by one wave.
    let mut parts: Vec<GridWave<M::Params>> = wave.iter().map(|_| Default::default()).collect();
    let mut found = found.into_iter();
    for r in records {
        let c = chunks.partition_point(|x| x.end <= r.chain as usize);
        let k = wave
            .iter()
            .position(|&w| w == c)
            .expect("a chunk of this wave");
        parts[k].1.extend(found.next());
        parts[k].0.push(r);
    }
    let written = side_by_side(o.threads, wave, &parts, |_, c, (mine, found)| {
        jobs::write_grid_part(&sd.dir, &part(c), s, mine, found)
    });
    for ((&c, (mine, found)), files) in wave.iter().zip(&parts).zip(written) {
        finish_grid_chunk(sd, c, mine, found, files?, out, o)?;
    }
    Ok(wave.len())
}

/// Write grid chunk `c` (its records in order, with what their starts
/// found), list it in the manifest and count it in the report.
fn write_grid_chunk<M: Model>(
    s: &Scenario<M>,
    sd: &mut ScanDir,
    c: usize,
    records: &[CaseRecord<M::Params>],
    found: &[crate::analysis::starts::PointStarts<M::Params>],
    out: &mut RunReport,
    o: &RunOptions,
) -> Result<()> {
    let files = jobs::write_grid_part(&sd.dir, &part(c), s, records, found)?;
    finish_grid_chunk(sd, c, records, found, files, out, o)
}

/// List grid chunk `c`, whose `files` are written, in the manifest and
/// count it in the report.
fn finish_grid_chunk<P>(
    sd: &mut ScanDir,
    c: usize,
    records: &[CaseRecord<P>],
    found: &[crate::analysis::starts::PointStarts<P>],
    files: Vec<std::path::PathBuf>,
    out: &mut RunReport,
    o: &RunOptions,
) -> Result<()> {
    sd.finish(c, &files)?;
    records.iter().for_each(|x| out.summary.add(x));
    out.summary.starts += found.iter().map(|f| f.starts.len()).sum::<usize>();
    out.summary.files.extend(files);
    (o.progress)(Event::Chunk { id: c });
    Ok(())
}

/// The number of chunks of shard `(i, n)` among `total`, without listing
/// them (0 for a shard that is none, `n == 0` or `i >= n`).
pub fn shard_chunk_count(total: usize, (i, n): (usize, usize)) -> usize {
    if n == 0 || i >= n || i >= total {
        return 0;
    }
    (total - i).div_ceil(n)
}

/// Chunks of shard `(i, n)` among `total`.
pub fn shard_chunks(total: usize, (i, n): (usize, usize)) -> BTreeSet<usize> {
    (0..total).filter(|c| c % n == i).collect()
}
