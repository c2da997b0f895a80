//! Output folders written whole or not at all.
//!
//! A command opens its output folder with [`Staged::open`], naming the files
//! it may write. The folder is checked (and created) before any simulation
//! starts: a path that is not a folder, a folder that cannot be written, or a
//! folder that already holds something (unless `--force`) is refused at once.
//! Each file is then written under a temporary name in that folder
//! (`.selftune-part-<name>`, so the rename stays on one file system) and
//! [`Staged::commit`] renames them all into place. If anything fails before
//! the commit — a full disk, a plot that cannot be drawn, a run that cannot
//! be set up — dropping the [`Staged`] removes every temporary file, and the
//! folder itself if this command created it: a failed command leaves nothing
//! of its own behind.
//!
//! With `--force` a non-empty folder is accepted; at the commit, the files of
//! this command's list that it did not write this time (an old
//! `identification.csv`, the plots of a run with plots) are removed, so the
//! folder never mixes two runs. Other files are left alone.
//!
//! Whatever draws the bytes (the CSV and JSON writers here, the plots) only
//! ever sees a path: [`Staged::file`] and [`Staged::stem`] hand out the
//! temporary one.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};

/// The prefix of a file being written.
const PART: &str = ".selftune-part-";

/// An output folder whose files are renamed into place together.
#[derive(Debug)]
pub struct Staged {
    dir: PathBuf,
    created: bool,
    /// `(temporary, final)` pairs, in the order they were handed out.
    parts: Vec<(PathBuf, PathBuf)>,
    /// Every file name this command may write (for `--force`).
    owned: Vec<String>,
    force: bool,
    committed: bool,
}

