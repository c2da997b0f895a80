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
//!
//! Only a regular file is ever replaced by a rename ([`destination`]): a
//! symbolic link is followed and its target replaced atomically in the
//! target's own folder (the link stays); something that is not a regular
//! file (a device such as `/dev/full`, a FIFO, `/dev/stdout`) is written
//! directly, and its write errors are errors naming the path. A dangling link,
//! a folder in the way and an unwritable folder are errors naming the path.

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
            place(tmp, fin)?;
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

/// Where the bytes for an output path go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// A regular file (or none yet) at this path, the link resolved:
    /// replaced by a rename from a temporary file in its own folder.
    Replace(PathBuf),
    /// Not a regular file (a device, a FIFO, a terminal, `/dev/stdout`):
    /// opened and written directly, never renamed over.
    Direct(PathBuf),
}

/// Where writing `path` goes: a symbolic link is followed (to the regular
/// file it names, replaced in that file's folder); something that exists and
/// is not a regular file is written directly.
///
/// # Errors
///
/// A dangling link, a folder at `path`, or a path whose status cannot be read,
/// each naming the path.
pub fn destination(path: &Path) -> Result<Destination> {
    let shown = path.display();
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(anyhow!("cannot write {shown}: it is a folder")),
        Ok(m) if m.is_file() => {
            let link = fs::symlink_metadata(path).is_ok_and(|l| l.file_type().is_symlink());
            if link {
                let real = fs::canonicalize(path)
                    .with_context(|| format!("cannot resolve the link {shown}"))?;
                Ok(Destination::Replace(real))
            } else {
                Ok(Destination::Replace(path.to_path_buf()))
            }
        }
        Ok(_) => Ok(Destination::Direct(path.to_path_buf())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if fs::symlink_metadata(path).is_ok() {
                Err(anyhow!(
                    "cannot write {shown}: it is a dangling symbolic link (its target does not exist)"
                ))
            } else {
                Ok(Destination::Replace(path.to_path_buf()))
            }
        }
        Err(e) => Err(e).with_context(|| format!("cannot write {shown}")),
    }
}

/// The temporary name for `real` in its own folder.
fn part_beside(real: &Path) -> Result<PathBuf> {
    let name = real
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| anyhow!("{} is not a file name", real.display()))?;
    Ok(real.with_file_name(format!("{PART}{name}")))
}

/// Writes the bytes of the file `from` to the non-regular file `to`, directly
/// (no truncation, no rename: a device or a FIFO stays what it is).
fn write_through(from: &Path, to: &Path) -> Result<()> {
    use std::io::Write as _;
    let bytes = fs::read(from).with_context(|| format!("reading {}", from.display()))?;
    let mut f = fs::OpenOptions::new()
        .write(true)
        .open(to)
        .with_context(|| format!("cannot open {} for writing", to.display()))?;
    f.write_all(&bytes)
        .and_then(|()| f.flush())
        .with_context(|| format!("writing {}", to.display()))
}

/// Puts the written file `tmp` in place at `fin` by [`destination`]'s rule:
/// a rename onto a regular file (in the link target's folder for a link),
/// the bytes written through to anything else. `tmp` is gone afterwards.
///
/// # Errors
///
/// As [`destination`], or if the rename or the write fails (naming `fin`).
pub fn place(tmp: &Path, fin: &Path) -> Result<()> {
    let result = match destination(fin) {
        Ok(Destination::Replace(real)) if real == fin => {
            fs::rename(tmp, fin).with_context(|| format!("writing {}", fin.display()))
        }
        Ok(Destination::Replace(real)) => {
            // a link: a temporary file beside the target, renamed onto it
            part_beside(&real).and_then(|beside| {
                let r = fs::copy(tmp, &beside)
                    .map(|_| ())
                    .and_then(|()| fs::rename(&beside, &real))
                    .with_context(|| {
                        format!(
                            "writing {} (the target of {})",
                            real.display(),
                            fin.display()
                        )
                    });
                if r.is_err() {
                    let _ = fs::remove_file(&beside);
                }
                r
            })
        }
        Ok(Destination::Direct(p)) => write_through(tmp, &p),
        Err(e) => Err(e),
    };
    let _ = fs::remove_file(tmp);
    result
}

/// Writes one file at `path` whole or not at all (for the outputs outside a
/// [`Staged`] folder: `identify --out`, the paper's files). A regular file
/// (a link's target) is written under a temporary name in its folder and
/// renamed into place once written; anything else ([`Destination::Direct`])
/// is written directly from a temporary file in the system's temporary
/// folder.
///
/// # Errors
///
/// As [`destination`]; if `write` fails (the temporary file is removed), the
/// temporary file cannot be created, or the rename or the write fails.
pub fn write_file(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let (tmp, dest) = match destination(path)? {
        Destination::Replace(real) => (part_beside(&real)?, Some(real)),
        Destination::Direct(p) => {
            let name = p
                .file_name()
                .map_or_else(|| "out".to_string(), |n| n.to_string_lossy().into_owned());
            let tmp = std::env::temp_dir().join(format!("{PART}{}-{name}", std::process::id()));
            (tmp, None)
        }
    };
    match write(&tmp) {
        Ok(()) => match dest {
            Some(real) => {
                fs::rename(&tmp, &real).with_context(|| format!("writing {}", path.display()))
            }
            None => {
                let r = write_through(&tmp, path);
                let _ = fs::remove_file(&tmp);
                r
            }
        },
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// The folder name, inside the output folder, that a [`StagedTree`] writes to.
pub const TREE: &str = ".selftune-part-tree";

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
            place(&src, &dst)?;
        }
    }
    Ok(())
}
