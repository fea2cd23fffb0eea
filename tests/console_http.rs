//! HTTP-level tests of every action of the operator console (`drillvision serve`) on the
//! simulated cell: requests as a browser sends them, over TCP to an in-process console.
#![cfg(feature = "console")]

mod console_common;

use console_common::{request, TestConsole};
use drillvision::calib::Calibration;
use drillvision::measure::records::Records;
use serde_json::Value;
use std::io::{Read, Write};
use std::time::Duration;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

//= spec/console.md#pages
//= type=test
//# The console MUST serve its pages from the binary, with no file or build step outside it.
#[test]
fn the_page_and_its_assets_come_from_the_binary() {
    let c = TestConsole::start(None);
    let r = c.get("/", &[]);
    assert_eq!(r.status, 200);
    let page = r.text();
    for tab in ["Configuration", "Calibration", "Measurement", "Uncertainty"] {
        assert!(page.contains(tab), "page lacks {tab}");
    }
    assert!(r
        .header("content-security-policy")
        .unwrap()
        .contains("default-src 'self'"));
    assert_eq!(r.header("x-frame-options"), Some("DENY"));
    assert!(c.get("/app.js", &[]).text().contains("/api/live"));
    assert!(c.get("/style.css", &[]).text().contains(".page"));
}

