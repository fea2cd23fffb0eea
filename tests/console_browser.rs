//! The operator console in a real browser: headless Chromium driven over W3C WebDriver
//! (chromedriver) opens the console on the simulated cell, calibrates from the simulated board,
//! runs an iterative measurement of a simulated hole, and checks the deviation and the new
//! record on the page. It also takes a screenshot of each page and reads the live view's frame
//! rate and latency as the page measures them.
//!
//! Needs Debian's `chromium` and `chromium-driver` (`.ci/run` installs them); skips with a
//! message when they are absent. A release test (`.ci/run`'s release step):
//! `cargo test --release --test console_browser -- --include-ignored --nocapture`. The WebDriver client is the few JSON requests below over the
//! tests' own HTTP client: no WebDriver crate. Screenshots go to
//! `$CARGO_TARGET_TMPDIR/console-screenshots/`, and to `docs/` with
//! `DRILLVISION_SCREENSHOTS=docs`.
#![cfg(feature = "console")]

mod console_common;

use console_common::{request, Response, TestConsole};
use serde_json::{json, Value};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

fn find(names: &[&str]) -> Option<PathBuf> {
    for n in names {
        let p = Path::new(n);
        if p.is_absolute() && p.exists() {
            return Some(p.to_path_buf());
        }
        if let Some(paths) = std::env::var_os("PATH") {
            for d in std::env::split_paths(&paths) {
                let c = d.join(n);
                if c.exists() {
                    return Some(c);
                }
            }
        }
    }
    None
}

struct Driver {
    child: Child,
    addr: SocketAddr,
    session: String,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.call("DELETE", "", None);
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Driver {
    fn start(chromedriver: &Path, chromium: &Path) -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let child = Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let addr: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
        let t0 = Instant::now();
        loop {
            if std::net::TcpStream::connect(addr).is_ok() {
                let r = raw(addr, "GET", "/status", None);
                if r.status == 200 && r.json()["value"]["ready"] == true {
                    break;
                }
            }
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "chromedriver not ready"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        let caps = json!({ "capabilities": { "alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium.display().to_string(),
                "args": ["--headless=new", "--no-sandbox", "--disable-gpu",
                         "--disable-dev-shm-usage", "--window-size=1500,1150",
                         "--hide-scrollbars"]
            }
        }}});
        let r = raw(addr, "POST", "/session", Some(&caps));
        assert_eq!(r.status, 200, "new session: {}", r.text());
        let session = r.json()["value"]["sessionId"].as_str().unwrap().to_string();
        Driver {
            child,
            addr,
            session,
        }
    }

    fn call(&self, method: &str, path: &str, body: Option<&Value>) -> Value {
        let r = raw(
            self.addr,
            method,
            &format!("/session/{}{path}", self.session),
            body,
        );
        assert_eq!(r.status, 200, "{method} {path}: {}", r.text());
        r.json()["value"].clone()
    }

    fn go(&self, url: &str) {
        self.call("POST", "/url", Some(&json!({ "url": url })));
    }

    fn element(&self, css: &str) -> String {
        let v = self.call(
            "POST",
            "/element",
            Some(&json!({ "using": "css selector", "value": css })),
        );
        v[ELEMENT].as_str().unwrap().to_string()
    }

    fn click(&self, css: &str) {
        // Enabled first: the page disables its buttons while it watches or an action runs.
        self.wait(&format!("click {css}"), || {
            self.script(&format!(
                "const e = document.querySelector({css:?}); return !!e && !e.disabled;"
            )) == true
        });
        let e = self.element(css);
        self.call("POST", &format!("/element/{e}/click"), Some(&json!({})));
    }

    fn text(&self, css: &str) -> String {
        let e = self.element(css);
        self.call("GET", &format!("/element/{e}/text"), None)
            .as_str()
            .unwrap()
            .to_string()
    }

    fn script(&self, js: &str) -> Value {
        self.call(
            "POST",
            "/execute/sync",
            Some(&json!({ "script": js, "args": [] })),
        )
    }

    fn accept_alert(&self) {
        self.wait("the confirmation dialog", || {
            let r = raw(
                self.addr,
                "POST",
                &format!("/session/{}/alert/accept", self.session),
                Some(&json!({})),
            );
            r.status == 200
        });
    }

    fn wait(&self, what: &str, mut ok: impl FnMut() -> bool) {
        let t0 = Instant::now();
        while !ok() {
            assert!(
                t0.elapsed() < Duration::from_secs(90),
                "timed out waiting for {what}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn screenshot(&self, name: &str) {
        let b64 = self.call("GET", "/screenshot", None);
        let png = base64_decode(b64.as_str().unwrap());
        assert!(png.starts_with(b"\x89PNG"), "a PNG screenshot");
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("console-screenshots");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(name), &png).unwrap();
        if std::env::var("DRILLVISION_SCREENSHOTS").as_deref() == Ok("docs") {
            let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
            std::fs::create_dir_all(&docs).unwrap();
            std::fs::write(docs.join(name), &png).unwrap();
        }
    }
}

