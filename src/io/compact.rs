//! Compaction of a scan directory: runs of finished chunks merged into one
//! file per table, so that a 10⁶-case scan has about a thousand files per
//! table (DuckDB lists and opens each file of a glob) instead of one per
//! 256-case chunk.
//!
//! A merged file `DIR/<table>/chunk-AAAAAA-BBBBBB.parquet` holds chunks
//! `AAAAAA..=BBBBBB` in chunk order, so its rows are in the scan's order
//! and each file and row group covers a narrow range of the scan's axes
//! (DuckDB skips the others by their min/max statistics). Its name sorts
//! where its first chunk's would, so readers see rows in the same order.
//!
//! `DIR/manifest-compacted.json` lists the merged groups with their files'
//! sums; a chunk it lists is finished and its rows are those of its group.
//! Every step can be interrupted (`kill -9`) without losing a chunk:
//! 1. each table's merged file is written under a temporary name, synced
//!    and renamed (interrupted: an unlisted merged file, removed later);
//! 2. the group is added to `manifest-compacted.json` (atomically);
//! 3. the group's chunk files are removed, and at the end the shard
//!    manifests forget their sums (interrupted: leftover chunk files of a
//!    listed group, removed later).
//!
//! [`manifest::settle`] finishes or undoes an interrupted compaction: every writer
//! that holds the directory alone runs it when it opens the directory.
//! Between steps 1 and 3 a reader of the folder sees the group's rows
//! twice; `gearscan status` says so until the directory is settled.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::io::manifest::{
    self, Compacted, FileSum, Group, Manifest, TABLE_DIRS, chunk_part, finished_chunks,
    forget_merged, merged_part, remove_if_there, settle, sync_folders, write_compacted,
};
use crate::io::{lock, parquet};

/// A run whose scan has more chunks than this compacts the directory when
/// the scan is complete: fewer files per table need no merging.
pub const AUTO_ABOVE_CHUNKS: usize = 1000;

/// Files per table compaction aims at, at most.
pub const TARGET_FILES: usize = 1000;

/// Cases per merged file, at least (unless the run of finished chunks is
/// shorter).
pub const MIN_CASES: usize = 1000;

/// What a compaction did.
#[derive(Debug, Default)]
pub struct Report {
    /// Groups merged now, and their chunks.
    pub groups: usize,
    pub chunks: usize,
    /// Cases per merged file compaction aimed at.
    pub min_cases: usize,
    /// Files (all tables) and bytes before and after.
    pub files_before: usize,
    pub files_after: usize,
    pub bytes_before: u64,
    pub bytes_after: u64,
    /// Finished chunks left as they are: damaged ones (`--resume` redoes
    /// them) or runs too short that wait for their neighbours.
    pub loose: usize,
    /// What settling an earlier interrupted compaction did.
    pub settled: Vec<String>,
}

/// How to compact.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// Cases per merged file, at least (default: [`MIN_CASES`], or more
    /// so that a table has at most [`TARGET_FILES`] files).
    pub min_cases: Option<usize>,
    /// Do nothing unless every chunk of the scan is finished (the step at
    /// the end of a run).
    pub only_if_complete: bool,
}

/// Compact scan directory `dir`, taking its lock: refused while any run
/// (or shard) writes into it.
pub fn compact(dir: &Path, o: Options) -> Result<Report> {
    if manifest::read_info(dir)?.is_none() {
        return Err(Error::OutputDir {
            path: dir.into(),
            why: "holds no gearscan scan (no scenario.json)".into(),
        });
    }
    let held = lock::lock(dir, 0, 1)?;
    compact_held(dir, &held, o)
}

/// The files of each finished chunk outside the groups, by the manifest
/// whose sums they match (a chunk redone by a later run matches the newer
/// one), or, for chunks of older manifests without sums, as found. Damaged
/// chunks and chunks without files are left out: they are never merged.
fn loose_files(
    dir: &Path,
    manifests: &[Manifest],
    compacted: &Compacted,
    finished: &BTreeSet<usize>,
) -> Result<BTreeMap<usize, Vec<FileSum>>> {
    let mut out = BTreeMap::new();
    for &c in finished {
        if compacted.group_of(c).is_some() {
            continue;
        }
        let listed: Vec<&Vec<FileSum>> = manifests.iter().filter_map(|m| m.files.get(&c)).collect();
        let sums = if listed.is_empty() {
            let mut found = Vec::new();
            for t in TABLE_DIRS {
                let f = dir.join(t).join(format!("{}.parquet", chunk_part(c)));
                if f.is_file() {
                    found.push(FileSum::of(dir, &f)?);
                }
            }
            found
        } else {
            match listed
                .into_iter()
                .find(|s| s.iter().all(|f| f.check(dir).is_none()))
            {
                Some(s) => s.clone(),
                None => continue,
            }
        };
        if !sums.is_empty() {
            out.insert(c, sums);
        }
    }
    Ok(out)
}

/// A run of consecutive loose chunks being gathered into a group.
#[derive(Default)]
struct Run {
    chunks: Vec<usize>,
    cases: u64,
    meta: Vec<(String, String)>,
}

