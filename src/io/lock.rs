//! One writer per result directory, or per shard of one: advisory `flock`
//! locks on hidden files in the directory, held for the whole run and
//! released by the kernel however the process ends (`kill -9` included), so
//! a lock is never stale.
//!
//! An unsharded run holds the directory lock exclusively. Shards of one
//! scan run side by side: each holds the directory lock shared and its own
//! shard lock exclusively, so two copies of one shard, or an unsharded run
//! beside shards, refuse each other. Which scenario a directory holds is
//! settled by [`crate::io::manifest::ScanDir::open`] under the lock.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::io::temp;

/// The directory lock's file name.
pub const DIR_LOCK: &str = ".gearscan.lock";

/// The lock file of shard `shard` of `shards`.
pub fn shard_lock(shard: usize, shards: usize) -> String {
    format!(".gearscan-shard-{shard:03}-of-{shards:03}.lock")
}

/// True when `name` is one of the lock files gearscan keeps in a result
/// directory.
pub fn is_lock_file(name: &str) -> bool {
    name == DIR_LOCK
        || name
            .strip_prefix(".gearscan-shard-")
            .and_then(|r| r.strip_suffix(".lock"))
            .and_then(|r| r.split_once("-of-"))
            .is_some_and(|(i, n)| {
                [i, n]
                    .iter()
                    .all(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
            })
}

/// Locks held on a directory; dropping it releases them.
#[derive(Debug)]
pub struct DirLock {
    _files: Vec<File>,
}

fn open(path: &Path) -> Result<File> {
    OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|e| Error::OutputDir {
            path: path.parent().unwrap_or(path).into(),
            why: format!("cannot hold a lock file: {e}"),
        })
}

/// Who holds the lock of `path` (the pid and host it wrote), if it says.
fn holder(path: &Path) -> Option<String> {
    let mut text = String::new();
    File::open(path).ok()?.read_to_string(&mut text).ok()?;
    let text = text.trim();
    (!text.is_empty() && text.len() < 200).then(|| crate::error::escape_controls(text).into_owned())
}

/// Write this process as the holder of exclusively locked `f`.
fn claim(f: &mut File) {
    // Best effort: the lock holds without it; it only names the holder.
    let _ = f.set_len(0);
    let _ = f.rewind();
    let _ = write!(f, "gearscan pid {} on {}", std::process::id(), temp::host());
    let _ = f.sync_all();
}

/// The shards holding their locks in `dir` now, as "shard I/N (holder)".
fn running_shards(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|n| n != DIR_LOCK && is_lock_file(n))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
        .into_iter()
        .filter_map(|n| {
            let path = dir.join(&n);
            let f = File::open(&path).ok()?;
            match f.try_lock_shared() {
                Err(TryLockError::WouldBlock) => {
                    let (i, k) = n
                        .strip_prefix(".gearscan-shard-")?
                        .strip_suffix(".lock")?
                        .split_once("-of-")?;
                    let (i, k) = (i.parse::<usize>().ok()?, k.parse::<usize>().ok()?);
                    let who = holder(&path).unwrap_or_else(|| "gearscan".into());
                    Some(format!("shard {i}/{k} ({who})"))
                }
                _ => None,
            }
        })
        .collect()
}

/// Lock `dir` (which exists) for a writer of shard `shard` of `shards`
/// (`shards` 1: unsharded). A lock held by another run is a one-line
/// refusal naming it.
pub fn lock(dir: &Path, shard: usize, shards: usize) -> Result<DirLock> {
    let refuse = |why: String| Error::OutputDir {
        path: dir.into(),
        why,
    };
    let dir_path: PathBuf = dir.join(DIR_LOCK);
    let mut main = open(&dir_path)?;
    if shards <= 1 {
        match main.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let shards = running_shards(dir);
                let who = if shards.is_empty() {
                    holder(&dir_path).unwrap_or_else(|| "another gearscan run".into())
                } else {
                    shards.join(", ")
                };
                return Err(refuse(format!(
                    "is in use by {who}; wait for it to finish, or choose a new --out"
                )));
            }
            Err(TryLockError::Error(e)) => return Err(refuse(format!("cannot be locked: {e}"))),
        }
        claim(&mut main);
        return Ok(DirLock { _files: vec![main] });
    }
    match main.try_lock_shared() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let who = holder(&dir_path).unwrap_or_else(|| "another gearscan run".into());
            return Err(refuse(format!(
                "is in use by {who} (an unsharded run); wait for it to finish, or choose a new --out"
            )));
        }
        Err(TryLockError::Error(e)) => return Err(refuse(format!("cannot be locked: {e}"))),
    }
    let own_path = dir.join(shard_lock(shard, shards));
    let mut own = open(&own_path)?;
    match own.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let who = holder(&own_path).unwrap_or_else(|| "another gearscan run".into());
            return Err(refuse(format!(
                "is in use by {who}, running shard {shard}/{shards}; wait for it to finish, or choose a new --out"
            )));
        }
        Err(TryLockError::Error(e)) => return Err(refuse(format!("cannot be locked: {e}"))),
    }
    claim(&mut own);
    Ok(DirLock {
        _files: vec![main, own],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gearscan-lock-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn one_writer_or_distinct_shards() {
        let d = dir("writers");
        let whole = lock(&d, 0, 1).unwrap();
        let e = lock(&d, 0, 1).unwrap_err().to_string();
        assert!(e.contains("in use by gearscan pid"), "{e}");
        assert!(lock(&d, 1, 2).is_err());
        drop(whole);
        let a = lock(&d, 0, 2).unwrap();
        let b = lock(&d, 1, 2).unwrap();
        let e = lock(&d, 1, 2).unwrap_err().to_string();
        assert!(e.contains("shard 1/2"), "{e}");
        let e = lock(&d, 0, 1).unwrap_err().to_string();
        assert!(e.contains("shard 0/2") && e.contains("shard 1/2"), "{e}");
        drop((a, b));
        assert!(lock(&d, 0, 1).is_ok());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn lock_file_names() {
        assert!(is_lock_file(DIR_LOCK));
        assert!(is_lock_file(&shard_lock(3, 8)));
        assert!(!is_lock_file(".gearscan-shard-x-of-8.lock"));
        assert!(!is_lock_file("notes.lock"));
    }
}
