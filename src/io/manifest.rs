//! The state of a scan's output directory: which scenario it holds and which
//! chunks are finished, kept consistent through crashes.
//!
//! `DIR/scenario.json` names the scenario and its fingerprint; each shard
//! keeps its own `DIR/manifest-shard-III-of-NNN.json` listing its finished
//! chunks, so shards on many machines can write into one directory without
//! sharing a file. Every file here is written under a temporary name, synced
//! and renamed into place, so after `kill -9` at any moment each file is
//! either the old one or the new one.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::io::{schema, temp};
use crate::models::Model;
use crate::plan::scenario::Scenario;

/// Name of the file naming the directory's scenario.
pub const SCENARIO_FILE: &str = "scenario.json";

/// The table folders a scan writes.
pub const TABLE_DIRS: [&str; 7] = [
    schema::cases::TABLE,
    schema::strobe::TABLE,
    schema::jumps::TABLE,
    schema::windows::TABLE,
    schema::starts::TABLE,
    schema::branches::TABLE,
    schema::bifurcations::TABLE,
];

/// The folder `gearscan plot DIR` writes its figures into.
pub const PLOTS_DIR: &str = "plots";

/// A stable fingerprint of a scenario: FNV-1a (64 bit) of its JSON.
pub fn fingerprint<M: Model>(s: &Scenario<M>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.to_json().bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// What `scenario.json` holds: written with the typed scenario `S`, read
/// back with the scenario as plain JSON (`S = serde_json::Value`), since a
/// directory's model is known only once it is read.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ScanInfo<S = serde_json::Value> {
    pub fingerprint: String,
    /// Chunks of the whole scan (all shards).
    pub chunks: usize,
    /// Cases of the whole scan, before refinement.
    pub cases: usize,
    pub gearscan: String,
    pub scenario: S,
}

impl ScanInfo {
    /// The scenario's name, as the directory holds it.
    pub fn name(&self) -> &str {
        self.scenario["name"].as_str().unwrap_or("?")
    }
}

/// One shard's finished chunks.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Manifest {
    pub fingerprint: String,
    pub shard: usize,
    pub shards: usize,
    pub finished: BTreeSet<usize>,
    /// Every finished chunk's files as they were written (absent in the
    /// manifests of older versions, whose chunks are only checked to exist).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub files: BTreeMap<usize, Vec<FileSum>>,
}

/// What a manifest knows of one file it lists: enough to tell it intact.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileSum {
    /// Relative to the scan directory, e.g. `cases/chunk-000003.parquet`.
    pub path: String,
    pub bytes: u64,
    pub rows: u64,
    /// XXH3-64 of the file's bytes, in hex.
    pub xxh3: String,
}

fn xxh3_hex(bytes: &[u8]) -> String {
    format!("{:016x}", xxhash_rust::xxh3::xxh3_64(bytes))
}

impl FileSum {
    /// The sum of `file` (inside `dir`) as it is now.
    pub fn of(dir: &Path, file: &Path) -> Result<FileSum> {
        let bytes = fs::read(file).map_err(|e| Error::Write {
            path: file.into(),
            why: format!("cannot be read back: {e}"),
        })?;
        let rel = file.strip_prefix(dir).unwrap_or(file);
        Ok(FileSum {
            path: rel.to_string_lossy().into_owned(),
            bytes: bytes.len() as u64,
            rows: crate::io::parquet::row_count(file)?,
            xxh3: xxh3_hex(&bytes),
        })
    }

    /// What is wrong with the file in `dir` against this sum, if anything.
    pub fn check(&self, dir: &Path) -> Option<String> {
        let path = dir.join(&self.path);
        let Ok(bytes) = fs::read(&path) else {
            return Some(format!("{} is missing", self.path));
        };
        if bytes.len() as u64 != self.bytes {
            return Some(format!(
                "{} has {} bytes, the manifest says {}",
                self.path,
                bytes.len(),
                self.bytes
            ));
        }
        if xxh3_hex(&bytes) != self.xxh3 {
            return Some(format!("{} does not match its checksum", self.path));
        }
        match crate::io::parquet::row_count(&path) {
            Ok(n) if n == self.rows => None,
            Ok(n) => Some(format!(
                "{} has {n} rows, the manifest says {}",
                self.path, self.rows
            )),
            Err(_) => Some(format!("{} is not a readable Parquet file", self.path)),
        }
    }
}

