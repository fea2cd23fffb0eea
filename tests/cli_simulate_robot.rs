//! `drillvision simulate-robot` and `measure --robot`: the pose of a measurement read over
//! KUKAVARPROXY's protocol from the simulated controller (spec/robot-link.md).

mod cli_fixture;

use cli_fixture::{exe, stderr, Fixture};
use std::io::{BufRead, BufReader};
use std::process::{Child, Stdio};

/// A running `simulate-robot` and the address it serves; killed on drop.
struct Served(Child, String);

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn simulate_robot(start: &str) -> Served {
    let mut child = exe()
        .args([
            "simulate-robot",
            "--address",
            "127.0.0.1:0",
            "--seconds",
            "120",
        ])
        .args(["--start", start])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .trim()
        .strip_prefix("serving KUKAVARPROXY on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_owned();
    Served(child, address)
}

#[test]
fn measure_reads_the_pose_from_the_simulated_controller() {
    let f = Fixture::new();
    // The drill TCP at (1000, 500, 800) mm, turned by A = 90 degrees about the base's Z axis.
    let robot = simulate_robot("1000,500,800,90,0,0");
    let out = exe()
        .arg("measure")
        .arg("--calibration")
        .arg(&f.calibration)
        .arg(&f.hole_png)
        .args([
            "--robot",
            &robot.1,
            "--base",
            "10,20,30,0,0,0",
            "--format",
            "json",
        ])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let drill: Vec<f64> = serde_json::from_value(v["hole_drill_mm"].clone()).unwrap();
    let world: Vec<f64> = serde_json::from_value(v["hole_world_mm"].clone()).unwrap();
    // A = 90 degrees maps the tool's (x, y, 0) to the base's (-y, x, 0); then the base offset.
    let want = [
        10.0 + 1000.0 - drill[1],
        20.0 + 500.0 + drill[0],
        30.0 + 800.0,
    ];
    for i in 0..3 {
        assert!((world[i] - want[i]).abs() < 1e-3, "{world:?} vs {want:?}");
    }

    // The record takes the same pose.
    let records = f.path("records.xml");
    let out = exe()
        .arg("measure")
        .arg("--calibration")
        .arg(&f.calibration)
        .arg(&f.hole_png)
        .arg("--records")
        .arg(&records)
        .args([
            "--hole-id",
            "4",
            "--name",
            "H4",
            "--nominal",
            "1010,520,830",
        ])
        .args(["--robot", &robot.1])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    // Nominal = base offset + start position: the world deviation is the hole's offset from
    // the drill TCP, turned by A = 90 degrees (the base offset is identity here).
    let r = &drillvision::measure::records::Records::load(&records)
        .unwrap()
        .records[0];
    assert_eq!((r.hole_id, r.name.as_str()), (4, "H4"));
    let d = &r.deviation_world;
    let want = [-drill[1] - 10.0, drill[0] - 20.0, -30.0];
    for (got, want) in [d.x_mm, d.y_mm, d.z_mm].iter().zip(want) {
        assert!((got - want).abs() < 1e-3, "{d:?} vs {want}");
    }
}

#[test]
fn an_unreachable_controller_and_a_remote_address_are_clear_errors() {
    let f = Fixture::new();
    // A port with nothing behind it: bind one, note it, close it.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let address = format!("127.0.0.1:{port}");
    let out = exe()
        .arg("measure")
        .arg("--calibration")
        .arg(&f.calibration)
        .arg(&f.hole_png)
        .args(["--robot", &address])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(
        e.contains("cannot connect to KUKAVARPROXY") && e.contains(&address),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");

    //= spec/robot-link.md#simulated-controller
    //= type=test
    //# The simulated controller MUST listen on a loopback address unless the user allows
    //# another one explicitly.
    let out = exe()
        .args(["simulate-robot", "--address", "0.0.0.0:0", "--seconds", "0"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--allow-remote"), "{}", stderr(&out));
    let out = exe()
        .args([
            "simulate-robot",
            "--address",
            "0.0.0.0:0",
            "--allow-remote",
            "--seconds",
            "0",
        ])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
}
