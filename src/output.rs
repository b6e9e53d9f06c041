//! Crash-safe output: every file is written to a temporary name beside its destination and renamed
//! into place, so a killed run never leaves a half-written file that looks whole.
//!
//! The temporaries being written are listed, so that an interrupt (Ctrl-C, or SIGTERM from a
//! scheduler) can remove them on its way out ([`remove_unfinished`]): an interrupted run leaves
//! its finished files and nothing else.
//! Only a hard kill (SIGKILL, power loss) can leave a `*.partial-*` behind, which is never
//! mistaken for a whole file (a rerun of `sim` removes those of the frames it renders).

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The temporary files being written right now.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn unfinished() -> MutexGuard<'static, Vec<PathBuf>> {
    // A writer that panicked leaves a usable list (a path at most), so poisoning is ignored.
    UNFINISHED.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Deletes every temporary file still being written and returns the lock on the (now empty) list,
/// so that no writer can start another one while the caller exits (hold it until `exit`).
pub fn remove_unfinished() -> MutexGuard<'static, Vec<PathBuf>> {
    let mut list = unfinished();
    for tmp in list.drain(..) {
        let _ = std::fs::remove_file(tmp);
    }
    list
}

/// The temporary name used while `path` is being written: `NAME.partial-PID-TOKEN`. The process
/// id alone is not unique on a shared folder: tasks of a job array on different machines (or in
/// containers, where every task may be process 1) write the same outputs (the trajectory) at
/// once. The token is random for each process.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(format!(
        ".partial-{}-{:016x}",
        std::process::id(),
        process_token()
    ));
    path.with_file_name(name)
}

/// A random number drawn once per process (std's randomly keyed hasher, hashing nothing).
fn process_token() -> u64 {
    use std::hash::BuildHasher;
    static TOKEN: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *TOKEN.get_or_init(|| std::collections::hash_map::RandomState::new().hash_one(()))
}

/// Writes `bytes` to `path` atomically (temporary file + rename). Parent folders are created.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Streams into `path` atomically: `fill` writes through a buffered writer to a temporary file,
/// which is flushed, synced and renamed over `path` only when `fill` succeeds.
pub fn write_atomic_with<F>(path: &Path, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut io::BufWriter<std::fs::File>) -> io::Result<()>,
{
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = temp_path(path);
    unfinished().push(tmp.clone());
    let result = (|| {
        let mut w = io::BufWriter::new(std::fs::File::create(&tmp)?);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    let mut list = unfinished();
    if let Some(i) = list.iter().position(|p| *p == tmp) {
        list.swap_remove(i);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub/out.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn failed_fill_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.txt");
        write_atomic(&p, b"old").unwrap();
        let err = write_atomic_with(&p, |_| Err(io::Error::other("boom")));
        assert!(err.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