/// What is wrong with chunk `id`'s files in `dir`, if anything, by the
/// manifests that list it: intact if one of them lists sums its files
/// match (a chunk redone by a later run matches its newer manifest); a
/// chunk listed with no sums (an older manifest) is not checked here.
pub fn chunk_damage(dir: &Path, manifests: &[Manifest], id: usize) -> Option<String> {
    let sums: Vec<&Vec<FileSum>> = manifests.iter().filter_map(|m| m.files.get(&id)).collect();
    let mut first = None;
    for s in sums {
        match s.iter().find_map(|f| f.check(dir)) {
            None => return None,
            Some(why) => {
                first.get_or_insert(why);
            }
        }
    }
    first
}

impl Manifest {
    /// Write this manifest into scan directory `dir`, atomically.
    pub fn save(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("serializes");
        write_atomic(
            &manifest_path(dir, self.shard, self.shards),
            text.as_bytes(),
        )
    }

    /// What is wrong with this manifest of a scan of `chunks` chunks with
    /// `fingerprint`, if anything: a shard that is none (`"shards": 0`,
    /// shard ≥ shards), another scenario's fingerprint, or chunk ids beyond
    /// the scan's.
    pub fn damage(&self, fingerprint: &str, chunks: usize) -> Option<String> {
        let which = format!("the manifest of shard {}/{}", self.shard, self.shards);
        if self.shards == 0 || self.shard >= self.shards {
            return Some(format!("{which} names no valid shard (needs 0 <= I < N)"));
        }
        if self.fingerprint != fingerprint {
            return Some(format!(
                "{which} is of another scenario (fingerprint {}, the directory's is {fingerprint})",
                self.fingerprint
            ));
        }
        let beyond: Vec<String> = self
            .finished
            .iter()
            .filter(|&&c| c >= chunks)
            .take(3)
            .map(|c| c.to_string())
            .collect();
        if !beyond.is_empty() {
            return Some(format!(
                "{which} lists chunk ids beyond the scan's {chunks} chunks ({}{})",
                beyond.join(", "),
                if self.finished.range(chunks..).count() > 3 {
                    ", …"
                } else {
                    ""
                }
            ));
        }
        let foreign = self
            .finished
            .iter()
            .find(|&&c| c % self.shards != self.shard);
        if let Some(c) = foreign {
            return Some(format!("{which} lists chunk {c}, which is another shard's"));
        }
        None
    }
}

// Merged chunks: what compaction (`crate::io::compact`) leaves, read by
// every opener of a scan directory.

/// The file listing the merged groups.
pub const COMPACTED_FILE: &str = "manifest-compacted.json";

/// The merged groups of a scan directory.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Compacted {
    pub fingerprint: String,
    /// In chunk order, not overlapping.
    pub groups: Vec<Group>,
}

/// Chunks `first..=last` merged into one file per table.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Group {
    pub first: usize,
    pub last: usize,
    pub files: Vec<FileSum>,
}

impl Group {
    /// What is wrong with the group's files in `dir`, if anything.
    pub fn damage(&self, dir: &Path) -> Option<String> {
        self.files.iter().find_map(|f| f.check(dir))
    }
}

/// The file part name of chunk `id` (`DIR/<table>/chunk-NNNNNN.parquet`).
pub fn chunk_part(id: usize) -> String {
    format!("chunk-{id:06}")
}

/// The file part name of merged chunks `first..=last`.
pub fn merged_part(first: usize, last: usize) -> String {
    format!("chunk-{first:06}-{last:06}")
}

/// True for a non-empty run of ASCII digits.
fn digits(d: &str) -> bool {
    !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())
}

/// The chunks `(first, last)` of a merged file's name
/// (`chunk-AAAAAA-BBBBBB.parquet`), if it is one.
pub fn parse_part(name: &str) -> Option<(usize, usize)> {
    let (a, b) = name
        .strip_prefix("chunk-")?
        .strip_suffix(".parquet")?
        .split_once('-')?;
    (digits(a) && digits(b)).then(|| Some((a.parse().ok()?, b.parse().ok()?)))?
}

/// The chunk id of a chunk file's name (`chunk-NNNNNN.parquet`).
fn chunk_id(name: &str) -> Option<usize> {
    let d = name.strip_prefix("chunk-")?.strip_suffix(".parquet")?;
    digits(d).then(|| d.parse().ok())?
}

