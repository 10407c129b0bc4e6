//! Overnight runs: kill -9 at several points and resume, Ctrl-C, shards
//! writing into one directory, and the Slurm array script: every way must end
//! with the tables of one uninterrupted run.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{assert_same_tables, check_tables, fresh, table_rows};

const BIN: &str = env!("CARGO_BIN_EXE_gearscan");

/// 24 lines of 5 ω, both directions: three waves of eight chunks on one thread.
const SCENARIO: &str = r#"
name = "resume-test"
params = "paper-light"
chunk_size = 1
[sweep]
omega = "0.72:0.84:5"
line = "f_p"
values = "0.15:0.19:24"
[integration]
transient = 60
record = 64
"#;

/// A fresh directory holding `scan.toml`, the [`SCENARIO`].
fn workdir(name: &str) -> PathBuf {
    let d = fresh(&format!("resume-{name}"));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("scan.toml"), SCENARIO).unwrap();
    d
}

fn scan(dir: &Path, out: &str, extra: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.arg("scan")
        .arg(dir.join("scan.toml"))
        .args([
            "--out",
            dir.join(out).to_str().unwrap(),
            "--threads",
            "1",
            "--quiet",
        ])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

fn run_ok(mut c: Command) {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Chunks the manifests of `out` list.
fn finished(out: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(out) else {
        return 0;
    };
    entries
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with("manifest-shard-")
        })
        .filter_map(|e| std::fs::read_to_string(e.path()).ok())
        .filter_map(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .map(|v| v["finished"].as_array().map_or(0, |a| a.len()))
        .sum()
}

fn wait_for_chunks(child: &mut Child, out: &Path, k: usize) {
    let t = Instant::now();
    while finished(out) < k {
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before {k} chunks"
        );
        assert!(t.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The tables a scan writes.
const TABLES: [&str; 4] = ["cases", "strobe", "jumps", "windows"];

/// `a` and `b` hold the same rows in each of [`TABLES`].
fn same_tables(a: &Path, b: &Path) {
    assert_same_tables(a, b, &TABLES);
}

/// Every Parquet file in a table folder is whole (readable, with its
/// columns and metadata).
fn consistent(out: &Path) {
    check_tables(out, &TABLES, None);
}

#[test]
fn kill_9_at_several_points_then_resume_gives_the_same_tables() {
    let d = workdir("kill");
    run_ok(scan(&d, "whole", &[]));
    for (n, k) in [1usize, 8, 13].into_iter().enumerate() {
        let out = format!("killed-{n}");
        let mut child = scan(&d, &out, &[]).spawn().unwrap();
        wait_for_chunks(&mut child, &d.join(&out), k);
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let status = Command::new(BIN)
            .arg("status")
            .arg(d.join(&out))
            .output()
            .unwrap();
        assert!(status.status.success());
        run_ok(scan(&d, &out, &["--resume"]));
        consistent(&d.join(&out));
        same_tables(&d.join("whole"), &d.join(&out));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Ctrl-C (SIGINT) to a running `child`, which must then exit with code
/// 130; returns its stderr.
fn interrupt(child: Child) -> String {
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(130), "{err}");
    err
}

#[test]
fn ctrl_c_stops_cleanly_and_says_how_to_resume() {
    let d = workdir("sigint");
    run_ok(scan(&d, "whole", &[]));
    let mut child = scan(&d, "int", &[]).spawn().unwrap();
    wait_for_chunks(&mut child, &d.join("int"), 1);
    let err = interrupt(child);
    assert!(
        err.contains("resume with") && err.contains("--resume"),
        "{err}"
    );
    let left = finished(&d.join("int"));
    assert!((1..24).contains(&left), "{left} chunks kept");
    consistent(&d.join("int"));
    // Without --resume the directory is refused, not overwritten.
    let o = scan(&d, "int", &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(finished(&d.join("int")), left);
    run_ok(scan(&d, "int", &["--resume"]));
    same_tables(&d.join("whole"), &d.join("int"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn shards_into_one_directory_give_the_tables_of_one_run() {
    let d = workdir("shards");
    run_ok(scan(&d, "whole", &[]));
    let children: Vec<Child> = (0..3)
        .map(|i| {
            scan(&d, "sharded", &["--shard", &format!("{i}/3")])
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let st = Command::new(BIN)
        .arg("status")
        .arg(d.join("sharded"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(
        text.contains("24 of 24 chunks") && text.contains("complete"),
        "{text}"
    );
    same_tables(&d.join("whole"), &d.join("sharded"));
    // A different scenario is refused in that directory.
    let o = Command::new(BIN)
        .args(["scan", "--omega", "0.7:0.8:3", "--resume", "--out"])
        .arg(d.join("sharded"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    // It names the first setting that differs.
    assert!(
        err.contains("different scenario") && err.contains("chunk_size is 1 there, absent here"),
        "{err}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn slurm_array_script_runs_shards() {
    let d = workdir("slurm");
    run_ok(scan(&d, "whole", &[]));
    for task in 0..4 {
        let o = Command::new("bash")
            .arg(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/scripts/slurm_scan.sh"
            ))
            .arg(d.join("scan.toml"))
            .arg(d.join("slurm"))
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "4")
            .env("GEARSCAN", BIN)
            .env("GEARSCAN_THREADS", "1")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "task {task}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // Re-running a task resumes it: nothing left to do, nothing changed.
    let again = Command::new("bash")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/slurm_scan.sh"
        ))
        .arg(d.join("scan.toml"))
        .arg(d.join("slurm"))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .env("GEARSCAN", BIN)
        .status()
        .unwrap();
    assert!(again.success());
    same_tables(&d.join("whole"), &d.join("slurm"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A Duffing scan from a TOML file (`model = "duffing"`, a sweep line) and
/// from flags, in two shards and then `--resume`: chunked like the gear
/// model's, with the Duffing model's own columns and metadata.
#[test]
fn duffing_scans_chunk_shard_and_resume_from_a_file_and_from_flags() {
    let d = workdir("duffing");
    let file = d.join("duffing.toml");
    std::fs::write(
        &file,
        "model = \"duffing\"\n[sweep]\nomega = \"0.9:1.5:31\"\nline = \"gamma\"\nvalues = \"0.3:0.5:3\"\n",
    )
    .unwrap();
    let whole = d.join("whole");
    let mut c = Command::new(BIN);
    c.args(["scan", file.to_str().unwrap(), "--quiet", "--out"])
        .arg(&whole);
    run_ok(c);
    let flags = |out: &Path, extra: &[&str]| {
        let mut c = Command::new(BIN);
        c.args([
            "scan",
            "--model",
            "duffing",
            "--line",
            "gamma",
            "--values",
            "0.3:0.5:3",
        ])
        .args(["--omega", "0.9:1.5:31", "--quiet", "--out"])
        .arg(out)
        .args(extra);
        c
    };
    let sharded = d.join("sharded");
    run_ok(flags(&sharded, &["--shard", "1/2"]));
    run_ok(flags(&sharded, &["--shard", "0/2"]));
    let o = flags(&sharded, &["--resume"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("0 written now, 3 of 3 finished"), "{text}");
    assert_same_tables(&whole, &sharded, &TABLES);
    let cases = gearscan::io::parquet::read_table(&whole, "cases").unwrap();
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        &names[..8],
        [
            "line",
            "direction",
            "chain",
            "index",
            "model",
            "omega",
            "delta",
            "alpha"
        ]
    );
    assert!(
        !names.contains(&"form") && !names.contains(&"f_p"),
        "{names:?}"
    );
    let meta = gearscan::io::parquet::read_metadata(&whole, "cases").unwrap();
    let json = &meta
        .iter()
        .find(|(k, _)| k == "gearscan.scenario")
        .unwrap()
        .1;
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    assert_eq!(v["model"], "duffing");
    assert!(
        v.get("form").is_none() && v["params"]["gamma"].is_number(),
        "{v}"
    );
    // The windows of the hysteresis: one per line at least for γ = 0.5.
    let windows = table_rows(&whole, "windows").unwrap().1;
    assert!(!windows.is_empty());
    std::fs::remove_dir_all(&d).unwrap();
}

/// A grid of eight chunks of 256 cases (`gearscan grid`, whose chunks stream
/// through the lanes and are written as each one finishes).
fn grid(out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.args([
        "grid",
        "--preset",
        "paper",
        "--omega",
        "0.1:2:64",
        "--fp",
        "0.5:3:32",
        "--transient",
        "300",
        "--record",
        "50",
        "--lyapunov",
        "off",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ])
    .args(extra)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

/// The tables a grid writes.
const GRID_TABLES: [&str; 2] = ["cases", "strobe"];

#[test]
fn a_streamed_grid_killed_or_stopped_resumes_to_the_tables_of_one_run() {
    let d = fresh("resume-grid");
    std::fs::create_dir_all(&d).unwrap();
    run_ok(grid(&d.join("whole"), &["--threads", "2"]));
    // Thread count and chunk order do not change a case.
    run_ok(grid(&d.join("one"), &["--threads", "1"]));
    assert_same_tables(&d.join("whole"), &d.join("one"), &GRID_TABLES);
    for k in [1usize, 5] {
        let out = d.join(format!("killed-{k}"));
        let mut child = grid(&out, &["--threads", "2"]).spawn().unwrap();
        wait_for_chunks(&mut child, &out, k);
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let kept = finished(&out);
        assert!((k..8).contains(&kept), "{kept} chunks kept");
        run_ok(grid(&out, &["--threads", "2", "--resume"]));
        check_tables(&out, &GRID_TABLES, None);
        assert_same_tables(&d.join("whole"), &out, &GRID_TABLES);
    }
    let out = d.join("int");
    let mut child = grid(&out, &["--threads", "2"]).spawn().unwrap();
    wait_for_chunks(&mut child, &out, 2);
    interrupt(child);
    let left = finished(&out);
    assert!((2..8).contains(&left), "{left} chunks kept");
    check_tables(&out, &GRID_TABLES, None);
    run_ok(grid(&out, &["--threads", "2", "--resume"]));
    assert_same_tables(&d.join("whole"), &out, &GRID_TABLES);
    std::fs::remove_dir_all(&d).unwrap();
}