impl Run {
    /// End the run: kept as a group when `merge` and it has more than one
    /// chunk (one chunk is its own file already), dropped otherwise.
    fn close(&mut self, groups: &mut Vec<Vec<usize>>, merge: bool) {
        let run = std::mem::take(self);
        if merge && run.chunks.len() > 1 {
            groups.push(run.chunks);
        }
    }
}

/// The table folder of a file listed by its path relative to the scan.
fn table_of(f: &FileSum) -> &str {
    f.path.split('/').next().unwrap_or("")
}

/// [`compact`] by a writer that holds `dir`'s exclusive lock already (the
/// end of an unsharded run); `_held` is that lock.
pub fn compact_held(dir: &Path, _held: &lock::DirLock, o: Options) -> Result<Report> {
    let refuse = |why: String| Error::OutputDir {
        path: dir.into(),
        why,
    };
    let st = manifest::status(dir)?;
    if let Some(why) = st.damage.first() {
        return Err(refuse(format!("is damaged: {why}")));
    }
    let (info, mut manifests, mut compacted) = (st.info, st.manifests, st.compacted);
    // Temporaries of a killed compaction (or run) go first.
    manifest::clean_stale_temporaries(dir);
    let mut report = Report {
        settled: settle(dir, &mut compacted, &mut manifests)?,
        ..Report::default()
    };
    let finished = finished_chunks(&manifests, &compacted);
    if o.only_if_complete && finished.len() < info.chunks {
        return Ok(report);
    }
    let loose = loose_files(dir, &manifests, &compacted, &finished)?;
    let min_cases = o
        .min_cases
        .unwrap_or_else(|| MIN_CASES.max(info.cases.div_ceil(TARGET_FILES)))
        .max(1);
    report.min_cases = min_cases;
    let cases_of = |sums: &[FileSum]| -> u64 {
        sums.iter()
            .filter(|f| table_of(f) == crate::io::schema::cases::TABLE)
            .map(|f| f.rows)
            .sum()
    };
    let meta_of = |sums: &[FileSum]| -> Result<Vec<(String, String)>> {
        match sums.first() {
            Some(f) => parquet::file_metadata(&dir.join(&f.path)),
            None => Ok(Vec::new()),
        }
    };
    // Runs of consecutive loose chunks of one metadata, cut where they
    // reach `min_cases`; a run that waits for an unfinished or damaged
    // neighbour is left for later, one that ends at a group, another
    // metadata or the scan's end is merged as it is.
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut run = Run::default();
    for c in 0..=info.chunks {
        let Some(sums) = loose.get(&c) else {
            let waits = c < info.chunks && compacted.group_of(c).is_none();
            run.close(&mut groups, !waits);
            continue;
        };
        let meta = meta_of(sums)?;
        if !run.chunks.is_empty() && meta != run.meta {
            run.close(&mut groups, true);
        }
        run.meta = meta;
        run.chunks.push(c);
        run.cases += cases_of(sums);
        if run.cases >= min_cases as u64 {
            run.close(&mut groups, true);
        }
    }
    report.loose = loose.len() - groups.iter().map(Vec::len).sum::<usize>();
    // Commit in a few dozen batches: each commit rewrites the group list.
    let batch = groups.len().div_ceil(32).max(1);
    for chunk_groups in groups.chunks(batch) {
        let mut merged = Vec::new();
        for g in chunk_groups {
            let (first, last) = (g[0], *g.last().expect("a group has chunks"));
            let name = merged_part(first, last);
            let mut tables: Vec<&str> = Vec::new();
            for c in g {
                for f in &loose[c] {
                    if !tables.contains(&table_of(f)) {
                        tables.push(table_of(f));
                    }
                }
            }
            let mut files = Vec::new();
            for t in tables {
                let inputs: Vec<&FileSum> = g
                    .iter()
                    .flat_map(|c| loose[c].iter().filter(|f| table_of(f) == t))
                    .collect();
                let paths: Vec<PathBuf> = inputs.iter().map(|f| dir.join(&f.path)).collect();
                let out = dir.join(t).join(format!("{name}.parquet"));
                let rows = parquet::concat(&paths, &out)?;
                let want: u64 = inputs.iter().map(|f| f.rows).sum();
                let sum = FileSum::of(dir, &out)?;
                if rows != want || sum.rows != want {
                    let _ = fs::remove_file(&out);
                    return Err(Error::Write {
                        path: out,
                        why: format!("holds {} rows, its chunks {want}", sum.rows),
                    });
                }
                report.files_before += inputs.len();
                report.bytes_before += inputs.iter().map(|f| f.bytes).sum::<u64>();
                report.files_after += 1;
                report.bytes_after += sum.bytes;
                files.push(sum);
            }
            report.groups += 1;
            report.chunks += g.len();
            merged.push((
                Group { first, last, files },
                g.iter().flat_map(|c| loose[c].iter()).collect::<Vec<_>>(),
            ));
        }
        compacted
            .groups
            .extend(merged.iter().map(|(g, _)| g.clone()));
        compacted.groups.sort_by_key(|g| g.first);
        write_compacted(dir, &compacted)?;
        for (_, old) in &merged {
            for f in old {
                remove_if_there(&dir.join(&f.path))?;
            }
        }
        sync_folders(dir);
    }
    forget_merged(dir, &compacted, &mut manifests)?;
    Ok(report)
}