impl Compacted {
    /// The group holding chunk `c`, if any.
    pub fn group_of(&self, c: usize) -> Option<&Group> {
        let i = self.groups.partition_point(|g| g.last < c);
        self.groups.get(i).filter(|g| g.first <= c)
    }

    /// Every chunk of every group.
    pub fn chunks(&self) -> impl Iterator<Item = usize> + '_ {
        self.groups.iter().flat_map(|g| g.first..=g.last)
    }

    /// What is wrong with this list for a scan of `chunks` chunks with
    /// `fingerprint`, if anything: another scenario, groups out of order,
    /// overlapping or beyond the scan.
    pub fn damage(&self, fingerprint: &str, chunks: usize) -> Option<String> {
        if self.fingerprint != fingerprint {
            return Some(format!(
                "{COMPACTED_FILE} is of another scenario (fingerprint {})",
                self.fingerprint
            ));
        }
        let mut next = 0;
        for g in &self.groups {
            if g.first < next || g.last < g.first || g.last >= chunks {
                return Some(format!(
                    "{COMPACTED_FILE} lists chunks {}..={} out of order, overlapping or beyond the scan's {chunks}",
                    g.first, g.last
                ));
            }
            next = g.last + 1;
        }
        None
    }
}

/// The merged groups of `dir` (none listed: an empty list).
pub fn read_compacted(dir: &Path, fingerprint: &str) -> Result<Compacted> {
    let path = dir.join(COMPACTED_FILE);
    if !path.exists() {
        return Ok(Compacted {
            fingerprint: fingerprint.into(),
            groups: Vec::new(),
        });
    }
    let text = fs::read_to_string(&path).map_err(|e| Error::OutputDir {
        path: path.clone(),
        why: format!("cannot be read: {e}"),
    })?;
    serde_json::from_str(&text).map_err(|e| Error::OutputDir {
        path,
        why: format!("is not a gearscan file: {e}"),
    })
}

pub fn write_compacted(dir: &Path, c: &Compacted) -> Result<()> {
    let text = serde_json::to_string_pretty(c).expect("serializes");
    write_atomic(&dir.join(COMPACTED_FILE), text.as_bytes())
}

pub fn remove_if_there(path: &Path) -> Result<bool> {
    match fs::remove_file(path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(Error::Write {
            path: path.into(),
            why: format!("cannot be removed: {e}"),
        }),
    }
}

pub fn sync_folders(dir: &Path) {
    for t in TABLE_DIRS {
        if let Ok(d) = fs::File::open(dir.join(t)) {
            let _ = d.sync_all();
        }
    }
}

/// Something an interrupted compaction left, or a damaged merged file.
#[derive(Clone, Debug)]
pub struct Leftover {
    /// The merged chunks whose files are missing or damaged, if that is
    /// what this is (else a file to remove).
    pub damaged: Option<std::ops::RangeInclusive<usize>>,
    /// One line saying what and why.
    pub why: String,
}

/// The files in `dir`'s table folders that an interrupted compaction left
/// beside `compacted`'s groups: merged files no group lists, chunk files
/// of merged chunks. Each with its path and one line saying why.
fn stray_files(dir: &Path, compacted: &Compacted) -> Vec<(PathBuf, String)> {
    let listed: BTreeSet<(usize, usize)> =
        compacted.groups.iter().map(|g| (g.first, g.last)).collect();
    let mut out = Vec::new();
    for t in TABLE_DIRS {
        let Ok(it) = fs::read_dir(dir.join(t)) else {
            continue;
        };
        let mut names: Vec<String> = it
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        for n in names {
            let why = match (parse_part(&n), chunk_id(&n)) {
                (Some(g), _) if !listed.contains(&g) => "is a merged file no group lists",
                (None, Some(c)) if compacted.group_of(c).is_some() => "is also in a merged file",
                _ => continue,
            };
            out.push((dir.join(t).join(&n), format!("{t}/{n} {why}")));
        }
    }
    out
}

