#![cfg(unix)]
//! `write_atomic` and `write_folder_atomic` on every kind of path: a regular file, nothing, a
//! symlink, a FIFO, a character device, a folder; and what they leave behind when a write fails.

use pointlight_fileio::{check_folder_writable, remove_output, write_atomic, write_folder_atomic};
use std::io::{self, Read};
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::Path;

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

fn write(path: &Path, text: &str) -> io::Result<()> {
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

#[test]
fn a_failed_write_leaves_the_old_file_and_no_temporary_one() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.json");
    write(&path, "old").unwrap();
    let e = write_atomic(&path, |w| {
        w.write_all(b"partial")?;
        Err(io::Error::other("boom"))
    });
    assert!(e.is_err());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
    assert_eq!(names(dir.path()), ["out.json"]);
}

#[test]
fn a_link_planted_under_a_guessable_temporary_name_is_not_followed() {
    // The temporary file was `.out.json.tmp{pid}`, opened following links: a link planted there
    // received the output. Now its name is random and it is created exclusively.
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("victim");
    std::fs::write(&victim, "precious").unwrap();
    std::os::unix::fs::symlink(&victim, dir.path().join(format!(".out.json.tmp{}", std::process::id()))).unwrap();
    let path = dir.path().join("out.json");
    write(&path, "pose3d").unwrap();
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "pose3d");
}

#[test]
fn a_symlinked_output_stays_a_link_and_its_target_is_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real");
    std::fs::create_dir(&real).unwrap();
    let target = real.join("motion.json");
    std::fs::write(&target, "old").unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink("real/motion.json", &link).unwrap();
    write(&link, "new").unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
    assert_eq!(names(&real), ["motion.json"], "the temporary file lives beside the target");
    // A dangling link gets its target created.
    let dangling = dir.path().join("dangling.json");
    std::os::unix::fs::symlink("real/later.json", &dangling).unwrap();
    write(&dangling, "made").unwrap();
    assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_to_string(real.join("later.json")).unwrap(), "made");
}

#[test]
fn a_fifo_is_written_through_and_stays_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out.fifo");
    let status = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(status.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut text = String::new();
            std::fs::File::open(&fifo).unwrap().read_to_string(&mut text).unwrap();
            text
        })
    };
    write(&fifo, "streamed").unwrap();
    assert_eq!(reader.join().unwrap(), "streamed");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(names(dir.path()), ["out.fifo"]);
}

#[test]
fn dev_null_is_written_through_and_stays_a_character_device() {
    // Once renamed over: as root, /dev/null became a regular file.
    let null = Path::new("/dev/null");
    write(null, "discarded").unwrap();
    assert!(std::fs::metadata(null).unwrap().file_type().is_char_device());
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_device_is_a_write_error() {
    let full = Path::new("/dev/full");
    let e = write(full, &"x".repeat(1 << 16)).unwrap_err();
    assert_eq!(e.raw_os_error(), Some(28), "ENOSPC: {e}");
    assert!(std::fs::metadata(full).unwrap().file_type().is_char_device());
}

#[test]
fn a_folder_is_refused_as_a_file_output() {
    let dir = tempfile::tempdir().unwrap();
    let e = write(dir.path(), "x").unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("is a folder"), "{e}");
}

#[test]
fn permissions_are_those_of_a_new_file_or_kept_from_the_old_one() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.json");
    std::fs::write(&plain, "").unwrap();
    let expected = std::fs::metadata(&plain).unwrap().permissions().mode() & 0o777;
    let fresh = dir.path().join("fresh.json");
    write(&fresh, "x").unwrap();
    assert_eq!(std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777, expected, "as File::create");
    std::fs::set_permissions(&fresh, std::fs::Permissions::from_mode(0o640)).unwrap();
    write(&fresh, "y").unwrap();
    assert_eq!(std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777, 0o640);
}

/// Writes each (name, text) into the new folder.
fn fill(texts: &'static [(&'static str, &'static str)]) -> impl FnOnce(&Path) -> io::Result<()> {
    move |fresh| texts.iter().try_for_each(|(name, text)| std::fs::write(fresh.join(name), text))
}

