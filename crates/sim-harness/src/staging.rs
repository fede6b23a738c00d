//! Writing an output folder all-or-nothing.
//!
//! Every command that takes `--out DIR` writes through [`write_staged`]: the files are first
//! written into a temporary sibling folder; only if every file was written, and every file
//! can replace what is at its destination, are they moved into `DIR`. On any error `DIR` is
//! left exactly as it was (a half-written set of figures and traces is worse than none).

use std::path::{Path, PathBuf};

/// The temporary sibling of `dir` used while writing.
fn staging_dir(dir: &Path) -> PathBuf {
    dir.with_file_name(format!(
        ".{}.tmp-{}",
        dir.file_name()
            .map_or("out".into(), |s| s.to_string_lossy().into_owned()),
        std::process::id()
    ))
}

/// Runs `write(tmp)` on a fresh temporary folder, then moves its files into `dir` (created
/// if missing; other files already in `dir` are kept, same-named files are replaced).
///
/// Errors (as one line of text): the writer's own error, or a destination that cannot be
/// replaced (e.g. a folder where a file is to go) — in both cases nothing in `dir` changes.
pub fn write_staged<F>(dir: &Path, write: F) -> Result<(), String>
where
    F: FnOnce(&Path) -> Result<(), String>,
{
    if dir.exists() && !dir.is_dir() {
        return Err(format!(
            "--out {} exists and is not a folder",
            dir.display()
        ));
    }
    let tmp = staging_dir(dir);
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
    let result = write(&tmp).and_then(|()| commit(&tmp, dir));
    let _ = std::fs::remove_dir_all(&tmp);
    result
}

/// Moves every entry of `tmp` into `dir`, after checking that all of them can go there.
fn commit(tmp: &Path, dir: &Path) -> Result<(), String> {
    if !dir.exists() {
        return std::fs::rename(tmp, dir)
            .map_err(|e| format!("cannot rename into {}: {e}", dir.display()));
    }
    let mut moves = Vec::new();
    for entry in std::fs::read_dir(tmp).map_err(|e| e.to_string())? {
        let entry = entry.map_err(|e| e.to_string())?;
        let dest = dir.join(entry.file_name());
        let src_is_dir = entry.path().is_dir();
        if dest.exists() && (dest.is_dir() || src_is_dir) {
            return Err(format!(
                "cannot replace {}: a folder and a file of the same name",
                dest.display()
            ));
        }
        moves.push((entry.path(), dest));
    }
    for (src, dest) in moves {
        std::fs::rename(&src, &dest)
            .map_err(|e| format!("cannot move {} into place: {e}", dest.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("nanoservo-staging-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn writer_error_leaves_dir_untouched() {
        let d = scratch("err");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("keep.txt"), "old").unwrap();
        let r = write_staged(&d, |t| {
            std::fs::write(t.join("a.csv"), "x").unwrap();
            Err("boom".into())
        });
        assert_eq!(r, Err("boom".to_string()));
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("keep.txt")]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn folder_in_the_way_fails_before_anything_moves() {
        let d = scratch("clash");
        std::fs::create_dir_all(d.join("b.csv")).unwrap();
        let r = write_staged(&d, |t| {
            std::fs::write(t.join("a.csv"), "x").unwrap();
            std::fs::write(t.join("b.csv"), "y").unwrap();
            Ok(())
        });
        assert!(r.is_err());
        assert!(
            !d.join("a.csv").exists(),
            "nothing may be moved in on failure"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn success_creates_or_fills_the_folder() {
        let d = scratch("ok");
        write_staged(&d, |t| {
            std::fs::write(t.join("a.csv"), "x").map_err(|e| e.to_string())
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "x");
        write_staged(&d, |t| {
            std::fs::write(t.join("a.csv"), "z").map_err(|e| e.to_string())
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "z");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