/// What is left of an interrupted compaction in `dir` (or, with `verify`,
/// damaged in its merged files); empty when there is nothing to settle.
/// Without `verify` only names are looked at; with it every merged file is
/// read once.
pub fn unsettled(dir: &Path, compacted: &Compacted, verify: bool) -> Vec<Leftover> {
    let mut out: Vec<Leftover> = compacted
        .groups
        .iter()
        .filter_map(|g| {
            let why = if verify {
                g.damage(dir)
            } else {
                g.files
                    .iter()
                    .find(|f| !dir.join(&f.path).is_file())
                    .map(|f| format!("{} is missing", f.path))
            }?;
            Some(Leftover {
                damaged: Some(g.first..=g.last),
                why: format!("merged chunks {}..={}: {why}", g.first, g.last),
            })
        })
        .collect();
    out.extend(
        stray_files(dir, compacted)
            .into_iter()
            .map(|(_, why)| Leftover { damaged: None, why }),
    );
    out
}

/// Finish or undo an interrupted compaction of `dir`; the caller holds the
/// directory alone. A group whose files are all intact stands: leftover
/// chunk files of its chunks are removed. A damaged group is dropped and
/// its files removed: its chunks fall back to their own files where those
/// are intact, and are done again by a resume otherwise. Merged files no
/// group lists are removed. Returns what it did, one line each.
pub fn settle(
    dir: &Path,
    compacted: &mut Compacted,
    manifests: &mut [Manifest],
) -> Result<Vec<String>> {
    let mut said = Vec::new();
    let checked: Vec<(Group, Option<String>)> = std::mem::take(&mut compacted.groups)
        .into_iter()
        .map(|g| {
            let why = g.damage(dir);
            (g, why)
        })
        .collect();
    for (g, why) in checked {
        match why {
            None => compacted.groups.push(g),
            Some(why) => said.push(format!(
                "merged chunks {}..={} were damaged ({why}) and are removed",
                g.first, g.last
            )),
        }
    }
    if !said.is_empty() {
        // Listed no more before its files go: an interruption leaves
        // unlisted merged files, which the next settling removes.
        write_compacted(dir, compacted)?;
    }
    let mut removed = 0;
    for (path, _) in stray_files(dir, compacted) {
        if remove_if_there(&path)? {
            removed += 1;
        }
    }
    if removed > 0 {
        sync_folders(dir);
        said.push(format!(
            "{removed} file(s) of an interrupted compaction removed"
        ));
    }
    forget_merged(dir, compacted, manifests)?;
    Ok(said)
}

/// Drop the sums of merged chunks from the shard manifests (their files
/// are gone); the chunks stay listed as finished.
pub fn forget_merged(dir: &Path, compacted: &Compacted, manifests: &mut [Manifest]) -> Result<()> {
    for m in manifests.iter_mut() {
        let before = m.files.len();
        m.files.retain(|&c, _| compacted.group_of(c).is_none());
        if m.files.len() != before {
            m.save(dir)?;
        }
    }
    Ok(())
}

/// The chunks finished in a scan directory: those its shard manifests
/// list and those merged by compaction.
pub fn finished_chunks(manifests: &[Manifest], compacted: &Compacted) -> BTreeSet<usize> {
    manifests
        .iter()
        .flat_map(|m| m.finished.iter().copied())
        .chain(compacted.chunks())
        .collect()
}

/// Write `bytes` to `path` atomically: temporary name, sync, rename, sync
/// the directory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let fail = |e: std::io::Error| Error::Write {
        path: path.into(),
        why: e.to_string(),
    };
    // The writer's pid keeps shards that start together off each other's
    // temporaries, and lets a later run clean those of a dead one.
    let tmp = temp::path_for(path);
    let mut f = fs::File::create(&tmp).map_err(fail)?;
    f.write_all(bytes).map_err(fail)?;
    f.sync_all().map_err(fail)?;
    drop(f);
    fs::rename(&tmp, path).map_err(fail)?;
    if let Some(dir) = path.parent()
        && let Ok(d) = fs::File::open(dir)
    {
        let _ = d.sync_all();
    }
    Ok(())
}

fn manifest_path(dir: &Path, shard: usize, shards: usize) -> PathBuf {
    dir.join(format!("manifest-shard-{shard:03}-of-{shards:03}.json"))
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text = fs::read_to_string(path).map_err(|e| Error::OutputDir {
        path: path.into(),
        why: format!("cannot be read: {e}"),
    })?;
    serde_json::from_str(&text).map_err(|e| Error::OutputDir {
        path: path.into(),
        why: format!("is not a gearscan file: {e}"),
    })
}