fn raw(addr: SocketAddr, method: &str, path: &str, body: Option<&Value>) -> Response {
    let mut h = vec![("Host".to_string(), addr.to_string())];
    let b = body.map(|b| b.to_string());
    if b.is_some() {
        h.push((
            "Content-Type".into(),
            "application/json; charset=utf-8".into(),
        ));
    }
    request(addr, method, path, &h, b.as_deref().map(str::as_bytes))
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter_map(val) {
        acc = (acc << 6) | c;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

fn job_state(d: &Driver) -> String {
    d.script("return document.body.dataset.job || '';")
        .as_str()
        .unwrap_or("")
        .to_string()
}

#[test]
#[ignore = "release: headless Chromium, about 15 s in a debug build (.ci/run's release step)"]
fn calibrate_and_measure_in_headless_chromium() {
    let (Some(driver), Some(chromium)) = (
        find(&["chromedriver", "/usr/bin/chromedriver"]),
        find(&["chromium", "/usr/bin/chromium", "chromium-browser"]),
    ) else {
        eprintln!(
            "SKIPPED console_browser: chromium and chromedriver are not installed \
             (apt-get install chromium chromium-driver; .ci/run installs them)"
        );
        return;
    };
    // The realistic images of the simulated cell (noise, blur, texture, falloff).
    let c = TestConsole::start_with(None, |cell| {
        cell.imaging = drillvision::console::cell::SimImaging::Realistic
    });
    let d = Driver::start(&driver, &chromium);
    let base = format!("http://{}", c.addr);

    // Calibration page: the live view of the board, then "Calibrate".
    d.go(&format!("{base}/#calibration"));
    d.wait("control of the cell", || {
        d.text("#role").contains("you control")
    });
    d.wait("live frames of the board", || {
        d.text("#live-cal-stats").contains("frames/s")
    });
    d.click("#calibrate");
    d.wait("the calibration", || job_state(&d).ends_with(":done"));
    d.wait("the parameters on the page", || {
        d.text("#cal-params").contains("k_x")
    });
    let params = d.text("#cal-params");
    // The simulated cell's true camera: k_x = 0.0216, k_y = 0.02174 mm/px.
    let value = |name: &str| -> f64 {
        params
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("{name} not on the page: {params}"))
    };
    assert!(
        (value("k_x (mm/px)") / 0.0216 - 1.0).abs() < 2e-4,
        "{params}"
    );
    assert!(
        (value("k_y (mm/px)") / 0.02174 - 1.0).abs() < 2e-4,
        "{params}"
    );
    assert_eq!(
        d.script("return document.querySelectorAll('#cal-holes tr').length;"),
        10,
        "nine holes and a header"
    );
    d.click("#save-calibration");
    d.wait("the saved calibration", || {
        c.dir.path().join("console-data/calibration.json").exists()
    });
    std::thread::sleep(Duration::from_millis(700));
    d.screenshot("console-calibration.png");

    // Measurement page: iterative measurement of hole R1 (confirm the robot move).
    d.click("#tab-measurement");
    d.wait("live frames of the workpiece", || {
        d.text("#live-deviation").contains("deviation (")
    });
    let before = job_state(&d);
    d.click("#measure-iterative");
    d.accept_alert();
    d.wait("the iterative measurement", || {
        let j = job_state(&d);
        j != before && j.ends_with(":done")
    });
    d.wait("the record in the table", || {
        d.script("return document.getElementById('records').dataset.count;") == "1"
    });
    let result = d.text("#result");
    assert!(result.contains("iterative"), "{result}");
    assert!(result.contains("recorded yes"), "{result}");
    let records = d.text("#records");
    assert!(
        records.contains("R1") && records.contains("iterative"),
        "{records}"
    );
    // The page shows the deviation that the console measured and recorded.
    let shown = d.script("return document.getElementById('result').dataset.deviation;");
    let s = c.claim_or_watch();
    let m = &s["measurement"];
    let expected = format!(
        "{:.4},{:.4}",
        m["deviation_tcp_mm"][0].as_f64().unwrap(),
        m["deviation_tcp_mm"][1].as_f64().unwrap()
    );
    assert_eq!(shown, expected.as_str());
    let recs =
        drillvision::measure::records::Records::load(c.dir.path().join("console-data/records.xml"))
            .unwrap();
    assert_eq!(recs.records.len(), 1);
    assert!(
        records.contains(&format!("{:+.4}", recs.records[0].deviation_tcp.x_mm)),
        "{records}"
    );
    // Each image of the measurement is a row of the iterations table.
    let rows = d.script("return document.querySelectorAll('#steps tr').length;");
    assert!(
        rows.as_u64().unwrap() >= 3,
        "header and at least two images: {rows}"
    );
    std::thread::sleep(Duration::from_millis(1500));
    let fps = d.script("return document.body.dataset.fps;");
    let latency = d.script("return document.body.dataset.latency;");
    eprintln!("live view in the browser: {fps} frames/s, latency {latency} ms");
    d.screenshot("console-measurement.png");

    // Configuration and Uncertainty pages.
    d.click("#tab-configuration");
    d.wait("the cell file", || {
        d.script("return document.getElementById('cell-toml').value;")
            .as_str()
            .is_some_and(|t| t.contains("drillvision-cell/1"))
    });
    d.click("#cell-check");
    d.wait("the check", || d.text("#cell-result") == "valid");
    d.screenshot("console-configuration.png");
    d.click("#tab-uncertainty");
    d.script("document.getElementById('budget-trials').value = '20000'; return 0;");
    let before = job_state(&d);
    d.click("#budget-run");
    d.wait("the budget", || {
        let j = job_state(&d);
        j != before && j.ends_with(":done")
    });
    d.wait("the budget's text", || {
        d.text("#budget-text").contains("trials per method")
    });
    std::thread::sleep(Duration::from_millis(1000));
    d.screenshot("console-uncertainty.png");
}

impl TestConsole {
    /// The state as a watcher sees it (the browser holds control).
    fn claim_or_watch(&self) -> Value {
        self.state("test-watcher")
    }
}