impl Staged {
    /// Checks and opens the output folder `dir` for a command that may write
    /// the files `owned` (names relative to `dir`).
    ///
    /// # Errors
    ///
    /// If `dir` exists and is not a folder; if it holds anything and `force`
    /// is false; if, with `force`, one of `owned` is taken by a folder; if
    /// the folder cannot be created or written.
    pub fn open(dir: &Path, owned: &[String], force: bool) -> Result<Self> {
        let shown = dir.display();
        let created = match fs::metadata(dir) {
            Ok(m) if !m.is_dir() => {
                return Err(anyhow!("the output {shown} exists and is not a folder"));
            }
            Ok(_) => false,
            Err(_) => true,
        };
        if !created {
            let entries: Vec<String> = fs::read_dir(dir)
                .with_context(|| format!("cannot read the folder {shown}"))?
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            if !entries.is_empty() && !force {
                let mut some = entries.clone();
                some.sort();
                let more = if some.len() > 3 {
                    format!(" and {} more", some.len() - 3)
                } else {
                    String::new()
                };
                some.truncate(3);
                return Err(anyhow!(
                    "the output folder {shown} is not empty (it holds {}{more}); choose another \
                     --out, or pass --force to replace the files this command writes",
                    some.join(", ")
                ));
            }
            for name in owned {
                let p = dir.join(name);
                if fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir()) {
                    return Err(anyhow!(
                        "cannot write {}: a folder of that name is in the way",
                        p.display()
                    ));
                }
            }
        }
        fs::create_dir_all(dir).with_context(|| format!("cannot create the folder {shown}"))?;
        let staged = Self {
            dir: dir.to_path_buf(),
            created,
            parts: Vec::new(),
            owned: owned.to_vec(),
            force,
            committed: false,
        };
        // Can the folder be written? (A read-only folder fails here, before any run.)
        let probe = dir.join(format!("{PART}probe"));
        fs::write(&probe, b"").with_context(|| format!("cannot write into the folder {shown}"))?;
        let _ = fs::remove_file(&probe);
        Ok(staged)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The temporary path to write `name` to (renamed to `dir/name` by
    /// [`commit`](Self::commit)).
    pub fn file(&mut self, name: &str) -> PathBuf {
        let tmp = self.dir.join(format!("{PART}{name}"));
        self.parts.push((tmp.clone(), self.dir.join(name)));
        tmp
    }

    /// The temporary stem for a writer that adds the extensions `exts` to
    /// a stem (the plots: `stem.png`, `stem.svg`).
    pub fn stem(&mut self, stem: &str, exts: &[&str]) -> PathBuf {
        for ext in exts {
            self.parts.push((
                self.dir.join(format!("{PART}{stem}.{ext}")),
                self.dir.join(format!("{stem}.{ext}")),
            ));
        }
        self.dir.join(format!("{PART}{stem}"))
    }

    /// Renames every file into place (with `force`, first removing the
    /// files of the command's list not written this time).
    ///
    /// # Errors
    ///
    /// If a rename or a removal fails; the files not yet renamed are removed.
    pub fn commit(mut self) -> Result<()> {
        if self.force {
            for name in &self.owned {
                let p = self.dir.join(name);
                let written = self.parts.iter().any(|(_, f)| *f == p);
                if !written && fs::symlink_metadata(&p).is_ok() {
                    fs::remove_file(&p)
                        .with_context(|| format!("cannot remove the old {}", p.display()))?;
                }
            }
        }
        for (tmp, fin) in &self.parts {
            fs::rename(tmp, fin).with_context(|| format!("writing {}", fin.display()))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        for (tmp, _) in &self.parts {
            let _ = fs::remove_file(tmp);
        }
        if self.created {
            // Only what this command created: the folder is empty now unless
            // someone else wrote into it meanwhile (then it stays).
            let _ = fs::remove_dir(&self.dir);
        }
    }
}

/// Writes one file at `path` whole or not at all: to a temporary name beside
/// it, renamed into place once written (for the outputs outside a [`Staged`]
/// folder: `identify --out`, the paper's files).
///
/// # Errors
///
/// If `write` fails (the temporary file is removed) or the rename fails.
pub fn write_file(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| anyhow!("{} is not a file name", path.display()))?;
    let tmp = path.with_file_name(format!("{PART}{name}"));
    match write(&tmp) {
        Ok(()) => fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display())),
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// The folder name, inside the output folder, that a [`StagedTree`] writes to.
const TREE: &str = ".selftune-part-tree";

/// An output folder with subfolders (the paper job's), written whole or not
/// at all: everything is written under a staging folder inside it
/// (`.selftune-part-tree`) and moved into place file by file once the job
/// has succeeded, each file by one rename (a file of a previous run with the
/// same name is replaced, other files are left alone). If the job fails,
/// dropping the [`StagedTree`] removes the staging folder, and the output
/// folder itself if this command created it: the folder is as it was.
#[derive(Debug)]
pub struct StagedTree {
    dir: PathBuf,
    stage: PathBuf,
    created: bool,
    committed: bool,
}

impl StagedTree {
    /// Checks and opens the output folder `dir` (created if missing), with an
    /// empty staging folder inside it.
    ///
    /// # Errors
    ///
    /// If `dir` exists and is not a folder, or the folders cannot be created.
    pub fn open(dir: &Path) -> Result<Self> {
        let shown = dir.display();
        let created = match fs::metadata(dir) {
            Ok(m) if !m.is_dir() => {
                return Err(anyhow!("the output {shown} exists and is not a folder"));
            }
            Ok(_) => false,
            Err(_) => true,
        };
        fs::create_dir_all(dir).with_context(|| format!("cannot create the folder {shown}"))?;
        let stage = dir.join(TREE);
        if fs::symlink_metadata(&stage).is_ok() {
            // left by an interrupted run: it is this command's own
            remove_any(&stage).with_context(|| format!("cannot remove {}", stage.display()))?;
        }
        fs::create_dir(&stage).with_context(|| format!("cannot write in the folder {shown}"))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            stage,
            created,
            committed: false,
        })
    }

    /// The staging folder the job writes to.
    pub fn path(&self) -> &Path {
        &self.stage
    }

    /// Moves every staged file into place and removes the staging folder.
    ///
    /// # Errors
    ///
    /// If a file cannot be moved (the files not yet moved are removed with the
    /// staging folder).
    pub fn commit(mut self) -> Result<()> {
        self.committed = true;
        let moved = publish(&self.stage, &self.dir);
        let _ = fs::remove_dir_all(&self.stage);
        moved
    }
}

impl Drop for StagedTree {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = fs::remove_dir_all(&self.stage);
        if self.created {
            let _ = fs::remove_dir(&self.dir);
        }
    }
}

/// Removes a file, a symbolic link or a folder tree.
fn remove_any(path: &Path) -> std::io::Result<()> {
    if fs::symlink_metadata(path)?.is_dir() {
        fs::remove_dir_all(path)
    } else {
        fs::remove_file(path)
    }
}