/// The scenario a directory holds, if it is a scan directory.
pub fn read_info(dir: &Path) -> Result<Option<ScanInfo>> {
    let p = dir.join(SCENARIO_FILE);
    if p.exists() {
        read_json(&p).map(Some)
    } else {
        Ok(None)
    }
}

/// Every shard manifest in `dir`.
pub fn read_manifests(dir: &Path) -> Result<Vec<Manifest>> {
    let mut out = Vec::new();
    let Ok(entries) = fs::read_dir(dir) else {
        return Ok(out);
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("manifest-shard-") && n.ends_with(".json"))
        })
        .collect();
    paths.sort();
    for p in paths {
        out.push(read_json(&p)?);
    }
    Ok(out)
}

/// How a run means to use its output directory.
#[derive(Clone, Copy, Debug)]
pub struct Open {
    pub resume: bool,
    pub shard: usize,
    pub shards: usize,
    /// Go on with a directory another gearscan version started.
    pub allow_version: bool,
}

/// An output directory opened for one shard of one scan.
#[derive(Debug)]
pub struct ScanDir {
    pub dir: PathBuf,
    pub info: ScanInfo,
    /// Chunks finished by any shard before this run.
    pub finished: BTreeSet<usize>,
    manifest: Manifest,
    /// Every shard's manifest as it was when the directory was opened.
    manifests: Vec<Manifest>,
    /// The chunks merged by compaction (all intact: settled when opened).
    compacted: Compacted,
    /// Held for the run: no other writer of this directory (or shard).
    _lock: crate::io::lock::DirLock,
}

/// The names in `dir` (`None`: it does not exist).
fn entries(dir: &Path) -> Result<Option<Vec<String>>> {
    match fs::read_dir(dir) {
        Ok(it) => Ok(Some(
            it.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect(),
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::OutputDir {
            path: dir.into(),
            why: format!("cannot be read: {e}"),
        }),
    }
}

/// True when a new scan may claim `dir`: it is missing or has no entries at
/// all (hidden ones such as `.git/` count) but gearscan's lock files and
/// temporary `scenario.json`s (of a writer setting the directory up at this
/// moment, or, cleaned here, of dead ones). Nothing is removed from a
/// directory holding anything else.
fn claimable(dir: &Path) -> Result<bool> {
    let Some(names) = entries(dir)? else {
        return Ok(true);
    };
    let ours = names.iter().all(|n| {
        crate::io::lock::is_lock_file(n) || temp::parse(n).is_some_and(|w| w.name == SCENARIO_FILE)
    });
    if ours {
        temp::clean_stale(dir);
    }
    Ok(ours)
}

/// Claim `dir` for the scan `typed`: write its `scenario.json` unless one
/// is there, never replacing one (two shards setting up together both
/// claim, one wins, the other then checks it matches). False if another
/// writer's `scenario.json` was there first.
fn claim<S: Serialize>(dir: &Path, typed: &S) -> Result<bool> {
    let path = dir.join(SCENARIO_FILE);
    let fail = |e: std::io::Error| Error::OutputDir {
        path: dir.into(),
        why: format!("is not writable: {e}"),
    };
    let tmp = temp::path_for(&path);
    let mut f = fs::File::create(&tmp).map_err(fail)?;
    f.write_all(
        serde_json::to_string_pretty(typed)
            .expect("serializes")
            .as_bytes(),
    )
    .map_err(fail)?;
    f.sync_all().map_err(fail)?;
    drop(f);
    // A hard link fails where the name exists: creation without replace.
    let linked = fs::hard_link(&tmp, &path);
    let _ = fs::remove_file(&tmp);
    match linked {
        Ok(()) => {
            if let Ok(d) = fs::File::open(dir) {
                let _ = d.sync_all();
            }
            Ok(true)
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(fail(e)),
    }
}

/// True when `name` in a scan directory is a file gearscan writes there:
/// `scenario.json`, a shard manifest, a temporary of either.
fn is_scan_file(name: &str) -> bool {
    let manifest = name
        .strip_prefix("manifest-shard-")
        .and_then(|r| r.strip_suffix(".json"))
        .and_then(|r| r.split_once("-of-"))
        .is_some_and(|(i, n)| digits(i) && digits(n));
    name == SCENARIO_FILE
        || name == COMPACTED_FILE
        || manifest
        || crate::io::lock::is_lock_file(name)
        || temp::parse(name).is_some()
}

/// True when `name` in table folder of a scan is a chunk file or a
/// temporary of one.
fn is_chunk_file(name: &str) -> bool {
    chunk_id(name).is_some() || parse_part(name).is_some() || temp::parse(name).is_some()
}

/// The first entry of scan directory `dir` (or of its table and plot
/// folders) that gearscan did not write there, as a path relative to `dir`.
pub fn foreign_entry(dir: &Path) -> Result<Option<PathBuf>> {
    let mut names = entries(dir)?.unwrap_or_default();
    names.sort();
    for name in names {
        let path = dir.join(&name);
        if path.is_dir() {
            let known = TABLE_DIRS.contains(&name.as_str()) || name == PLOTS_DIR;
            if !known {
                return Ok(Some(PathBuf::from(name)));
            }
            let mut inner = entries(&path)?.unwrap_or_default();
            inner.sort();
            let ours = |n: &str| {
                if name == PLOTS_DIR {
                    n.ends_with(".png") || temp::parse(n).is_some()
                } else {
                    is_chunk_file(n)
                }
            };
            if let Some(n) = inner.iter().find(|n| !ours(n) || path.join(n).is_dir()) {
                return Ok(Some(Path::new(&name).join(n)));
            }
        } else if !is_scan_file(&name) {
            return Ok(Some(PathBuf::from(name)));
        }
    }
    Ok(None)
}

/// The first place where two scenarios' JSON differ, as (dotted path,
/// value there, value here), so a refused resume says what changed (a
/// default, say) and not only that the fingerprints differ.
fn first_difference(
    a: &serde_json::Value,
    b: &serde_json::Value,
    at: &str,
) -> Option<(String, String, String)> {
    use serde_json::Value;
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(u), Some(v)) => first_difference(u, v, &join(k)),
                (u, v) => {
                    let show = |w: Option<&Value>| w.map_or("absent".into(), |w| w.to_string());
                    Some((join(k), show(u), show(v)))
                }
            })
        }
        _ if a == b => None,
        _ => Some((at.to_string(), a.to_string(), b.to_string())),
    }
}

