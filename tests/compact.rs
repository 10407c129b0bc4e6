//! Compaction (issue 15): chunk files merged into few files per table,
//! with resume, shards and the manifests working across it, and nothing
//! lost when it is killed at any write.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{assert_same_tables, fresh, gearscan, stdout};

/// `gearscan grid` of 1200 short cases in five 256-case chunks into `dir`.
fn five_chunks(dir: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "grid",
        "--omega",
        "0.5:0.6:1200",
        "--transient",
        "10",
        "--record",
        "16",
        "--quiet",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.push(dir.to_str().unwrap().into());
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn run(args: &[String]) -> String {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    stdout(&a)
}

/// The names in table folder `dir/table`, sorted.
fn files(dir: &Path, table: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join(table))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn compact(dir: &Path) -> String {
    stdout(&["compact", dir.to_str().unwrap(), "--min-cases", "500"])
}

/// The merged layout of [`five_chunks`] at 500 cases per file: chunks 0–1
/// and 2–3 merged, the last (176 cases) on its own.
const MERGED: [&str; 3] = [
    "chunk-000000-000001.parquet",
    "chunk-000002-000003.parquet",
    "chunk-000004.parquet",
];

/// A copy of directory `from` (one level of folders) at `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn compaction_merges_files_and_resume_status_and_shards_work_across_it() {
    let (reference, dir) = (fresh("compact-ref"), fresh("compact"));
    run(&five_chunks(&reference, &[]));
    // Two shards, then the directory compacted.
    run(&five_chunks(&dir, &["--shard", "0/2"]));
    run(&five_chunks(&dir, &["--shard", "1/2"]));
    let text = compact(&dir);
    assert!(
        text.contains("4 chunks merged into 2 files per table"),
        "{text}"
    );
    for t in ["cases", "strobe"] {
        assert_eq!(files(&dir, t), MERGED, "{t}");
    }
    assert_same_tables(&dir, &reference, &["cases", "strobe"]);
    let s = stdout(&["status", "--verify", dir.to_str().unwrap()]);
    assert!(
        s.contains("complete") && s.contains("merged: 4 chunks"),
        "{s}"
    );
    // Compacting again merges nothing; resuming (whole or a shard) finds
    // everything done.
    assert!(compact(&dir).contains("nothing to merge"));
    for extra in [&["--resume"][..], &["--resume", "--shard", "1/2"]] {
        let t = run(&five_chunks(&dir, extra));
        assert!(
            t.contains("0 written now, 5 of 5 finished"),
            "{extra:?}: {t}"
        );
    }
    assert_eq!(files(&dir, "cases"), MERGED);
    // DuckDB-style globbing sees each row once, in chunk order.
    assert_same_tables(&dir, &reference, &["cases", "strobe"]);

    // A damaged merged file is found by --verify, refused by a shard (it
    // cannot settle other shards' files) and settled by an unsharded
    // resume, which does its chunks again.
    let merged = dir.join("cases").join(MERGED[1]);
    let bytes = std::fs::read(&merged).unwrap();
    std::fs::write(&merged, &bytes[..bytes.len() / 2]).unwrap();
    let o = gearscan()
        .args(["status", "--verify", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(out.contains("merged chunks 2..=3"), "{out}");
    let o = gearscan()
        .args(five_chunks(&dir, &["--resume", "--shard", "0/2"]))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("gearscan compact"), "{err}");
    let t = run(&five_chunks(&dir, &["--resume"]));
    assert!(t.contains("2 written now, 5 of 5 finished"), "{t}");
    assert_same_tables(&dir, &reference, &["cases", "strobe"]);
    let s = stdout(&["status", "--verify", dir.to_str().unwrap()]);
    assert!(s.contains("complete"), "{s}");
    assert_eq!(
        files(&dir, "cases"),
        [
            MERGED[0],
            "chunk-000002.parquet",
            "chunk-000003.parquet",
            MERGED[2]
        ]
    );
    compact(&dir);
    assert_eq!(files(&dir, "cases"), MERGED);
    assert_same_tables(&dir, &reference, &["cases", "strobe"]);

    // A partly finished scan compacts its runs that are long enough and
    // leaves those waiting for unfinished neighbours.
    let part = fresh("compact-part");
    run(&five_chunks(&part, &["--shard", "0/5"]));
    run(&five_chunks(&part, &["--shard", "1/5"]));
    run(&five_chunks(&part, &["--shard", "3/5"]));
    let t = compact(&part);
    assert!(t.contains("2 chunks merged into 1 file per table"), "{t}");
    assert_eq!(
        files(&part, "cases"),
        ["chunk-000000-000001.parquet", "chunk-000003.parquet"]
    );
    run(&five_chunks(&part, &["--resume"]));
    compact(&part);
    assert_eq!(
        files(&part, "cases"),
        [
            "chunk-000000-000001.parquet",
            "chunk-000002-000003.parquet",
            "chunk-000004.parquet"
        ]
    );
    assert_same_tables(&part, &reference, &["cases", "strobe"]);
    for d in [reference, dir, part] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn compaction_refuses_a_directory_in_use_and_bad_input() {
    let dir = fresh("compact-busy");
    run(&five_chunks(&dir, &[]));
    // flock(1) holds the directory lock as a running scan would.
    let mut held = Command::new("flock")
        .arg(dir.join(".gearscan.lock"))
        .args(["sleep", "30"])
        .spawn()
        .expect("flock(1) runs");
    let start = std::time::Instant::now();
    let err = loop {
        let o = gearscan()
            .args(["compact", dir.to_str().unwrap()])
            .output()
            .unwrap();
        if !o.status.success() {
            break (
                o.status.code(),
                String::from_utf8_lossy(&o.stderr).into_owned(),
            );
        }
        assert!(start.elapsed().as_secs() < 20, "the lock was never held");
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let _ = held.kill();
    let _ = held.wait();
    assert_eq!(err.0, Some(2), "{}", err.1);
    assert!(err.1.contains("in use by"), "{}", err.1);
    for args in [
        vec!["compact".to_string(), "/nonexistent/gearscan-dir".into()],
        vec!["compact".into(), dir.join("cases").to_str().unwrap().into()],
        vec![
            "compact".into(),
            dir.to_str().unwrap().into(),
            "--min-cases".into(),
            "0".into(),
        ],
    ] {
        let o = gearscan().args(&args).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Syscalls at which compaction is killed: every file it writes is synced
/// and renamed into place, and the merged chunk files are unlinked.
const CALLS: [&str; 4] = ["fsync", "rename", "unlink", "unlinkat"];

/// Kill -9 at every write of a compaction: afterwards `status` names what
/// is unsettled, and a resume or a second compaction gives the tables and
/// the file layout of an uninterrupted one.
#[test]
fn compaction_killed_at_any_write_loses_nothing() {
    let loose = fresh("compact-kill-loose");
    run(&five_chunks(&loose, &[]));
    let compact_args = |d: &Path| -> Vec<String> {
        ["compact", d.to_str().unwrap(), "--min-cases", "500"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    let trial = fresh("compact-kill-count");
    copy_dir(&loose, &trial);
    let counts = crate::common::count_syscalls(&CALLS, &compact_args(&trial));
    std::fs::remove_dir_all(&trial).unwrap();
    let mut kills = 0;
    for (call, n) in counts {
        for when in 1..=n {
            let what = format!("killed at {call} #{when}");
            let dir: PathBuf = fresh("compact-kill");
            copy_dir(&loose, &dir);
            crate::common::killed_at(call, when, &compact_args(&dir));
            kills += 1;
            // What is left is either settled or named by status.
            let o = gearscan()
                .args(["status", dir.to_str().unwrap()])
                .output()
                .unwrap();
            let s = String::from_utf8_lossy(&o.stdout);
            assert!(
                s.contains("complete") || (o.status.code() == Some(2) && s.contains("damaged")),
                "{what}: {s}"
            );
            // Odd kills are settled by a resume, even ones by compacting.
            if when % 2 == 1 {
                let t = run(&five_chunks(&dir, &["--resume"]));
                assert!(t.contains("5 of 5 finished"), "{what}: {t}");
            }
            run(&compact_args(&dir));
            let s = stdout(&["status", "--verify", dir.to_str().unwrap()]);
            assert!(s.contains("complete"), "{what}: {s}");
            assert_same_tables(&dir, &loose, &["cases", "strobe"]);
            // The layout of an uninterrupted compaction, no temporaries.
            for t in ["cases", "strobe"] {
                assert_eq!(files(&dir, t), MERGED, "{what}: {t}");
            }
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
    assert!(kills >= 10, "only {kills} calls to kill at");
    std::fs::remove_dir_all(&loose).unwrap();
}

/// A scan of over 1000 chunks compacts itself when it completes.
#[test]
fn a_large_scan_compacts_itself_at_its_end() {
    let (dir, file) = (fresh("compact-auto"), fresh("compact-auto.toml"));
    std::fs::write(
        &file,
        "name = \"auto-compact\"\nparams = \"paper\"\nchunk_size = 1\n\
         [sweep]\nomega = \"0.5:0.6:2\"\ndirection = \"up\"\nline = \"f_p\"\nvalues = \"0.1:0.2:1001\"\n\
         [integration]\ntransient = 4\nrecord = 8\nlyapunov = false\n",
    )
    .unwrap();
    let t = stdout(&[
        "scan",
        file.to_str().unwrap(),
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        t.contains("compaction: 1000 chunks merged into 2 files per table"),
        "{t}"
    );
    for table in ["cases", "strobe", "jumps", "windows"] {
        assert_eq!(
            files(&dir, table),
            [
                "chunk-000000-000499.parquet",
                "chunk-000500-000999.parquet",
                "chunk-001000.parquet"
            ],
            "{table}"
        );
    }
    let s = stdout(&["status", "--verify", dir.to_str().unwrap()]);
    assert!(s.contains("complete"), "{s}");
    let cases = gearscan::io::parquet::read_table(&dir, "cases").unwrap();
    assert_eq!(cases[0].values.len(), 2002);
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_file(&file).unwrap();
}
