//! A write interrupted by SIGINT leaves no temporary file: the test runs itself as a child that
//! stops in the middle of a write, and sends it a real SIGINT.
#![cfg(unix)]

use pointlight_fileio::{remove_temp_files_on_signals, write_atomic, write_folder_atomic};
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};

/// Set in the child: the output to write, and whether it is a folder.
const CHILD: &str = "POINTLIGHT_TEST_INTERRUPTED_OUTPUT";

/// Tells the parent that the write is under way, then waits for the signal.
fn wait_for_signal() -> ! {
    // libtest may have printed the test's name on this line already.
    println!("writing");
    std::io::stdout().flush().unwrap();
    loop {
        std::thread::sleep(std::time::Duration::from_secs(1));
    }
}

/// In the child, starts the write and never finishes it; in the parent, returns false.
fn run_child(test: &str) -> bool {
    let Some(output) = std::env::var_os(CHILD) else { return false };
    remove_temp_files_on_signals().unwrap();
    let output = Path::new(&output);
    if test.contains("folder") {
        let _ = write_folder_atomic(output, &["a.txt"], |fresh| {
            std::fs::write(fresh.join("a.txt"), "half a report")?;
            wait_for_signal()
        });
    } else {
        let _ = write_atomic(output, |w| {
            w.write_all(b"half a pose3d")?;
            w.flush()?;
            wait_for_signal()
        });
    }
    unreachable!("the write waits for the signal");
}

/// Runs `test` as a child writing `output`, interrupts it mid-write, and returns what the
/// folder held during the write.
fn interrupt(test: &str, dir: &Path, output: &Path) -> Vec<String> {
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", test, "--nocapture", "--test-threads=1"])
        .env(CHILD, output)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = BufReader::new(child.stdout.take().unwrap());
    let (started, wait) = std::sync::mpsc::channel();
    std::thread::spawn(move || started.send(stdout.lines().map_while(Result::ok).any(|l| l.ends_with("writing"))));
    if wait.recv_timeout(std::time::Duration::from_secs(60)) != Ok(true) {
        let _ = child.kill();
        panic!("the child never started writing");
    }
    let during = names(dir);
    let sent = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(2), "ends as SIGINT would: {status:?}");
    during
}

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

#[test]
fn an_interrupted_file_write_leaves_no_temporary_file() {
    let test = "an_interrupted_file_write_leaves_no_temporary_file";
    if run_child(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("out.json");
    std::fs::write(&output, "old").unwrap();
    let during = interrupt(test, dir.path(), &output);
    assert_eq!(during.len(), 2, "{during:?}");
    assert!(during[0].starts_with(".out.json.") && during[0].ends_with(".tmp"), "{during:?}");
    assert_eq!(names(dir.path()), ["out.json"]);
    assert_eq!(std::fs::read_to_string(&output).unwrap(), "old");
}

#[test]
fn an_interrupted_folder_write_leaves_no_temporary_folder() {
    let test = "an_interrupted_folder_write_leaves_no_temporary_folder";
    if run_child(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let during = interrupt(test, dir.path(), &dir.path().join("report"));
    assert_eq!(during.len(), 1, "{during:?}");
    assert!(during[0].starts_with(".report.") && during[0].ends_with(".tmp"), "{during:?}");
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
}