/// Remove the temporaries that dead processes left in scan directory
/// `dir` and its table folders; returns how many.
pub fn clean_stale_temporaries(dir: &Path) -> usize {
    let tables: usize = TABLE_DIRS
        .iter()
        .map(|t| temp::clean_stale(&dir.join(t)))
        .sum();
    temp::clean_stale(dir) + tables
}

impl ScanDir {
    /// Open `dir` for `info`'s scan: a new or empty directory is set up; a
    /// directory holding the same scan is continued where the mode allows
    /// it; anything else is refused without touching it.
    pub fn open<S: Serialize>(dir: &Path, typed: ScanInfo<S>, mode: Open) -> Result<Self> {
        let info = ScanInfo {
            fingerprint: typed.fingerprint.clone(),
            chunks: typed.chunks,
            cases: typed.cases,
            gearscan: typed.gearscan.clone(),
            scenario: serde_json::to_value(&typed.scenario).expect("a scenario serializes"),
        };
        let refuse = |why: String| Error::OutputDir {
            path: dir.into(),
            why,
        };
        if dir.exists() && !dir.is_dir() {
            return Err(refuse("is a file, not a directory".into()));
        }
        let mut finished = BTreeSet::new();
        let mut own = Manifest {
            fingerprint: info.fingerprint.clone(),
            shard: mode.shard,
            shards: mode.shards,
            ..Manifest::default()
        };
        let mut manifests = Vec::new();
        let mut compacted = Compacted {
            fingerprint: info.fingerprint.clone(),
            groups: Vec::new(),
        };
        let foreign = |f: PathBuf| {
            refuse(format!(
                "holds {}, which gearscan did not write; move it away or choose a new --out",
                crate::error::escape_controls(&f.display().to_string())
            ))
        };
        // Touch nothing (not even with a lock file) in a directory that is
        // neither claimable nor a scan of gearscan's files alone.
        if !claimable(dir)? {
            if !dir.join(SCENARIO_FILE).exists() {
                return Err(refuse(
                    "exists, is not empty and holds no gearscan scan; choose a new --out".into(),
                ));
            }
            if let Some(f) = foreign_entry(dir)? {
                return Err(foreign(f));
            }
        }
        fs::create_dir_all(dir).map_err(|e| refuse(format!("cannot be created: {e}")))?;
        let lock = crate::io::lock::lock(dir, mode.shard, mode.shards)?;
        // Under the lock: claim a directory still empty, or join the scan
        // another writer claimed first.
        let new = !dir.join(SCENARIO_FILE).exists() && claimable(dir)? && claim(dir, &typed)?;
        if !new {
            let Some(old) = read_info(dir)? else {
                return Err(refuse(
                    "exists, is not empty and holds no gearscan scan; choose a new --out".into(),
                ));
            };
            if old.fingerprint != info.fingerprint {
                let differs = first_difference(&old.scenario, &info.scenario, "")
                    .map(|(at, was, now)| {
                        // Scans from before the coarse transient ran all of it at rtol.
                        let hint = if at.ends_with("settings.coarse") && was == "absent" {
                            " (a scan from before --coarse-transient: add --coarse-transient off)"
                        } else {
                            ""
                        };
                        crate::error::escape_controls(&format!(
                            "; {at} is {was} there, {now} here{hint}"
                        ))
                        .into_owned()
                    })
                    .unwrap_or_default();
                return Err(refuse(format!(
                    "holds a different scenario (`{}`, fingerprint {}; this one is {}{differs}); {}",
                    old.name(),
                    old.fingerprint,
                    info.fingerprint,
                    if mode.resume {
                        "resume it with the scenario it was started with"
                    } else {
                        "choose a new --out"
                    }
                )));
            }
            if let Some(f) = foreign_entry(dir)? {
                return Err(foreign(f));
            }
            if old.gearscan != info.gearscan && !mode.allow_version {
                return Err(refuse(format!(
                    "was started by gearscan {}, this is {}; add --allow-version to go on with it, or choose a new --out",
                    crate::error::escape_controls(&old.gearscan),
                    info.gearscan
                )));
            }
            manifests = read_manifests(dir)?;
            for m in &manifests {
                if m.fingerprint != info.fingerprint {
                    return Err(refuse(format!(
                        "has a manifest of another scenario (shard {}/{})",
                        m.shard, m.shards
                    )));
                }
                if let Some(why) = m.damage(&info.fingerprint, info.chunks) {
                    return Err(refuse(format!("is damaged: {why}")));
                }
                if m.shard == mode.shard && m.shards == mode.shards {
                    own = m.clone();
                }
            }
            compacted = read_compacted(dir, &info.fingerprint)?;
            if let Some(why) = compacted.damage(&info.fingerprint, info.chunks) {
                return Err(refuse(format!("is damaged: {why}")));
            }
            let sharded = mode.shards > 1;
            if !mode.resume && (!sharded || !own.finished.is_empty()) {
                return Err(refuse(format!(
                    "already holds this scan ({} of {} chunks done); add --resume to continue it, or choose a new --out",
                    finished_chunks(&manifests, &compacted).len(),
                    old.chunks
                )));
            }
            clean_stale_temporaries(dir);
            if sharded {
                // Settling touches every shard's files: only a writer
                // holding the directory alone may.
                if let Some(left) = unsettled(dir, &compacted, true).first() {
                    return Err(refuse(format!(
                        "holds an interrupted compaction ({}); run `gearscan compact` on it, with no shard running, then resume",
                        left.why
                    )));
                }
            } else {
                settle(dir, &mut compacted, &mut manifests)?;
                if let Some(m) = manifests
                    .iter()
                    .find(|m| m.shard == mode.shard && m.shards == mode.shards)
                {
                    own = m.clone();
                }
            }
            finished = finished_chunks(&manifests, &compacted);
        }
        Ok(ScanDir {
            dir: dir.into(),
            info,
            finished,
            manifest: own,
            manifests,
            compacted,
            _lock: lock,
        })
    }