/// Calibration page: light, camera, view, calibrate (k_x, k_y of the simulated cell's true
/// camera: 0.0216 and 0.02174 mm/px), save; Measurement page: non-iterative and iterative
/// measurement with each image, the record appended, the table of records.
#[test]
fn calibrate_then_measure_and_record_on_the_simulated_cell() {
    let c = TestConsole::start(None);
    let s = c.claim();
    assert_eq!(c.state(&s)["you"], "controller");

    let r = c.act(&s, "/api/light", r#"{"on": true, "level": 0.8}"#);
    assert_eq!(r.status, 200, "{}", r.text());
    let r = c.act(
        &s,
        "/api/camera",
        r#"{"exposure_us": 2500, "gain_db": 1.0}"#,
    );
    assert_eq!(r.status, 200, "{}", r.text());
    let st = c.state(&s);
    assert_eq!(f(&st["light_level"]), 0.8);
    assert_eq!(f(&st["exposure_us"]), 2500.0);
    assert_eq!(f(&st["gain_db"]), 1.0);
    // Out of range: refused, nothing changed.
    assert_eq!(
        c.act(&s, "/api/light", r#"{"on": true, "level": 1.5}"#)
            .status,
        400
    );
    assert_eq!(
        c.act(&s, "/api/camera", r#"{"exposure_us": -1, "gain_db": 0}"#)
            .status,
        400
    );
    assert_eq!(f(&c.state(&s)["light_level"]), 0.8);
    c.act(&s, "/api/light", r#"{"on": true, "level": 1.0}"#);
    c.act(&s, "/api/camera", r#"{"exposure_us": 2000, "gain_db": 0}"#);

    // No calibration yet: measuring is refused.
    let r = c.act(
        &s,
        "/api/measure",
        r#"{"mode": "non-iterative", "record": false}"#,
    );
    assert_eq!(r.status, 400, "{}", r.text());
    assert!(r.text().contains("calibrat"));

    assert_eq!(c.act(&s, "/api/view", r#"{"view": "board"}"#).status, 200);
    c.run_job(&s, "/api/calibrate", "{}");
    let st = c.state(&s);
    let cal = &st["calibration"];
    assert!(
        (f(&cal["kx_mm_per_px"]) / 0.0216 - 1.0).abs() < 2e-4,
        "{cal}"
    );
    assert!(
        (f(&cal["ky_mm_per_px"]) / 0.02174 - 1.0).abs() < 2e-4,
        "{cal}"
    );
    assert_eq!(cal["holes"].as_array().unwrap().len(), 9);
    assert!(f(&cal["residual_rms_px"]) < 0.05);
    assert_eq!(st["calibration_saved"], false);
    let r = c.act(&s, "/api/calibration/save", "{}");
    assert_eq!(r.status, 200, "{}", r.text());
    let saved = Calibration::load(c.dir.path().join("console-data/calibration.json")).unwrap();
    assert_eq!(saved.kx_mm_per_px, f(&cal["kx_mm_per_px"]));
    assert!(c.dir.path().join("console-data/board.png").exists());

    // Non-iterative at the start pose, then iterative (robot moves need confirm).
    assert_eq!(c.act(&s, "/api/hole", r#"{"id": 1}"#).status, 200);
    assert_eq!(c.act(&s, "/api/hole", r#"{"id": 99}"#).status, 400);
    c.run_job(
        &s,
        "/api/measure",
        r#"{"mode": "non-iterative", "record": true}"#,
    );
    let once = c.state(&s)["measurement"].clone();
    assert_eq!(once["iterations"], 1);
    let r = c.act(
        &s,
        "/api/measure",
        r#"{"mode": "iterative", "record": true}"#,
    );
    assert_eq!(
        r.status,
        400,
        "an unconfirmed move must be refused: {}",
        r.text()
    );
    let job = c.run_job(
        &s,
        "/api/measure",
        r#"{"mode": "iterative", "record": true, "confirm": true}"#,
    );
    let steps = job["steps"].as_array().unwrap();
    assert!(steps.len() >= 2, "each image is a step: {job}");
    let last = steps.last().unwrap();
    assert!(
        f(&last["norm_mm"]) <= 0.025,
        "converged within the tolerance: {job}"
    );
    let st = c.state(&s);
    let it = &st["measurement"];
    assert_eq!(it["mode"], "iterative");
    assert_eq!(it["recorded"], true);
    // The two methods measure the same hole from the same start pose: they agree to within
    // the non-iterative method's error (robot error on a small move, detector noise).
    for k in 0..2 {
        let d = f(&it["deviation_tcp_mm"][k]) - f(&once["deviation_tcp_mm"][k]);
        assert!(d.abs() < 0.05, "iterative vs non-iterative: {it} {once}");
    }
    // The first image of the iterative run sees the start deviation.
    assert!((f(&steps[0]["deviation_mm"][0]) - f(&once["deviation_tcp_mm"][0])).abs() < 0.02);
    // Records: the table and the XML file hold both, in order.
    assert_eq!(st["records"].as_array().unwrap().len(), 2);
    let recs = Records::load(c.dir.path().join("console-data/records.xml")).unwrap();
    assert_eq!(recs.records.len(), 2);
    assert_eq!(recs.records[0].method, "non-iterative");
    assert_eq!(recs.records[1].method, "iterative");
    assert_eq!(recs.records[1].hole_id, 1);
    assert_eq!(recs.records[1].name, "R1");
    assert!((recs.records[1].deviation_tcp.x_mm - f(&it["deviation_tcp_mm"][0])).abs() < 1e-12);
    assert_eq!(recs.records[1].calibration, saved.identity());
}

/// Approach (move to the nominal hole), feature search, a second hole, compensation.
#[test]
fn approach_search_and_compensate() {
    let c = TestConsole::start(None);
    let s = c.claim();
    c.act(&s, "/api/view", r#"{"view": "board"}"#);
    c.run_job(&s, "/api/calibrate", "{}");
    assert_eq!(
        c.act(&s, "/api/approach", r#"{"confirm": false}"#).status,
        400
    );
    assert_eq!(
        c.act(&s, "/api/search", r#"{"confirm": false}"#).status,
        400
    );
    let mut measured = Vec::new();
    for id in [1u32, 2] {
        c.act(&s, "/api/hole", &format!(r#"{{"id": {id}}}"#));
        let before = c.state(&s)["robot_pose"].clone();
        c.run_job(&s, "/api/approach", r#"{"confirm": true}"#);
        let st = c.state(&s);
        assert_eq!(st["approached_hole"], id);
        if id == 2 {
            // Hole 2 is 93 mm from hole 1 (Table 1): the robot moved about that far.
            let d: f64 = (0..3)
                .map(|k| (f(&st["robot_pose"][k]) - f(&before[k])).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((80.0..110.0).contains(&d), "moved {d} mm");
        }
        c.run_job(&s, "/api/search", r#"{"confirm": true}"#);
        c.run_job(
            &s,
            "/api/measure",
            r#"{"mode": "iterative", "record": true, "confirm": true}"#,
        );
        measured.push(c.state(&s)["measurement"].clone());
    }
    // The approach pose is the reference: the deviation from nominal is the workpiece's
    // installation error (0.5 mm per axis, seeded) plus the robot's absolute error at that
    // target (0.5 mm, 0.5 mrad per axis): a few tenths of a mm, far below the search area.
    for m in &measured {
        let d: f64 = (0..3)
            .map(|k| f(&m["deviation_from_nominal_world_mm"][k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d > 0.0 && d < 3.0, "{m}");
        assert!(f(&m["residual_mm"]) <= 0.025, "{m}");
    }
    let r = c.act(
        &s,
        "/api/compensate",
        r#"{"model": "rigid", "outlier_mm": 0.2}"#,
    );
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    assert_eq!(v["holes"].as_array().unwrap().len(), 6);
    let csv = std::fs::read_to_string(c.dir.path().join("console-data/corrected.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    // Two reference holes: the exact similarity, no residual; every hole moves by less than
    // the measured deviations.
    assert!(f(&v["rms_mm"]) < 1e-9, "{v}");
    for h in v["holes"].as_array().unwrap() {
        let d: f64 = (0..3)
            .map(|k| (f(&h["corrected_mm"][k]) - f(&h["nominal_mm"][k])).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d > 0.0 && d < 5.0, "{h}");
    }
    assert!(c.state(&s)["compensation"].is_object());
}

/// Configuration page: the cell file read, a bad value refused naming its key (file
/// unchanged), a good one saved atomically and applied.
//= spec/console.md#configuration
//= type=test
//# A cell file with an invalid value MUST be refused with an error that names the key,
//# and nothing saved.
#[test]
fn the_cell_file_is_validated_and_saved() {
    let c = TestConsole::start(None);
    let s = c.claim();
    let r = c.get("/api/cell", &[]);
    assert_eq!(r.status, 200);
    let toml = r.json()["toml"].as_str().unwrap().to_string();
    let path = c.dir.path().join("cell.toml");
    let before = std::fs::read(&path).unwrap();
    let bad = toml.replace("gain = 1.0", "gain = 2.0");
    assert_ne!(bad, toml);
    let body = serde_json::json!({ "toml": bad, "save": true }).to_string();
    let r = c.act(&s, "/api/cell", &body);
    assert_eq!(r.status, 400);
    assert_eq!(r.json()["field"], "measurement.gain");
    assert_eq!(std::fs::read(&path).unwrap(), before, "nothing saved");
    let good = toml.replace("name = \"simulated cell\"", "name = \"cell 7\"");
    let body = serde_json::json!({ "toml": good, "save": true }).to_string();
    let r = c.act(&s, "/api/cell", &body);
    assert_eq!(r.status, 200, "{}", r.text());
    assert!(std::fs::read_to_string(&path).unwrap().contains("cell 7"));
    assert_eq!(c.state(&s)["cell_name"], "cell 7");
}

/// Uncertainty page: the budget runs with progress and writes its report; a long run is
/// cancelled; while it runs every other action is refused.
//= spec/console.md#long-operations
//= type=test
//# A cancelled budget MUST stop before its next block of trials and report no result.
#[test]
fn the_budget_runs_reports_and_cancels() {
    let c = TestConsole::start(None);
    let s = c.claim();
    // Cancelled: no result, and busy meanwhile.
    let r = c.act(&s, "/api/budget", r#"{"trials": 50000000}"#);
    assert_eq!(r.status, 200, "{}", r.text());
    let id = r.json()["job"].as_u64().unwrap();
    let r = c.act(&s, "/api/light", r#"{"on": false, "level": 0.5}"#);
    assert_eq!(r.status, 409, "busy: {}", r.text());
    assert_eq!(c.state(&s)["light_on"], true, "nothing was done");
    assert_eq!(c.post("/api/cancel", "{}", &[]).status, 200);
    let j = c.wait_job(&s, id, Duration::from_secs(60));
    assert_eq!(j["state"], "cancelled", "{j}");
    assert!(c.state(&s)["budget"].is_null());
    // Too few trials: refused.
    assert_eq!(c.act(&s, "/api/budget", r#"{"trials": 10}"#).status, 400);
    let job = c.run_job(&s, "/api/budget", r#"{"trials": 10000}"#);
    assert_eq!(job["progress"], 1.0);
    let st = c.state(&s);
    let text = st["budget"]["text"].as_str().unwrap();
    assert!(text.contains("10000"), "{text}");
    let r = c.get("/api/budget/file/report.md", &[]);
    assert_eq!(r.status, 200);
    assert!(r.text().contains('#'));
    assert_eq!(c.get("/api/budget/file/..%2Fcell.toml", &[]).status, 404);
}

/// The live view: a WebSocket whose messages are the overlay (JSON) and then the frame (PNG)
/// at the camera's pace; the board view draws nine holes with ids 1..9.
#[test]
fn the_live_view_streams_frames_with_their_overlay() {
    let c = TestConsole::start(None);
    let s = c.claim();
    c.act(&s, "/api/view", r#"{"view": "board"}"#);
    let mut ws = std::net::TcpStream::connect(c.addr).unwrap();
    ws.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    write!(
        ws,
        "GET /api/live HTTP/1.1\r\nHost: {}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n",
        c.host()
    )
    .unwrap();
    let mut head = Vec::new();
    let mut b = [0u8; 1];
    while !head.ends_with(b"\r\n\r\n") {
        ws.read_exact(&mut b).unwrap();
        head.push(b[0]);
    }
    let head = String::from_utf8_lossy(&head);
    assert!(head.starts_with("HTTP/1.1 101"), "{head}");
    let mut read_msg = || -> (u8, Vec<u8>) {
        let mut h = [0u8; 2];
        ws.read_exact(&mut h).unwrap();
        let op = h[0] & 0x0f;
        let mut len = (h[1] & 0x7f) as u64;
        if len == 126 {
            let mut l = [0u8; 2];
            ws.read_exact(&mut l).unwrap();
            len = u16::from_be_bytes(l) as u64;
        } else if len == 127 {
            let mut l = [0u8; 8];
            ws.read_exact(&mut l).unwrap();
            len = u64::from_be_bytes(l);
        }
        let mut p = vec![0u8; len as usize];
        ws.read_exact(&mut p).unwrap();
        (op, p)
    };
    let mut seen = 0;
    let mut last_seq = 0;
    while seen < 2 {
        let (op, text) = read_msg();
        assert_eq!(op, 1, "a text message (the overlay) first");
        let o: Value = serde_json::from_slice(&text).unwrap();
        let (op, png) = read_msg();
        assert_eq!(op, 2, "then the frame");
        let img = drillvision::image::GreyImage::decode(&png).unwrap();
        assert_eq!((img.width(), img.height()), (1296, 966));
        assert_eq!(o["width"], 1296);
        let seq = o["seq"].as_u64().unwrap();
        assert!(seq > last_seq);
        last_seq = seq;
        if o["view"] == "board" {
            let mut ids: Vec<u64> = o["ellipses"]
                .as_array()
                .unwrap()
                .iter()
                .filter_map(|e| e["id"].as_u64())
                .collect();
            ids.sort();
            assert_eq!(ids, (1..=9).collect::<Vec<_>>(), "{o}");
            seen += 1;
        }
    }
}

// ---- access ---------------------------------------------------------------------------------

/// A request without the token changes nothing: no calibration, no job, light unchanged.
//= spec/console.md#access
//= type=test
//# With a token, every request to the console's interface without it MUST be refused
//# and change nothing.
#[test]
fn without_the_token_nothing_changes() {
    let c = TestConsole::start(Some("0123456789abcdef0123456789abcdef"));
    let s = c.claim();
    let host = c.host();
    let origin = format!("http://{host}");
    let bare = |method: &str, path: &str, body: Option<&str>| {
        let h: Vec<(String, String)> = vec![
            ("Host".into(), host.clone()),
            ("Origin".into(), origin.clone()),
            ("Content-Type".into(), "application/json".into()),
            ("X-Console-Session".into(), s.clone()),
        ];
        request(c.addr, method, path, &h, body.map(str::as_bytes))
    };
    for (path, body) in [
        ("/api/calibrate", "{}"),
        ("/api/light", r#"{"on": false, "level": 0}"#),
        ("/api/session", "{}"),
        (
            "/api/measure",
            r#"{"mode": "non-iterative", "record": true}"#,
        ),
        ("/api/budget", r#"{"trials": 10000}"#),
    ] {
        assert_eq!(bare("POST", path, Some(body)).status, 401, "{path}");
    }
    assert_eq!(bare("GET", "/api/state", None).status, 401);
    assert_eq!(bare("GET", "/api/live", None).status, 401);
    // A wrong token of the same length.
    let mut h = c.base_headers();
    h[1].1 = "0123456789abcdef0123456789abcdee".into();
    assert_eq!(request(c.addr, "GET", "/api/state", &h, None).status, 401);
    let st = c.state(&s);
    assert!(st["calibration"].is_null());
    assert!(st["job"].is_null());
    assert_eq!(st["light_on"], true);
    assert!(!c.dir.path().join("console-data/records.xml").exists());
    // The page itself carries no secret and loads without the token; the token in the query
    // (for the WebSocket and the report's images) works.
    assert_eq!(bare("GET", "/", None).status, 200);
    let r = request(
        c.addr,
        "GET",
        &format!("/api/state?token={}", c.token.as_ref().unwrap()),
        &[("Host".into(), host.clone())],
        None,
    );
    assert_eq!(r.status, 200);
}

//= spec/console.md#access
//= type=test
//# A state-changing request whose Origin is not the console's own, or that the
//# browser marks cross-site, MUST be refused and change nothing.
#[test]
fn cross_site_requests_and_foreign_hosts_are_refused() {
    let c = TestConsole::start(None);
    let s = c.claim();
    let r = c.act(&s, "/api/light", r#"{"on": false, "level": 0}"#);
    assert_eq!(r.status, 200);
    c.act(&s, "/api/light", r#"{"on": true, "level": 1}"#);
    for extra in [
        vec![("Origin", "http://evil.example")],
        vec![("Origin", "null")],
        vec![("Sec-Fetch-Site", "cross-site")],
    ] {
        let mut h = c.base_headers();
        h.push(("Content-Type".into(), "application/json".into()));
        h.push(("X-Console-Session".into(), s.clone()));
        h.extend(extra.iter().map(|(a, b)| (a.to_string(), b.to_string())));
        let r = request(
            c.addr,
            "POST",
            "/api/light",
            &h,
            Some(br#"{"on": false, "level": 0}"#),
        );
        assert_eq!(r.status, 403, "{extra:?}: {}", r.text());
    }
    // A DNS-rebinding page: the right socket, a foreign Host name.
    let r = request(
        c.addr,
        "GET",
        "/api/state",
        &[("Host".into(), "evil.example:80".into())],
        None,
    );
    assert_eq!(r.status, 403);
    // The WebSocket from another site's page.
    let r = c.get("/api/live", &[("Origin", "http://evil.example")]);
    assert_eq!(r.status, 403);
    assert_eq!(c.state(&s)["light_on"], true);
}

//= spec/console.md#access
//= type=test
//# While one session controls the cell, a second session MUST NOT be given control.
//= spec/console.md#access
//= type=test
//# An action of a session that does not control the cell MUST be refused and change
//# nothing.
#[test]
fn one_session_controls_the_others_watch() {
    // README: "control is free again 10 s after the controlling page is closed".
    assert_eq!(
        drillvision::console::http::CONTROL_LEASE,
        Duration::from_secs(10)
    );
    let c = TestConsole::start(None);
    let s = c.claim();
    assert_eq!(c.post("/api/session", "{}", &[]).status, 409);
    assert_eq!(c.state("not-a-session")["you"], "watcher");
    let r = c.act(
        "not-a-session",
        "/api/light",
        r#"{"on": false, "level": 0}"#,
    );
    assert_eq!(r.status, 403);
    let r = c.post("/api/light", r#"{"on": false, "level": 0}"#, &[]);
    assert_eq!(r.status, 403);
    assert_eq!(c.state(&s)["light_on"], true);
    // The controller releases: another page may take control.
    c.act(&s, "/api/session/release", "{}");
    let s2 = c.claim();
    assert_ne!(s, s2);
    assert_eq!(c.act(&s, "/api/view", r#"{"view": "board"}"#).status, 403);
}

//= spec/console.md#access
//= type=test
//# Bound to an address other than loopback, the console MUST require an access token,
//# generated at start when none is given.
#[test]
fn a_console_off_loopback_gets_a_token() {
    use drillvision::console::Access;
    let a = Access::new("192.0.2.1:8080".parse().unwrap(), None);
    let t = a.token.clone().expect("a generated token");
    assert_eq!(t.len(), 32);
    assert!(a.url().ends_with(&format!("?token={t}")));
    let b = Access::new("192.0.2.1:8080".parse().unwrap(), None);
    assert_ne!(b.token, a.token, "random per start");
    assert!(Access::new("127.0.0.1:8080".parse().unwrap(), None)
        .token
        .is_none());
    assert_eq!(
        Access::new("[::1]:8080".parse().unwrap(), Some("x".repeat(16))).token,
        Some("x".repeat(16))
    );
}

//= spec/console.md#robot-motion
//= type=test
//# A request that moves the robot MUST carry the operator's explicit confirmation.
//= spec/console.md#robot-motion
//= type=test
//# An approach move longer than the cell's `max_approach_mm` MUST NOT be commanded.
#[test]
fn robot_moves_need_confirmation_and_stay_within_the_limits() {
    let c = TestConsole::start_with(None, |cell| cell.measurement.max_approach_mm = 50.0);
    let s = c.claim();
    c.act(&s, "/api/view", r#"{"view": "board"}"#);
    c.run_job(&s, "/api/calibrate", "{}");
    let pose0 = c.state(&s)["robot_pose"].clone();
    for (path, body) in [
        ("/api/approach", r#"{"confirm": false}"#),
        ("/api/search", r#"{"confirm": false}"#),
        ("/api/measure", r#"{"mode": "iterative", "record": false}"#),
    ] {
        assert_eq!(c.act(&s, path, body).status, 400, "{path}");
    }
    assert_eq!(c.state(&s)["robot_pose"], pose0, "not moved");
    // Hole 2 is ~93 mm away: beyond the 50 mm approach limit, refused before any move.
    c.act(&s, "/api/hole", r#"{"id": 2}"#);
    let r = c.act(&s, "/api/approach", r#"{"confirm": true}"#);
    let id = r.json()["job"].as_u64().unwrap();
    let j = c.wait_job(&s, id, Duration::from_secs(30));
    assert_eq!(j["state"], "failed");
    assert!(
        j["error"].as_str().unwrap().contains("max_approach_mm"),
        "{j}"
    );
    assert_eq!(c.state(&s)["robot_pose"], pose0, "not moved");
}

/// `drillvision serve` as a user starts it: it prints the address to open and serves the page;
/// a token that is too short is a usage error.
#[test]
fn the_serve_command_prints_its_address_and_serves() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_drillvision");
    let out = std::process::Command::new(exe)
        .args(["serve", "--address", "127.0.0.1:0", "--token", "short"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--token"));
    let mut child = std::process::Command::new(exe)
        .args(["serve", "--address", "127.0.0.1:0"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_string();
    let addr: std::net::SocketAddr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .parse()
        .unwrap();
    let r = request(addr, "GET", "/", &[("Host".into(), addr.to_string())], None);
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!(r.status, 200);
    assert!(r.text().contains("drillvision"));
}

/// The console over the real robot protocol: the simulated cell's robot behind a simulated
/// KRC on loopback, driven over KUKAVARPROXY by the KUKA link. The iterative measurement of
/// hole R1 converges and is recorded, and agrees with the same cell driven directly.
#[test]
fn the_console_measures_over_kukavarproxy() {
    use drillvision::console::cell::RobotSettings;
    let measure = |c: &TestConsole| -> Value {
        let s = c.claim();
        c.act(&s, "/api/view", r#"{"view": "board"}"#);
        c.run_job(&s, "/api/calibrate", "{}");
        c.run_job(
            &s,
            "/api/measure",
            r#"{"mode": "iterative", "record": true, "confirm": true}"#,
        );
        c.state(&s)
    };
    let link = TestConsole::start_with(None, |cell| {
        cell.robot = RobotSettings::SimulatedKukavarproxy { seed: 1 }
    });
    let over = measure(&link);
    assert!(
        over["hardware"].as_str().unwrap().contains("KUKAVARPROXY"),
        "{}",
        over["hardware"]
    );
    assert_eq!(over["measurement"]["recorded"], true);
    assert!(f(&over["measurement"]["residual_mm"]) <= 0.025);
    assert_eq!(over["records"].as_array().unwrap().len(), 1);
    let direct = measure(&TestConsole::start(None));
    for k in 0..2 {
        let a = f(&over["measurement"]["deviation_tcp_mm"][k]);
        let b = f(&direct["measurement"]["deviation_tcp_mm"][k]);
        assert!((a - b).abs() < 0.05, "over the link {a} mm, direct {b} mm");
    }
}

/// A page that never reads its live view (its socket buffers full) does not hold up a
/// measurement: the cell thread only replaces the newest frame.
//= spec/console.md#live-view
//= type=test
//# A page that reads the live view slowly, or not at all, MUST NOT make a measurement wait.
#[test]
fn a_stalled_viewer_does_not_hold_up_the_measurement() {
    let c = TestConsole::start(None);
    let s = c.claim();
    c.act(&s, "/api/view", r#"{"view": "board"}"#);
    c.run_job(&s, "/api/calibrate", "{}");
    // Three viewers that send the upgrade and never read a byte.
    let stalled: Vec<std::net::TcpStream> = (0..3)
        .map(|_| {
            let mut ws = std::net::TcpStream::connect(c.addr).unwrap();
            write!(
                ws,
                "GET /api/live HTTP/1.1\r\nHost: {}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
                 Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n",
                c.host()
            )
            .unwrap();
            ws
        })
        .collect();
    // Let the live view fill their buffers (frames of about 0.7 MB each).
    std::thread::sleep(Duration::from_secs(3));
    for _ in 0..2 {
        let r = c.act(
            &s,
            "/api/measure",
            r#"{"mode": "iterative", "record": false, "confirm": true}"#,
        );
        assert_eq!(r.status, 200, "{}", r.text());
        let id = r.json()["job"].as_u64().unwrap();
        let j = c.wait_job(&s, id, Duration::from_secs(60));
        assert_eq!(j["state"], "done", "{j}");
    }
    assert!(c.state(&s)["frames"].as_u64().unwrap() > 0);
    drop(stalled);
}
