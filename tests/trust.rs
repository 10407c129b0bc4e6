//! What an adversarial user tries (issue 14): limits instead of panics and
//! unbounded work, broken pipes, damaged manifests, directories that are
//! not gearscan's, stale temporaries, foreign figures, and messages that
//! stay one line and paste back into a shell.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use gearscan::io::parquet::{read_metadata, read_table, write_table};
use gearscan::io::table::{Metadata, Values};

use crate::common::{fresh, gearscan, stdout};

const BIN: &str = env!("CARGO_BIN_EXE_gearscan");

/// Run gearscan with `args`: it must exit with 2 and say one line on
/// stderr (no panic) and nothing on stdout; returns that line.
fn refused(args: &[&str]) -> String {
    let o = gearscan().args(args).output().expect("runs");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: one line: {err}"
    );
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(
        o.stdout.is_empty(),
        "{args:?} printed before the error: {:?}",
        o.stdout
    );
    err
}

/// The names in `dir`, sorted (hidden ones included).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|it| {
            it.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A small grid (two cases, one chunk) written into `dir`.
fn small_grid(dir: &Path, extra: &[&str]) -> Vec<String> {
    grid_of("0.5:0.6:2", dir, extra)
}

/// A grid of 600 short cases in three chunks, written into `dir`.
fn three_chunks(dir: &Path, extra: &[&str]) -> Vec<String> {
    grid_of("0.5:0.6:600", dir, extra)
}

/// A grid over ω = `omega` (start:stop:count) of short cases into `dir`.
fn grid_of(omega: &str, dir: &Path, extra: &[&str]) -> Vec<String> {
    grid_args(
        &["--omega", omega, "--transient", "10", "--record", "16"],
        dir,
        extra,
    )
}

/// `gearscan grid FLAGS --quiet --out DIR EXTRA`.
fn grid_args(flags: &[&str], dir: &Path, extra: &[&str]) -> Vec<String> {
    let mut args = vec!["grid".to_string()];
    args.extend(flags.iter().map(|s| s.to_string()));
    args.extend([
        "--quiet".into(),
        "--out".into(),
        dir.to_str().unwrap().into(),
    ]);
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn run(args: &[String]) -> String {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    stdout(&a)
}

/// Wait for `child` at most `limit`; kill it (and fail) if it is still running.
fn wait_at_most(mut child: Child, limit: Duration, what: &str) -> std::process::Output {
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn thread_counts_beyond_the_cores_are_refused_at_once() {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let too_many = (8 * cores + 1).to_string();
    for args in [
        vec!["point", "--threads", "100000"],
        vec!["point", "--threads", &too_many],
        vec![
            "grid",
            "--omega",
            "0.5",
            "--threads",
            "100000",
            "--out",
            "/nonexistent/x",
        ],
        vec!["ensemble", "lorenz", "--n", "8", "--threads", "100000"],
    ] {
        let t = Instant::now();
        let err = refused(&args);
        assert!(err.contains("--threads"), "{err}");
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{args:?} took {:?}",
            t.elapsed()
        );
    }
    // The limit itself is accepted.
    let text = stdout(&[
        "point",
        "--omega",
        "0.8",
        "--record",
        "16",
        "--threads",
        &(8 * cores).to_string(),
    ]);
    assert!(text.contains("status"), "{text}");
}

/// `gearscan ... | head -c1`: the reader is gone before gearscan writes;
/// gearscan must end quietly (SIGPIPE or 0), without a panic message.
fn quiet_on_a_closed_pipe(args: &[&str]) {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader closes before anything is written
    let o = wait_at_most(child, Duration::from_secs(60), "a closed pipe");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.signal() == Some(libc_sigpipe()) || o.status.code() == Some(0),
        "{args:?}: {:?} {err}",
        o.status
    );
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "{args:?}: {err}"
    );
}

/// SIGPIPE's number on Linux.
fn libc_sigpipe() -> i32 {
    13
}