    /// What is wrong with finished chunk `id`'s files, if anything
    /// ([`chunk_damage`]); not for merged chunks ([`ScanDir::is_merged`]),
    /// whose files were checked when the directory was opened.
    pub fn damage(&self, id: usize) -> Option<String> {
        chunk_damage(&self.dir, &self.manifests, id)
    }

    /// Record chunk `id` as finished with its `files` (in place, renamed),
    /// whose sizes, rows and checksums the manifest keeps.
    pub fn finish(&mut self, id: usize, files: &[PathBuf]) -> Result<()> {
        let sums = files
            .iter()
            .map(|f| FileSum::of(&self.dir, f))
            .collect::<Result<Vec<_>>>()?;
        self.manifest.files.insert(id, sums);
        self.manifest.finished.insert(id);
        self.finished.insert(id);
        self.manifest.save(&self.dir)
    }

    /// True when chunk `id` is in a merged file ([`crate::io::compact`]).
    pub fn is_merged(&self, id: usize) -> bool {
        self.compacted.group_of(id).is_some()
    }

    /// The directory's exclusive lock, held by an unsharded run (shards
    /// hold it shared): what compaction at the end of a run needs.
    pub fn exclusive_lock(&self) -> Option<&crate::io::lock::DirLock> {
        (self.manifest.shards <= 1).then_some(&self._lock)
    }
}