/// Moves the files under `from` to the same relative paths under `to`,
/// creating folders as needed.
fn publish(from: &Path, to: &Path) -> Result<()> {
    let mut entries: Vec<_> = fs::read_dir(from)
        .with_context(|| format!("cannot read {}", from.display()))?
        .filter_map(|e| e.ok())
        .collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let src = e.path();
        let dst = to.join(e.file_name());
        if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            fs::create_dir_all(&dst)
                .with_context(|| format!("cannot create the folder {}", dst.display()))?;
            publish(&src, &dst)?;
        } else {
            fs::rename(&src, &dst).with_context(|| format!("writing {}", dst.display()))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("selftune-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    /// The paper's folder: a failed job leaves a previous run's files as they
    /// were (and no staging folder); a job that succeeds replaces the files
    /// it wrote, in subfolders too, and leaves other files alone.
    #[test]
    fn a_staged_tree_is_published_whole_or_not_at_all() {
        let d = temp("tree");
        fs::create_dir_all(d.join("traces")).unwrap();
        fs::write(d.join("report.md"), "old").unwrap();
        fs::write(d.join("traces/a.csv"), "old").unwrap();
        fs::write(d.join("notes.txt"), "mine").unwrap();
        let write = |t: &StagedTree| {
            fs::create_dir_all(t.path().join("traces")).unwrap();
            fs::write(t.path().join("report.md"), "new").unwrap();
            fs::write(t.path().join("traces/a.csv"), "new").unwrap();
            fs::write(t.path().join("traces/b.csv"), "new").unwrap();
        };
        // a job that fails after writing everything: nothing changes
        let t = StagedTree::open(&d).unwrap();
        write(&t);
        drop(t);
        assert_eq!(fs::read_to_string(d.join("report.md")).unwrap(), "old");
        assert_eq!(fs::read_to_string(d.join("traces/a.csv")).unwrap(), "old");
        assert!(!d.join("traces/b.csv").exists());
        assert!(!d.join(TREE).exists());
        // a stale staging folder of an interrupted run is cleared, and a job
        // that succeeds is published
        fs::create_dir_all(d.join(TREE).join("plots")).unwrap();
        fs::write(d.join(TREE).join("plots/stale.png"), "x").unwrap();
        let t = StagedTree::open(&d).unwrap();
        write(&t);
        t.commit().unwrap();
        assert_eq!(fs::read_to_string(d.join("report.md")).unwrap(), "new");
        assert_eq!(fs::read_to_string(d.join("traces/a.csv")).unwrap(), "new");
        assert_eq!(fs::read_to_string(d.join("traces/b.csv")).unwrap(), "new");
        assert_eq!(fs::read_to_string(d.join("notes.txt")).unwrap(), "mine");
        assert!(!d.join("plots").exists() && !d.join(TREE).exists());
        // a folder this command created is removed again if the job fails
        let fresh = temp("tree-fresh");
        drop(StagedTree::open(&fresh).unwrap());
        assert!(!fresh.exists());
        // an output that is a file is refused before anything runs
        assert!(StagedTree::open(&d.join("notes.txt")).is_err());
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn a_dropped_stage_leaves_nothing_and_a_commit_leaves_only_the_files() {
        let d = temp("drop");
        let owned = vec!["a.csv".to_string(), "b.csv".to_string()];
        let mut s = Staged::open(&d, &owned, false).unwrap();
        fs::write(s.file("a.csv"), "x").unwrap();
        drop(s);
        assert!(!d.exists(), "the folder this stage created is removed");
        let mut s = Staged::open(&d, &owned, false).unwrap();
        fs::write(s.file("a.csv"), "x").unwrap();
        s.commit().unwrap();
        let names: Vec<_> = fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.csv")]);
        // Non-empty: refused, then with force the stale file of the list goes.
        assert!(Staged::open(&d, &owned, false).is_err());
        fs::write(d.join("b.csv"), "old").unwrap();
        fs::write(d.join("notes.txt"), "mine").unwrap();
        let mut s = Staged::open(&d, &owned, true).unwrap();
        fs::write(s.file("a.csv"), "new").unwrap();
        s.commit().unwrap();
        assert_eq!(fs::read_to_string(d.join("a.csv")).unwrap(), "new");
        assert!(!d.join("b.csv").exists());
        assert!(d.join("notes.txt").exists());
    }
}