#[test]
fn a_folder_is_written_whole_and_replaces_only_an_earlier_one() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report");
    let files = ["a.json", "b.csv"];
    write_folder_atomic(&report, &files, fill(&[("a.json", "1"), ("b.csv", "1")])).unwrap();
    assert_eq!(names(&report), files);
    write_folder_atomic(&report, &files, fill(&[("a.json", "2")])).unwrap();
    assert_eq!(names(&report), ["a.json"], "the earlier report goes whole");
    assert_eq!(std::fs::read_to_string(report.join("a.json")).unwrap(), "2");
    assert_eq!(names(dir.path()), ["report"], "nothing is left beside it");

    // A failed build leaves the earlier folder as it was, and nothing beside it.
    let e = write_folder_atomic(&report, &files, |fresh| {
        std::fs::write(fresh.join("a.json"), "half")?;
        Err(io::Error::other("boom"))
    });
    assert!(e.is_err());
    assert_eq!(std::fs::read_to_string(report.join("a.json")).unwrap(), "2");
    assert_eq!(names(dir.path()), ["report"]);

    // A folder holding anything else is not the tool's to replace.
    std::fs::write(report.join("notes.txt"), "mine").unwrap();
    let e = write_folder_atomic(&report, &files, fill(&[("a.json", "3")])).unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("notes.txt"), "{e}");
    assert_eq!(names(&report), ["a.json", "notes.txt"]);

    // A symlinked folder stays a link; its target is replaced.
    let real = dir.path().join("real");
    std::fs::create_dir(&real).unwrap();
    let link = dir.path().join("linked");
    std::os::unix::fs::symlink("real", &link).unwrap();
    write_folder_atomic(&link, &files, fill(&[("b.csv", "4")])).unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert_eq!(names(&real), ["b.csv"]);
    assert_eq!(names(dir.path()), ["linked", "real", "report"]);
}

#[test]
fn a_folder_output_is_checked_as_it_would_be_written_and_the_check_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let files = ["a.json"];
    // New beside what exists, or an earlier report: writable.
    check_folder_writable(&dir.path().join("new"), &files).unwrap();
    let report = dir.path().join("report");
    write_folder_atomic(&report, &files, fill(&[("a.json", "1")])).unwrap();
    check_folder_writable(&report, &files).unwrap();
    assert_eq!(names(dir.path()), ["report"], "the check made nothing that stays");
    // The refusals of the write, and a way through a file, before any work.
    std::fs::write(dir.path().join("file"), "x").unwrap();
    std::fs::write(report.join("notes.txt"), "mine").unwrap();
    for (path, needle) in [
        (dir.path().join("file"), "is not a folder".to_string()),
        (dir.path().join("file/report"), "lies under a file".to_string()),
        (
            dir.path().join("missing/report"),
            format!("its folder {} does not exist", dir.path().join("missing").display()),
        ),
        (Path::new(".").to_path_buf(), "is the current folder, or holds it".to_string()),
        (Path::new("..").to_path_buf(), "is the current folder, or holds it".to_string()),
        (report.clone(), "notes.txt".to_string()),
        (Path::new("-").to_path_buf(), "standard output".to_string()),
        (Path::new("/proc/self/report").to_path_buf(), "cannot create a folder in /proc/self".to_string()),
    ] {
        let e = check_folder_writable(&path, &files).unwrap_err();
        assert!(e.to_string().contains(&needle), "{}: {e}", path.display());
    }
    assert_eq!(names(dir.path()), ["file", "report"]);
    // Nor is a missing folder made by the write.
    let e = write_folder_atomic(&dir.path().join("missing/report"), &files, fill(&[])).unwrap_err();
    assert!(e.to_string().contains("does not exist"), "{e}");
}

#[test]
fn dev_stdout_redirected_to_a_file_is_appended_to_not_replaced() {
    // `-o /dev/stdout >> log`: the log keeps its lines, and the output follows them.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    std::fs::write(&log, "earlier\n").unwrap();
    let appending = std::fs::OpenOptions::new().append(true).open(&log).unwrap();
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "writes_to_dev_stdout_when_asked", "--nocapture", "--test-threads=1", "-q"])
        .env("POINTLIGHT_TEST_WRITE_DEV_STDOUT", "1")
        .stdout(appending)
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("earlier\n") && text.contains("pose3d\n"), "{text:?}");
    assert_eq!(names(dir.path()), ["log"]);
}

/// The child of the test above: writes through `/dev/stdout`.
#[test]
fn writes_to_dev_stdout_when_asked() {
    if std::env::var_os("POINTLIGHT_TEST_WRITE_DEV_STDOUT").is_some() {
        write(Path::new("/dev/stdout"), "pose3d\n").unwrap();
    }
}

#[test]
fn removing_an_output_removes_what_a_write_would_replace() {
    // annotate removes its output while no frame is complete: once a plain remove_file, which
    // took a symlink (the next save wrote a file in its place) or, as root, /dev/null itself.
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("real.json");
    std::fs::write(&target, "stale").unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink("real.json", &link).unwrap();
    remove_output(&link).unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert!(!target.exists());
    let fifo = dir.path().join("out.fifo");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    remove_output(&fifo).unwrap();
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    remove_output(Path::new("/dev/null")).unwrap();
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    remove_output(&dir.path().join("nothing.json")).unwrap();
    assert_eq!(remove_output(dir.path()).unwrap_err().kind(), io::ErrorKind::InvalidInput);
}