/// Progress of the scan in `dir`, from its manifests.
pub struct DirStatus {
    pub info: ScanInfo,
    /// The manifests that are sound.
    pub manifests: Vec<Manifest>,
    /// Chunks finished by any shard (of the sound manifests).
    pub finished: BTreeSet<usize>,
    /// What is wrong with the other manifests, one line each.
    pub damage: Vec<String>,
    /// The chunks merged by compaction.
    pub compacted: Compacted,
}

/// Read the progress of the scan in `dir`; manifests that cannot be sound
/// ([`Manifest::damage`]) are set apart in `damage`, not counted.
pub fn status(dir: &Path) -> Result<DirStatus> {
    let info = read_info(dir)?.ok_or_else(|| Error::OutputDir {
        path: dir.into(),
        why: "holds no gearscan scan (no scenario.json)".into(),
    })?;
    let (manifests, damage): (Vec<Manifest>, Vec<Manifest>) = read_manifests(dir)?
        .into_iter()
        .partition(|m| m.damage(&info.fingerprint, info.chunks).is_none());
    let compacted = read_compacted(dir, &info.fingerprint)?;
    let damage = damage
        .iter()
        .filter_map(|m| m.damage(&info.fingerprint, info.chunks))
        .chain(compacted.damage(&info.fingerprint, info.chunks))
        .collect();
    let finished = finished_chunks(&manifests, &compacted);
    Ok(DirStatus {
        info,
        manifests,
        finished,
        damage,
        compacted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_file_names() {
        assert_eq!(merged_part(3, 17), "chunk-000003-000017");
        assert_eq!(parse_part("chunk-000003-000017.parquet"), Some((3, 17)));
        assert_eq!(parse_part("chunk-000003.parquet"), None);
        assert_eq!(parse_part("chunk-00000x-000017.parquet"), None);
        assert_eq!(chunk_id("chunk-000003.parquet"), Some(3));
        assert_eq!(chunk_id("chunk-000003-000017.parquet"), None);
        // A merged file sorts where its first chunk's file would.
        let mut names = [
            "chunk-000004.parquet",
            "chunk-000000-000003.parquet",
            "chunk-000008-000009.parquet",
            "chunk-000005.parquet",
        ];
        names.sort();
        assert_eq!(names[0], "chunk-000000-000003.parquet");
        assert_eq!(names[3], "chunk-000008-000009.parquet");
    }

    #[test]
    fn groups_are_found_by_chunk_and_checked_for_order() {
        let g = |first, last| Group {
            first,
            last,
            files: Vec::new(),
        };
        let c = Compacted {
            fingerprint: "f".into(),
            groups: vec![g(0, 3), g(6, 6), g(7, 9)],
        };
        assert_eq!(c.group_of(2).map(|g| g.first), Some(0));
        assert!(c.group_of(4).is_none() && c.group_of(10).is_none());
        assert_eq!(c.group_of(8).map(|g| g.first), Some(7));
        assert_eq!(c.chunks().count(), 8);
        assert!(c.damage("f", 10).is_none());
        assert!(c.damage("f", 9).is_some());
        assert!(c.damage("g", 10).is_some());
        let overlap = Compacted {
            fingerprint: "f".into(),
            groups: vec![g(0, 3), g(3, 5)],
        };
        assert!(overlap.damage("f", 10).is_some());
    }
}