#[test]
fn broken_pipes_end_quietly() {
    let dir = fresh("pipe");
    run(&small_grid(&dir, &[]));
    let d = dir.to_str().unwrap();
    quiet_on_a_closed_pipe(&["status", d]);
    quiet_on_a_closed_pipe(&["point", "--omega", "0.8", "--record", "16"]);
    quiet_on_a_closed_pipe(&["presets"]);
    let scan = dir.join("scan");
    quiet_on_a_closed_pipe(&[
        "scan",
        "--omega",
        "0.7:0.8:3",
        "--refine",
        "off",
        "--transient",
        "10",
        "--record",
        "16",
        "--quiet",
        "--out",
        scan.to_str().unwrap(),
    ]);
    // Killed while printing, after its chunks were written: still consistent.
    let st = gearscan().arg("status").arg(&scan).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn counts_that_allocate_have_limits_even_with_force() {
    let dir = fresh("limits");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    for args in [
        vec!["ensemble", "lorenz", "--n", "10000000000"],
        vec!["ensemble", "pendulum", "--n", "100000000"],
        vec![
            "sweep",
            "--model",
            "duffing",
            "--omega",
            "0.9:1.5:100000000",
            "--force",
        ],
        vec![
            "sweep",
            "--model",
            "pendulum",
            "--omega",
            "0.5:0.8:100000000",
            "--force",
        ],
        vec![
            "scan",
            "--model",
            "duffing",
            "--omega",
            "0.9:1.5:61",
            "--line",
            "gamma",
            "--values",
            "0.1:1:100000000",
            "--force",
            "--out",
            o,
        ],
        vec![
            "scan",
            "--omega",
            "0.7:0.8:3",
            "--line",
            "f_p",
            "--values",
            "0.1:1:1000000000",
            "--force",
            "--out",
            o,
        ],
        vec![
            "grid",
            "--omega",
            "0.1:1:1000000",
            "--fp",
            "0:1:1000000",
            "--force",
            "--out",
            o,
        ],
        vec![
            "grid",
            "--model",
            "duffing",
            "--omega",
            "0.1:1:1000000",
            "--axis",
            "gamma=0:1:100000",
            "--force",
            "--out",
            o,
        ],
        vec![
            "bifurcation",
            "--omega",
            "0.1:1:10000000",
            "--force",
            "--out",
            o,
        ],
        vec![
            "basin",
            "--omega",
            "0.78",
            "--x0",
            "-3:6:3000",
            "--v0",
            "-3:3:3000",
            "--force",
            "--out",
            o,
        ],
    ] {
        let t = Instant::now();
        let err = refused(&args);
        assert!(err.contains("limit"), "{args:?}: {err}");
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{args:?} took {:?}",
            t.elapsed()
        );
    }
    assert!(!out.exists(), "nothing written");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_dry_run_of_a_trillion_cases_is_estimated_without_building_them() {
    let t = Instant::now();
    let child = Command::new(BIN)
        .args([
            "grid",
            "--omega",
            "0.1:1:1000000",
            "--fp",
            "0:1:1000000",
            "--force",
            "--dry-run",
            "--threads",
            "1",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = wait_at_most(child, Duration::from_secs(30), "the dry run");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("1000000000000 cases"), "{text}");
    assert!(text.contains("estimated run time"), "{text}");
    // It says that the run itself would be refused.
    assert!(text.contains("a run would be refused"), "{text}");
    assert!(t.elapsed() < Duration::from_secs(30));
}

/// A manifest that cannot be right is reported, not counted, and `status`
/// exits non-zero; `--resume` refuses the directory.
#[test]
fn damaged_manifests_are_reported_not_counted() {
    let dir = fresh("damaged");
    let grid = small_grid(&dir, &[]);
    run(&grid);
    let manifest = dir.join("manifest-shard-000-of-001.json");
    let good = std::fs::read_to_string(&manifest).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    for (key, bad) in [
        ("shards", serde_json::json!(0)),
        ("finished", serde_json::json!([0, 5, 40])),
        ("shard", serde_json::json!(3)),
        ("fingerprint", serde_json::json!("0000000000000000")),
    ] {
        let old = v[key].clone();
        v[key] = bad;
        std::fs::write(&manifest, v.to_string()).unwrap();
        let o = gearscan().arg("status").arg(&dir).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {text} {err}");
        assert!(
            !err.contains("panicked") && err.trim_end().lines().count() == 1,
            "{err}"
        );
        assert!(text.contains("damaged:"), "{key}: {text}");
        assert!(
            text.contains("(0.0%)") && !text.contains("complete"),
            "{key}: {text}"
        );
        let mut resume = grid.clone();
        resume.push("--resume".into());
        let a: Vec<&str> = resume.iter().map(String::as_str).collect();
        refused(&a);
        v[key] = old;
    }
    std::fs::write(&manifest, good).unwrap();
    let text = stdout(&["status", dir.to_str().unwrap()]);
    assert!(text.contains("(100.0%): complete"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_with_hidden_entries_is_not_empty() {
    let dir = fresh("hidden");
    let git = dir.join("repo");
    std::fs::create_dir_all(git.join(".git")).unwrap();
    let env = dir.join("env");
    std::fs::create_dir_all(&env).unwrap();
    std::fs::write(env.join(".env"), "SECRET=1\n").unwrap();
    for d in [&git, &env] {
        let before = names(d);
        let o = d.to_str().unwrap();
        for args in [
            vec!["grid", "--omega", "0.5", "--out", o],
            vec!["sweep", "--omega", "0.5:0.6:2", "--out", o],
            vec!["scan", "--omega", "0.5:0.6:2", "--out", o],
            vec!["scan", "--omega", "0.5:0.6:2", "--out", o, "--resume"],
            vec!["scan", "--omega", "0.5:0.6:2", "--out", o, "--shard", "1/2"],
        ] {
            let err = refused(&args);
            assert!(err.contains("not empty"), "{args:?}: {err}");
        }
        assert_eq!(names(d), before, "left as it was");
    }
    assert_eq!(
        std::fs::read_to_string(env.join(".env")).unwrap(),
        "SECRET=1\n"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_refuses_a_directory_with_files_gearscan_did_not_write() {
    let dir = fresh("foreign");
    let scan = dir.join("scan");
    let grid = small_grid(&scan, &[]);
    run(&grid);
    // A copied scenario.json beside a user's notes.
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(scan.join("scenario.json"), copy.join("scenario.json")).unwrap();
    std::fs::write(copy.join("notes.txt"), "mine").unwrap();
    let mut resume = small_grid(&copy, &["--resume"]);
    let a: Vec<&str> = resume.iter().map(String::as_str).collect();
    let err = refused(&a);
    assert!(err.contains("notes.txt"), "{err}");
    assert_eq!(names(&copy), ["notes.txt", "scenario.json"]);
    // Anything foreign in the scan's own folders too.
    for foreign in [
        "notes.txt",
        "cases/notes.txt",
        "strobe/extra.parquet",
        "mine/a",
    ] {
        let p = scan.join(foreign);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, "mine").unwrap();
        resume = small_grid(&scan, &["--resume"]);
        let a: Vec<&str> = resume.iter().map(String::as_str).collect();
        let err = refused(&a);
        assert!(err.contains("did not write"), "{foreign}: {err}");
        std::fs::remove_file(&p).unwrap();
    }
    std::fs::remove_dir(scan.join("mine")).unwrap();
    // Without them it resumes (nothing left to do).
    resume = small_grid(&scan, &["--resume"]);
    let text = run(&resume);
    assert!(text.contains("1 of 1 finished"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The pid of a process that has ended.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

#[test]
fn stale_temporaries_of_dead_processes_are_cleaned() {
    let dir = fresh("stale");
    let grid = small_grid(&dir, &[]);
    run(&grid);
    let dead = dead_pid();
    let me = std::process::id();
    let stale = [
        format!(".manifest-shard-000-of-001.json.{dead}.tmp"),
        format!(".scenario.json.{dead}.tmp"),
        format!("cases/.chunk-000000.parquet.{dead}.tmp"),
        "strobe/.chunk-000000.parquet.tmp".to_string(),
    ];
    // A running process's temporary, and another host's, are kept.
    let live = [
        format!("cases/.chunk-000000.parquet.{me}.tmp"),
        format!("strobe/.chunk-000000.parquet.{dead}@some-other-host.tmp"),
    ];
    for f in stale.iter().chain(&live) {
        std::fs::write(dir.join(f), "half a file").unwrap();
    }
    let text = run(&small_grid(&dir, &["--resume"]));
    assert!(text.contains("1 of 1 finished"), "{text}");
    for f in &stale {
        assert!(!dir.join(f).exists(), "{f} is still there");
    }
    for f in &live {
        assert!(dir.join(f).exists(), "{f} was removed");
    }
    // A directory holding only a dead process's temporary scenario.json
    // (killed while setting it up) is claimed.
    let other = fresh("stale-setup");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join(format!(".scenario.json.{dead}.tmp")), "{").unwrap();
    run(&small_grid(&other, &[]));
    assert!(other.join("scenario.json").is_file());
    assert!(
        !names(&other).iter().any(|n| n.ends_with(".tmp")),
        "{:?}",
        names(&other)
    );
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&other).unwrap();
}

/// A one-line sweep with its tables, for the plot tests.
fn small_sweep(dir: &Path) {
    stdout(&[
        "sweep",
        "--omega",
        "0.5:0.9:9",
        "--transient",
        "10",
        "--record",
        "16",
        "--refine",
        "off",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
}

#[test]
fn plot_never_overwrites_a_foreign_file_nor_leaves_an_empty_folder() {
    let dir = fresh("plot-foreign");
    small_sweep(&dir);
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).unwrap();
    std::fs::write(plots.join("bifurcation.png"), "my own figure").unwrap();
    let err = refused(&["plot", dir.to_str().unwrap()]);
    assert!(err.contains("bifurcation.png"), "{err}");
    assert_eq!(
        std::fs::read_to_string(plots.join("bifurcation.png")).unwrap(),
        "my own figure"
    );
    // Its own figures it replaces.
    std::fs::remove_file(plots.join("bifurcation.png")).unwrap();
    stdout(&["plot", dir.to_str().unwrap()]);
    let text = stdout(&["plot", dir.to_str().unwrap()]);
    assert!(text.contains("bifurcation.png"), "{text}");
    // A failure leaves no empty plots/ folder behind.
    let only_windows = fresh("plot-nothing");
    std::fs::create_dir_all(only_windows.join("windows")).unwrap();
    for f in std::fs::read_dir(dir.join("windows")).unwrap().flatten() {
        std::fs::copy(f.path(), only_windows.join("windows").join(f.file_name())).unwrap();
    }
    refused(&["plot", only_windows.to_str().unwrap()]);
    assert_eq!(names(&only_windows), ["windows"]);
    let elsewhere = only_windows.join("figs");
    refused(&[
        "plot",
        only_windows.to_str().unwrap(),
        "--out",
        elsewhere.to_str().unwrap(),
    ]);
    assert!(!elsewhere.exists());
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&only_windows).unwrap();
}

/// Rewrite the `F64` columns `cols` of `table` in `dir` (one file) with
/// alternating ±`v`.
fn overwrite(dir: &Path, table: &str, cols: &[&str], v: f64) {
    let mut t = read_table(dir, table).unwrap();
    for c in &mut t {
        if let (true, Values::F64(x)) = (cols.contains(&c.name.as_str()), &mut c.values) {
            for (i, y) in x.iter_mut().enumerate() {
                *y = if i % 2 == 0 { v } else { -v };
            }
        }
    }
    let kv = read_metadata(dir, table).unwrap();
    let scenario = kv
        .iter()
        .find(|(k, _)| k == "gearscan.scenario")
        .unwrap()
        .1
        .clone();
    let files: Vec<PathBuf> = std::fs::read_dir(dir.join(table))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(files.len(), 1);
    let part = files[0].file_stem().unwrap().to_str().unwrap().to_string();
    let meta = Metadata {
        scenario_json: scenario,
        harmonics: 3,
        labels: Vec::new(),
    };
    write_table(dir, table, &part, &t, &meta).unwrap();
}

#[test]
fn plot_draws_values_near_the_largest_double_without_hanging() {
    let dir = fresh("plot-huge");
    small_sweep(&dir);
    overwrite(
        &dir,
        "cases",
        &["x_rms", "x_mean", "x_min", "x_max"],
        1.7e308,
    );
    overwrite(&dir, "strobe", &["x", "v"], 1.7e308);
    let child = Command::new(BIN)
        .arg("plot")
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = wait_at_most(child, Duration::from_secs(30), "plot of ±1.7e308");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("plots/response.png").is_file());
    assert!(dir.join("plots/bifurcation.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The `resume with `…`` command of an interrupted run, run again by a
/// shell, resumes it: the quoting survives spaces, quotes and newlines.
#[test]
fn the_printed_resume_command_pastes_back_into_a_shell() {
    let dir = fresh("quote");
    std::fs::create_dir_all(&dir).unwrap();
    let toml = dir.join("scan.toml");
    std::fs::write(
        &toml,
        "name = \"quote\"\nparams = \"paper-light\"\nchunk_size = 1\n[sweep]\nomega = \
         \"0.72:0.84:5\"\nline = \"f_p\"\nvalues = \"0.15:0.19:24\"\nrefine = false\n\
         [integration]\ntransient = 60\nrecord = 64\n",
    )
    .unwrap();
    let out = dir.join("my out's\nresults");
    let mut child = Command::new(BIN)
        .arg("scan")
        .arg(&toml)
        .arg("--threads")
        .arg("1")
        .arg("--quiet")
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !out.join("manifest-shard-000-of-001.json").exists() {
        assert!(child.try_wait().unwrap().is_none(), "finished too soon");
        assert!(t.elapsed() < Duration::from_secs(60), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let o = wait_at_most(child, Duration::from_secs(60), "the interrupted run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    let cmd = err
        .split_once("resume with `")
        .and_then(|(_, r)| r.rsplit_once('`'))
        .map(|(c, _)| c.to_string())
        .unwrap_or_else(|| panic!("no command in {err}"));
    let o = Command::new("bash").arg("-c").arg(&cmd).output().unwrap();
    assert!(
        o.status.success(),
        "{cmd}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = stdout(&["status", out.to_str().unwrap()]);
    assert!(
        text.contains("24 of 24 chunks") && text.contains("complete"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn control_characters_in_names_and_paths_stay_escaped_on_one_line() {
    let dir = fresh("controls");
    std::fs::create_dir_all(&dir).unwrap();
    let toml = dir.join("evil.toml");
    std::fs::write(
        &toml,
        "name = \"two\\nlines\\u001b[2J\"\n[sweep]\nomega = \"0.5:0.6:2\"\nrefine = false\n\
         [integration]\ntransient = 10\nrecord = 16\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    stdout(&["scan", toml.to_str().unwrap(), "--quiet", "--out", o]);
    // Another scenario into that directory: the error names the old one.
    let err = refused(&["scan", "--omega", "0.5:0.7:2", "--out", o]);
    assert!(err.contains("two\\nlines\\u{1b}[2J"), "{err}");
    assert!(!err.contains('\u{1b}'), "{err}");
    let text = stdout(&["status", o]);
    assert!(
        !text.contains('\u{1b}') && text.contains("two\\nlines"),
        "{text}"
    );
    // A path and a parameter name with a newline.
    let odd = dir.join("a\nb");
    std::fs::create_dir_all(&odd).unwrap();
    std::fs::write(odd.join("x"), "x").unwrap();
    let err = refused(&["grid", "--omega", "0.5", "--out", odd.to_str().unwrap()]);
    assert!(err.contains("a\\nb"), "{err}");
    let err = refused(&["point", "--set", "k\nb1=0.3"]);
    assert!(err.contains("k\\nb1"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn basin_prints_nothing_before_an_error() {
    let dir = fresh("basin-err");
    let used = dir.join("used");
    std::fs::create_dir_all(&used).unwrap();
    std::fs::write(used.join("notes.txt"), "mine").unwrap();
    let fresh_out = dir.join("new");
    for args in [
        vec!["basin", "--omega", "0.78", "--out", used.to_str().unwrap()],
        vec![
            "basin",
            "--omega",
            "0.78",
            "--x0",
            "-3:6:0",
            "--out",
            fresh_out.to_str().unwrap(),
        ],
        vec![
            "basin",
            "--omega",
            "0.78",
            "--x0",
            "-3:6:3000",
            "--v0",
            "-3:3:3000",
            "--force",
            "--out",
            fresh_out.to_str().unwrap(),
        ],
        vec![
            "basin",
            "--omega",
            "0.78",
            "--rounds",
            "0",
            "--out",
            fresh_out.to_str().unwrap(),
        ],
        vec![
            "basin",
            "--omega",
            "0.78",
            "--out",
            "/proc/gearscan-unwritable",
        ],
    ] {
        refused(&args);
    }
    assert!(!fresh_out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The bar (on a terminal, here `script`'s) shows its rate as `N cases/s`
/// with thousands separators, not `1,187.3612/s`.
#[test]
fn the_progress_bar_shows_whole_cases_per_second() {
    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("skipped: no `script` to give gearscan a terminal");
        return;
    }
    let dir = fresh("bar");
    let cmd = format!(
        "{BIN} grid --omega 0.3:0.9:48 --transient 100 --record 64 --threads 1 --out '{}'",
        dir.display()
    );
    let o = Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    let rates: Vec<&str> = text
        .split("/48 cases  ")
        .skip(1)
        .filter_map(|r| r.split_once("  ETA").map(|(rate, _)| rate))
        .collect();
    assert!(!rates.is_empty(), "no bar drawn: {text:?}");
    for r in rates {
        let n = r
            .strip_suffix(" cases/s")
            .unwrap_or_else(|| panic!("{r:?} in {text:?}"));
        assert!(
            !n.is_empty() && n.chars().all(|c| c.is_ascii_digit() || c == ','),
            "{r:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scenario_range_tables_and_lines_are_checked() {
    let dir = fresh("ranges");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("step.toml");
    std::fs::write(
        &file,
        "[sweep]\nomega = { start = 0.5, stop = 0.6, count = 3, step = 1 }\n",
    )
    .unwrap();
    let err = refused(&["scan", file.to_str().unwrap(), "--dry-run"]);
    assert!(err.contains("unknown key `step`"), "{err}");
    std::fs::write(
        &file,
        "[sweep]\nomega = { lo = 0.5, hi = 0.6, count = 3 }\n",
    )
    .unwrap();
    let err = refused(&["scan", file.to_str().unwrap(), "--dry-run"]);
    assert!(err.contains("unknown key"), "{err}");
    // Every model sweeps ω: a line across ω is refused.
    for model in ["gear", "duffing", "pendulum"] {
        for cmd in ["sweep", "scan"] {
            let err = refused(&[
                cmd,
                "--model",
                model,
                "--omega",
                "0.5:0.6:3",
                "--line",
                "omega",
                "--values",
                "1:2:2",
                "--dry-run",
            ]);
            assert!(err.contains("--line"), "{model} {cmd}: {err}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A grid that runs for a few seconds on one thread, into `dir`.
fn long_grid(dir: &Path, count: u32, extra: &[&str]) -> Vec<String> {
    let omega = format!("0.5:0.9:{count}");
    let flags = [
        "--omega",
        &omega,
        "--transient",
        "100",
        "--record",
        "32",
        "--threads",
        "1",
    ];
    grid_args(&flags, dir, extra)
}

fn spawn(args: &[String]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn one_writer_per_directory() {
    let dir = fresh("writers");
    let a = spawn(&long_grid(&dir, 300, &[]));
    let pid = a.id();
    let t = Instant::now();
    while !(dir.join("scenario.json").exists() && dir.join(".gearscan.lock").exists()) {
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "the run never set up"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // While it runs: the same scan again, a resume of it, another scenario
    // and a shard of it are refused, naming the running one.
    for args in [
        long_grid(&dir, 300, &[]),
        long_grid(&dir, 300, &["--resume"]),
        long_grid(&dir, 301, &[]),
        long_grid(&dir, 300, &["--shard", "0/2"]),
    ] {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let e = refused(&a);
        assert!(e.contains(&format!("in use by gearscan pid {pid}")), "{e}");
    }
    let o = wait_at_most(a, Duration::from_secs(300), "the first run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = stdout(&["status", dir.to_str().unwrap()]);
    assert!(s.contains("complete"), "{s}");
    // Two scenarios started together: one claims the directory, the other
    // is refused in one line, and what is there is the winner's alone.
    let race = fresh("race");
    let (b, c) = (
        spawn(&long_grid(&race, 40, &[])),
        spawn(&long_grid(&race, 41, &[])),
    );
    let outs = [
        wait_at_most(b, Duration::from_secs(300), "b"),
        wait_at_most(c, Duration::from_secs(300), "c"),
    ];
    let won: Vec<bool> = outs.iter().map(|o| o.status.success()).collect();
    assert_eq!(won.iter().filter(|w| **w).count(), 1, "{won:?}");
    let lost = &outs[won.iter().position(|w| !w).unwrap()];
    assert_eq!(lost.status.code(), Some(2));
    let e = String::from_utf8_lossy(&lost.stderr);
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    let winner = if won[0] { 40 } else { 41 };
    let s = stdout(&["status", race.to_str().unwrap()]);
    assert!(s.contains("complete"), "{s}");
    let cases = read_table(&race, "cases").unwrap();
    assert_eq!(cases[0].values.len(), winner);
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&race).unwrap();
}

#[test]
fn damaged_chunks_are_found_by_verify_and_redone_by_resume() {
    let (dir, reference) = (fresh("damage"), fresh("damage-ref"));
    let grid = three_chunks;
    run(&grid(&dir, &[]));
    run(&grid(&reference, &[]));
    let chunk = |t: &str, i: usize| dir.join(t).join(format!("chunk-{i:06}.parquet"));
    // Truncated, one byte flipped (same size), and swapped for another.
    let bytes = std::fs::read(chunk("cases", 0)).unwrap();
    std::fs::write(chunk("cases", 0), &bytes[..bytes.len() / 2]).unwrap();
    let mut bytes = std::fs::read(chunk("strobe", 1)).unwrap();
    let mid = bytes.len() / 3;
    bytes[mid] ^= 0x40;
    std::fs::write(chunk("strobe", 1), &bytes).unwrap();
    std::fs::copy(chunk("cases", 1), chunk("cases", 2)).unwrap();
    let o = gearscan()
        .args(["status", "--verify", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let text = String::from_utf8_lossy(&o.stdout);
    for c in 0..3 {
        assert!(text.contains(&format!("damaged: chunk {c}:")), "{text}");
    }
    assert!(text.contains("finished: 0 of 3"), "{text}");
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    let text = run(&grid(&dir, &["--resume"]));
    for c in 0..3 {
        assert!(
            text.contains(&format!("redone, found damaged: chunk {c}:")),
            "{text}"
        );
    }
    let s = stdout(&["status", "--verify", dir.to_str().unwrap()]);
    assert!(s.contains("complete"), "{s}");
    crate::common::assert_same_tables(&dir, &reference, &["cases", "strobe"]);
    // A directory another gearscan version started is resumed only when
    // asked to.
    let info = dir.join("scenario.json");
    let text = std::fs::read_to_string(&info).unwrap();
    let version = format!("\"gearscan\": \"{}\"", env!("CARGO_PKG_VERSION"));
    assert!(text.contains(&version), "{text}");
    std::fs::write(&info, text.replace(&version, "\"gearscan\": \"0.0.1\"")).unwrap();
    let resume = grid(&dir, &["--resume"]);
    let a: Vec<&str> = resume.iter().map(String::as_str).collect();
    let e = refused(&a);
    assert!(e.contains("0.0.1") && e.contains("--allow-version"), "{e}");
    run(&grid(&dir, &["--resume", "--allow-version"]));
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&reference).unwrap();
}

/// Syscalls at which the fault-injection test kills a run: every file a run
/// writes is synced, then renamed (or linked) into place.
const FAULT_CALLS: [&str; 4] = ["fsync", "rename", "linkat", "renameat"];

#[test]
fn a_run_killed_at_any_rename_or_fsync_resumes_to_the_same_tables() {
    let reference = fresh("faults-ref");
    let grid = three_chunks;
    // Count the calls of an uninterrupted run.
    let counts = crate::common::count_syscalls(&FAULT_CALLS, &grid(&reference, &[]));
    let mut kills = 0;
    for (call, n) in counts {
        for when in 1..=n {
            let dir = fresh("faults");
            crate::common::killed_at(call, when, &grid(&dir, &[]));
            kills += 1;
            let what = format!("killed at {call} #{when}");
            let resume = if dir.join("scenario.json").exists() {
                grid(&dir, &["--resume"])
            } else {
                grid(&dir, &[])
            };
            let a: Vec<&str> = resume.iter().map(String::as_str).collect();
            let text = stdout(&a);
            assert!(text.contains("3 of 3 finished"), "{what}: {text}");
            let s = stdout(&["status", "--verify", dir.to_str().unwrap()]);
            assert!(s.contains("complete"), "{what}: {s}");
            crate::common::assert_same_tables(&dir, &reference, &["cases", "strobe"]);
            for sub in ["", "cases", "strobe"] {
                let left = names(&dir.join(sub));
                assert!(
                    !left.iter().any(|n| n.ends_with(".tmp")),
                    "{what}: {left:?}"
                );
            }
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
    assert!(kills >= 20, "only {kills} calls to kill at");
    std::fs::remove_dir_all(&reference).unwrap();
}

/// A short trace, for the single-part output test.
const TRACE: [&str; 7] = [
    "trace",
    "--preset",
    "paper-light",
    "--omega",
    "0.8",
    "--periods",
    "0:2",
];

/// Every command that writes one set of tables (`trace`, `basin`,
/// `bifurcation`, `continue --out`, `ensemble --out`) locks its directory
/// before it looks whether it is empty: a directory another run holds is
/// refused naming that run, one with only a hidden entry is not empty, and
/// neither is touched.
#[test]
fn single_part_outputs_take_the_directory_lock() {
    let dir = fresh("single-part");
    let held = dir.join("held");
    std::fs::create_dir_all(&held).unwrap();
    let lock = gearscan::io::lock::lock(&held, 0, 1).unwrap();
    let hidden = dir.join("hidden");
    std::fs::create_dir_all(&hidden).unwrap();
    std::fs::write(hidden.join(".env"), "SECRET=1\n").unwrap();
    let commands = |o: &str| -> Vec<Vec<String>> {
        [
            TRACE.to_vec(),
            vec!["basin", "--omega", "0.78", "--x0", "0:1:2", "--v0", "0:1:2"],
            vec![
                "bifurcation",
                "--preset",
                "paper-light",
                "--omega",
                "0.7:0.8:3",
            ],
            vec![
                "continue",
                "--preset",
                "paper-light",
                "--omega",
                "0.6:1.0",
                "--seed",
                "0.65",
            ],
            vec!["ensemble", "pendulum", "--n", "8"],
        ]
        .into_iter()
        .map(|a| {
            let mut a: Vec<String> = a.into_iter().map(String::from).collect();
            a.extend(["--out".to_string(), o.to_string()]);
            a
        })
        .collect()
    };
    let before = (names(&held), names(&hidden));
    for args in commands(held.to_str().unwrap()) {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let err = refused(&a);
        let pid = std::process::id();
        assert!(
            err.contains(&format!("in use by gearscan pid {pid}")),
            "{a:?}: {err}"
        );
    }
    for args in commands(hidden.to_str().unwrap()) {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let err = refused(&a);
        assert!(err.contains("not empty"), "{a:?}: {err}");
    }
    assert_eq!((names(&held), names(&hidden)), before, "left as they were");
    drop(lock);
    // Released, the directory (holding only its lock file) takes a run.
    let mut args: Vec<String> = TRACE.map(String::from).to_vec();
    args.extend(["--out".to_string(), held.to_str().unwrap().to_string()]);
    let o = run(&args);
    assert!(!o.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}
