//! Writing an output folder all-or-nothing.
//!
//! Every command that takes `--out DIR` writes through [`write_staged`]: the files are first
//! written into a temporary sibling folder; only if every file was written, and every file
//! can replace what is at its destination, are they moved into `DIR`. On any error `DIR` is
//! left exactly as it was (a half-written set of figures and traces is worse than none).

use std::io;
use std::path::{Path, PathBuf};

/// Why an output file or folder could not be written (`--out DIR`, `export c-module --out`,
/// `reproduce all`'s `index.html`): the path and the I/O error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// `--out DIR` names something that is not a folder.
    #[error("--out {} exists and is not a folder", .dir.display())]
    NotAFolder {
        /// The `--out` path.
        dir: PathBuf,
    },
    /// A folder could not be created (the staging folder, `export c-module --out DIR`).
    #[error("cannot create {}: {source}", .path.display())]
    Create {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The output folder could not be created (`--out DIR` of a reproduction, `index.html`'s
    /// folder).
    #[error("--out {}: {source}", .dir.display())]
    CreateOut {
        /// The folder.
        dir: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A file of an output set could not be written.
    #[error("cannot write {name}: {source}")]
    Write {
        /// The file, as named in messages (its name in the folder, or its path).
        name: String,
        /// The I/O error.
        source: io::Error,
    },
    /// A reproduction's figure or trace could not be written.
    #[error("writing {}: {source}", .path.display())]
    Writing {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A file could not be written or renamed (the message is the path and the error).
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The staging folder could not be moved to where `--out DIR` is to be.
    #[error("cannot rename into {}: {source}", .dir.display())]
    RenameInto {
        /// The `--out` folder.
        dir: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A staged file could not be moved into place.
    #[error("cannot move {} into place: {source}", .path.display())]
    MoveIntoPlace {
        /// Its destination.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The staging folder could not be listed.
    #[error("{source}")]
    ListStaged {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A folder is where a file is to go, or a file where a folder is to go.
    #[error("cannot replace {}: a folder and a file of the same name", .path.display())]
    FolderFileClash {
        /// The destination.
        path: PathBuf,
    },
    /// A report could not be serialized as JSON (`report.json`).
    #[error("{0}")]
    Json(#[from] serde_json::Error),
}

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
/// if missing; other files already in `dir` are kept, same-named files are replaced, a
/// sub-folder is merged into its namesake by the same rules).
///
/// Errors: the writer's own error `E`, or an [`OutputError`] (e.g. a destination that cannot
/// be replaced: a folder where a file is to go) — in both cases nothing in `dir` changes.
pub fn write_staged<F, E>(dir: &Path, write: F) -> Result<(), E>
where
    F: FnOnce(&Path) -> Result<(), E>,
    E: From<OutputError>,
{
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::NotAFolder {
            dir: dir.to_path_buf(),
        }
        .into());
    }
    let tmp = staging_dir(dir);
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|source| OutputError::Create {
        path: tmp.clone(),
        source,
    })?;
    let result = write(&tmp).and_then(|()| commit(&tmp, dir).map_err(E::from));
    let _ = std::fs::remove_dir_all(&tmp);
    result
}

/// Moves every entry of `tmp` into `dir`, after checking that all of them can go there.
fn commit(tmp: &Path, dir: &Path) -> Result<(), OutputError> {
    if !dir.exists() {
        return std::fs::rename(tmp, dir).map_err(|source| OutputError::RenameInto {
            dir: dir.to_path_buf(),
            source,
        });
    }
    let mut moves = Vec::new();
    plan_moves(tmp, dir, &mut moves)?;
    for (src, dest) in moves {
        std::fs::rename(&src, &dest)
            .map_err(|source| OutputError::MoveIntoPlace { path: dest, source })?;
    }
    Ok(())
}

/// Adds to `moves` the renames that put the entries of `tmp` into the existing folder `dir`:
/// a file replaces a file of the same name, a folder goes in whole if `dir` has none of its
/// name and is merged into it entry by entry (the same rules, recursively) if it has one
/// (`reproduce all --out DIR` twice: `DIR/afc-diso/` is refilled). A folder where a file is to
/// go, or a file where a folder is to go, is an error, found before anything moves.
fn plan_moves(
    tmp: &Path,
    dir: &Path,
    moves: &mut Vec<(PathBuf, PathBuf)>,
) -> Result<(), OutputError> {
    let listing = |source| OutputError::ListStaged {
        path: tmp.to_path_buf(),
        source,
    };
    for entry in std::fs::read_dir(tmp).map_err(listing)? {
        let entry = entry.map_err(listing)?;
        let (src, dest) = (entry.path(), dir.join(entry.file_name()));
        let (src_is_dir, dest_is_dir) = (src.is_dir(), dest.is_dir());
        if src_is_dir && dest_is_dir {
            plan_moves(&src, &dest, moves)?;
        } else if !dest.exists() || !(src_is_dir || dest_is_dir) {
            moves.push((src, dest));
        } else {
            return Err(OutputError::FolderFileClash { path: dest });
        }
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
            Err(OutputError::FolderFileClash {
                path: "boom".into(),
            })
        });
        // the writer's own error comes back unchanged
        assert!(
            matches!(&r, Err(OutputError::FolderFileClash { path }) if path == Path::new("boom")),
            "{r:?}"
        );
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
        let r = write_staged(&d, |t| -> Result<(), OutputError> {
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

    /// `reproduce all --out DIR` into a DIR that has the paper folders already: each is
    /// refilled (same names replaced, others kept); a file where a folder goes is an error
    /// before anything moves.
    #[test]
    fn sub_folders_merge_into_existing_ones() {
        let d = scratch("merge");
        let write = |t: &Path, body: &str| -> Result<(), OutputError> {
            let io = |path: PathBuf| move |source| OutputError::Io { path, source };
            let paper = t.join("paper");
            std::fs::create_dir_all(&paper).map_err(io(paper.clone()))?;
            std::fs::write(paper.join("a.csv"), body).map_err(io(paper.join("a.csv")))?;
            std::fs::write(t.join("index.html"), body).map_err(io(t.join("index.html")))
        };
        write_staged(&d, |t| write(t, "x")).unwrap();
        std::fs::write(d.join("paper").join("old.csv"), "kept").unwrap();
        write_staged(&d, |t| write(t, "y")).unwrap();
        let read = |p: &str| std::fs::read_to_string(d.join(p)).unwrap();
        assert_eq!(read("paper/a.csv"), "y");
        assert_eq!(read("index.html"), "y");
        assert_eq!(read("paper/old.csv"), "kept");

        let f = scratch("merge-file");
        std::fs::create_dir_all(&f).unwrap();
        std::fs::write(f.join("paper"), "a file").unwrap();
        let r = write_staged(&f, |t| write(t, "z"));
        assert!(r.is_err_and(|e| e.to_string().contains("paper")));
        assert!(
            !f.join("index.html").exists(),
            "nothing may be moved in on failure"
        );
        std::fs::remove_dir_all(&d).unwrap();
        std::fs::remove_dir_all(&f).unwrap();
    }

    #[test]
    fn success_creates_or_fills_the_folder() {
        let d = scratch("ok");
        let write = |t: &Path, body: &str| {
            std::fs::write(t.join("a.csv"), body).map_err(|source| OutputError::Write {
                name: "a.csv".into(),
                source,
            })
        };
        write_staged(&d, |t| write(t, "x")).unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "x");
        write_staged(&d, |t| write(t, "z")).unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "z");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
