//! A command whose reader goes away (`drillvision table1 ... | head -1`) must end quietly, as any
//! Unix filter does, not with a panic message on stderr.
#![cfg(unix)]

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};

#[test]
fn output_into_a_closed_pipe_ends_quietly_without_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_drillvision"))
        .args(["table1", "data/table1.csv", "--format", "json"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn drillvision");
    // Close the read end before the program writes: its first write meets a broken pipe.
    drop(child.stdout.take());
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!stderr.contains("panicked"), "stderr: {stderr}");
    // Either killed by SIGPIPE (the default action) or, had the write raced ahead of the close,
    // a normal success; never the panic exit status 101.
    assert!(
        status.signal() == Some(libc_sigpipe()) || status.success(),
        "status {status:?}, stderr: {stderr}"
    );
}

/// SIGPIPE is 13 on every Unix this crate targets (Linux, macOS, the BSDs).
fn libc_sigpipe() -> i32 {
    13
}
