//! Temporary files that name their writer, and the clean-up of those whose
//! writer is gone.
//!
//! Every file gearscan writes into a result directory is first written as
//! `.<name>.<pid>@<host>.tmp` beside its final name, synced and renamed. The
//! process id and host keep two writers (shards starting together, a
//! second run) off each other's temporaries, and let a later run tell a
//! temporary of a writer still at work (kept) from one left by a process
//! that died (`kill -9`, a crash, a full disk), which [`clean_stale`]
//! removes. Names without a host (`.<name>.<pid>.tmp`) count as this host's;
//! names without a writer (`.<name>.tmp`, from before writers were named)
//! count as stale.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// This host's name as it appears in temporary names: letters, digits, `-`
/// and `.`, anything else as `_` (empty when unknown).
pub fn host() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let raw = fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| fs::read_to_string("/etc/hostname"))
            .unwrap_or_default();
        raw.trim()
            .chars()
            .take(64)
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    })
}

/// The temporary path `path` is written under by this process.
pub fn path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or("file".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}@{}.tmp", std::process::id(), host()))
}

/// Who wrote a temporary file, from its name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Writer {
    /// The final file name it stands for.
    pub name: String,
    /// Its process id and host (`None`: a name from before writers were named).
    pub pid: Option<u32>,
    pub host: Option<String>,
}

/// The writer of a temporary named `file_name`, or `None` if the name is
/// not one of gearscan's temporaries.
pub fn parse(file_name: &str) -> Option<Writer> {
    let inner = file_name.strip_prefix('.')?.strip_suffix(".tmp")?;
    if inner.is_empty() {
        return None;
    }
    let (rest, host) = match inner.rsplit_once('@') {
        Some((r, h)) => (r, Some(h.to_string())),
        None => (inner, None),
    };
    let pid = rest
        .rsplit_once('.')
        .and_then(|(n, p)| p.parse::<u32>().ok().map(|p| (n, p)));
    Some(match (pid, host) {
        (Some((name, pid)), host) => Writer {
            name: name.to_string(),
            pid: Some(pid),
            host,
        },
        // `name@x.tmp` without a pid is no name gearscan writes.
        (None, Some(_)) => return None,
        (None, None) => Writer {
            name: rest.to_string(),
            pid: None,
            host: None,
        },
    })
}

/// True when process `pid` of this host is running (Linux: `/proc/PID`);
/// where that cannot be known, every process counts as running.
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return true;
    }
    proc.join(pid.to_string()).exists()
}

impl Writer {
    /// True when the process that wrote it is known to be gone: it is of
    /// this host and not running, or the name carries no writer.
    pub fn is_stale(&self) -> bool {
        let ours = match &self.host {
            Some(h) => !host().is_empty() && h == host(),
            None => true,
        };
        match self.pid {
            None => true,
            Some(pid) => ours && !alive(pid),
        }
    }
}

/// Remove the stale temporaries ([`Writer::is_stale`]) in `dir` (not in its
/// subfolders); returns how many were removed. Nothing else is touched.
pub fn clean_stale(dir: &Path) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let stale = parse(&name).is_some_and(|w| w.is_stale());
        if stale && e.path().is_file() && fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_their_writer() {
        let p = path_for(Path::new("/d/cases/chunk-000003.parquet"));
        let name = p.file_name().unwrap().to_str().unwrap();
        let w = parse(name).unwrap();
        assert_eq!(w.name, "chunk-000003.parquet");
        assert_eq!(w.pid, Some(std::process::id()));
        assert!(!w.is_stale(), "this process is running");
        let old = parse(".scenario.json.12.tmp").unwrap();
        assert_eq!(
            (old.name.as_str(), old.pid, old.host),
            ("scenario.json", Some(12), None)
        );
        assert!(parse(".chunk-000001.parquet.tmp").unwrap().is_stale());
        let other = parse(".chunk-1.parquet.1@elsewhere.example.tmp").unwrap();
        assert!(!other.is_stale(), "another host's process cannot be seen");
        for not in ["notes.txt", ".env", ".tmp", "x.tmp", ".a@b.tmp"] {
            assert_eq!(parse(not), None, "{not}");
        }
    }
}
