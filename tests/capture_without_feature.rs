//! Without the `aravis` feature the capture commands exist and say how to enable them.

#![cfg(not(feature = "aravis"))]

use std::process::Command;

#[test]
fn capture_commands_explain_how_to_enable_the_aravis_feature() {
    for args in [
        vec!["cameras"],
        vec!["capture", "--camera", "x", "-o", "/tmp/none"],
        vec!["live", "--camera", "x", "--calibration", "c.json"],
        vec!["simulate-camera"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_drillvision"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--features aravis"), "{args:?}: {err}");
    }
}
