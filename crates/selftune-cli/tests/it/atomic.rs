//! The atomic output writing (`selftune_cli::atomic`), through its public
//! surface: staged folders and trees, links, devices, FIFOs.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use selftune_cli::atomic::{write_file, Staged, StagedTree, TREE};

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

fn write_text(path: &Path, text: &str) -> Result<()> {
    write_file(path, |tmp| {
        fs::write(tmp, text).with_context(|| format!("writing {}", path.display()))
    })
}

/// A link to a regular file: the target is replaced (atomically, in its
/// folder) and the link stays a link; a dangling link is an error naming
/// it; a folder is an error; a new name is created.
#[cfg(unix)]
#[test]
fn a_link_is_followed_and_a_dangling_one_is_an_error() {
    use std::os::unix::fs::symlink;
    let d = temp("links");
    fs::create_dir_all(d.join("elsewhere")).unwrap();
    let target = d.join("elsewhere/report.md");
    fs::write(&target, "old").unwrap();
    let link = d.join("report.md");
    symlink(&target, &link).unwrap();
    write_text(&link, "new").unwrap();
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(fs::read_to_string(&target).unwrap(), "new");
    let names: Vec<_> = fs::read_dir(d.join("elsewhere"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        names,
        vec![std::ffi::OsString::from("report.md")],
        "no temporary left"
    );
    // the same through a staged folder's commit
    let mut st = Staged::open(&d, &["report.md".to_string()], true).unwrap();
    fs::write(st.file("report.md"), "staged").unwrap();
    st.commit().unwrap();
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(fs::read_to_string(&target).unwrap(), "staged");
    // dangling
    let dangling = d.join("gone.csv");
    symlink(d.join("elsewhere/nothing.csv"), &dangling).unwrap();
    let e = format!("{:#}", write_text(&dangling, "x").unwrap_err());
    assert!(e.contains("dangling") && e.contains("gone.csv"), "{e}");
    assert!(fs::symlink_metadata(&dangling)
        .unwrap()
        .file_type()
        .is_symlink());
    // a folder in the way, and a new file
    let e = format!("{:#}", write_text(&d.join("elsewhere"), "x").unwrap_err());
    assert!(e.contains("is a folder"), "{e}");
    write_text(&d.join("new.csv"), "n").unwrap();
    assert_eq!(fs::read_to_string(d.join("new.csv")).unwrap(), "n");
    let _ = fs::remove_dir_all(&d);
}

/// A FIFO is written through to its reader and stays a FIFO.
#[cfg(unix)]
#[test]
fn a_fifo_is_written_directly() {
    use std::os::unix::fs::FileTypeExt;
    let d = temp("fifo");
    fs::create_dir_all(&d).unwrap();
    let fifo = d.join("pipe");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::read_to_string(fifo).unwrap())
    };
    write_text(&fifo, "through the pipe\n").unwrap();
    assert_eq!(reader.join().unwrap(), "through the pipe\n");
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(
        fs::read_dir(&d).unwrap().count(),
        1,
        "nothing beside the FIFO"
    );
    let _ = fs::remove_dir_all(&d);
}

/// A link to `/dev/full`: the write error (ENOSPC) is an error naming the
/// device, and the device stays a device (never renamed over).
#[cfg(target_os = "linux")]
#[test]
fn a_link_to_dev_full_is_an_error_and_the_device_stays() {
    use std::os::unix::fs::{symlink, FileTypeExt};
    let d = temp("full");
    fs::create_dir_all(&d).unwrap();
    let link = d.join("out.csv");
    symlink("/dev/full", &link).unwrap();
    let e = format!("{:#}", write_text(&link, "x").unwrap_err());
    assert!(e.contains("/dev/full") || e.contains("out.csv"), "{e}");
    assert!(e.contains("No space left"), "{e}");
    // (only through a link in the temporary folder: a broken rule run as
    // root must not be able to replace the real device)
    assert!(fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(fs::read_dir(&d).unwrap().count(), 1);
    let _ = fs::remove_dir_all(&d);
}

/// A target folder that cannot be written (here: a "folder" that is a
/// file, which fails for root too) is an error naming the path, also
/// through a link to it.
#[cfg(unix)]
#[test]
fn an_unwritable_target_folder_is_an_error_naming_the_path() {
    use std::os::unix::fs::symlink;
    let d = temp("ro");
    fs::create_dir_all(&d).unwrap();
    fs::write(d.join("plain"), "").unwrap();
    let p = d.join("plain/out.csv");
    let e = format!("{:#}", write_text(&p, "x").unwrap_err());
    assert!(e.contains("plain/out.csv"), "{e}");
    let link = d.join("link.csv");
    symlink(&p, &link).unwrap();
    let e = format!("{:#}", write_text(&link, "x").unwrap_err());
    assert!(e.contains("link.csv"), "{e}");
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
