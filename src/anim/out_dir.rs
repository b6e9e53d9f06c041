//! The output folder of a job, checked before any work: a run that cannot write its frames must
//! say so at once, not after hours of simulation and rendering.
//!
//! Its parent must exist. On a cluster the output folder is usually on a shared file system; a
//! node where that file system is not mounted would otherwise create the path on its local disk
//! and render frames that nobody collects.

use std::io::Write;
use std::path::Path;

use super::AnimError;

/// Makes sure `dir` is a folder this process can write to, creating it (but not its parent,
/// unless `create_parents`) when it does not exist.
pub fn prepare(dir: &Path, create_parents: bool) -> Result<(), AnimError> {
    let not_a_folder = || AnimError::Frames(format!("{}: exists and is not a folder", dir.display()));
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(not_a_folder()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let parent = dir.parent().filter(|p| !p.as_os_str().is_empty());
            match parent {
                Some(p) if create_parents => std::fs::create_dir_all(p).map_err(AnimError::io(p))?,
                Some(p) if !p.is_dir() => {
                    return Err(AnimError::Frames(format!(
                        "{}: the folder {} does not exist (it is not created: a missing parent \
                         is often an unmounted shared folder)",
                        dir.display(),
                        p.display()
                    )));
                }
                _ => {}
            }
            // Another task of a job array may create it at the same moment.
            match std::fs::create_dir(dir) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => {}
                Err(e) => return Err(AnimError::io(dir)(e)),
            }
        }
        Err(e) => return Err(AnimError::io(dir)(e)),
    }
    // Write permission, a read-only mount, a full quota: only writing tells.
    let probe = crate::output::temp_path(&dir.join(".icefall-write-check"));
    let written = std::fs::File::create(&probe).and_then(|mut f| f.write_all(b"icefall"));
    let _ = std::fs::remove_file(&probe);
    written.map_err(|e| AnimError::Frames(format!("{}: cannot write here ({e})", dir.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_is_made_only_under_an_existing_parent() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        prepare(&out, false).unwrap();
        assert!(out.is_dir());
        prepare(&out, false).unwrap();
        assert_eq!(
            std::fs::read_dir(&out).unwrap().count(),
            0,
            "the probe was left behind"
        );

        let deep = tmp.path().join("not/mounted/out");
        let err = prepare(&deep, false).unwrap_err().to_string();
        assert!(err.contains("does not exist"), "{err}");
        assert!(!tmp.path().join("not").exists());
        prepare(&deep, true).unwrap();
        assert!(deep.is_dir());

        let file = tmp.path().join("file");
        std::fs::write(&file, "x").unwrap();
        assert!(
            prepare(&file, false)
                .unwrap_err()
                .to_string()
                .contains("not a folder")
        );
    }
}
