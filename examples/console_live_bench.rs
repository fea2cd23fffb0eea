//! Benchmark of the operator console's live view (README, "Operator console"): frames per
//! second and latency (frame grabbed -> frame received by a WebSocket client on the same
//! machine) of `GET /api/live` on the simulated cell, and the time of an iterative measurement
//! with and without a slow viewer connected.
//!
//! `cargo run --release --example console_live_bench [SECONDS]`

use drillvision::console::cell::SimImaging;
use drillvision::console::worker::Command;
use drillvision::console::{hardware, CellFile, Console, View};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        * 1e3
}

/// A minimal WebSocket reader of the live view.
struct Live(TcpStream);

impl Live {
    fn connect(addr: SocketAddr) -> Live {
        let mut s = TcpStream::connect(addr).unwrap();
        write!(
            s,
            "GET /api/live HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        .unwrap();
        let mut head = Vec::new();
        let mut b = [0u8; 1];
        while !head.ends_with(b"\r\n\r\n") {
            s.read_exact(&mut b).unwrap();
            head.push(b[0]);
        }
        assert!(head.starts_with(b"HTTP/1.1 101"));
        Live(s)
    }

    fn message(&mut self) -> (u8, Vec<u8>) {
        let mut h = [0u8; 2];
        self.0.read_exact(&mut h).unwrap();
        let mut len = (h[1] & 0x7f) as u64;
        if len == 126 {
            let mut l = [0u8; 2];
            self.0.read_exact(&mut l).unwrap();
            len = u16::from_be_bytes(l) as u64;
        } else if len == 127 {
            let mut l = [0u8; 8];
            self.0.read_exact(&mut l).unwrap();
            len = u64::from_be_bytes(l);
        }
        let mut p = vec![0u8; len as usize];
        self.0.read_exact(&mut p).unwrap();
        (h[0] & 0x0f, p)
    }

    /// One frame: (overlay, PNG size, latency ms).
    fn frame(&mut self) -> (serde_json::Value, usize, f64) {
        let (_, text) = self.message();
        let o: serde_json::Value = serde_json::from_slice(&text).unwrap();
        let (_, png) = self.message();
        let latency = unix_ms() - o["captured_unix_ms"].as_f64().unwrap();
        (o, png.len(), latency)
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn wait_job(shared: &Arc<drillvision::console::Shared>) -> drillvision::console::worker::JobStatus {
    loop {
        let s = shared.status();
        if let Some(j) = s.job {
            if j.state != "running" && !shared.is_busy() {
                return j;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("SECONDS"))
        .unwrap_or(10.0);
    let dir = tempfile::tempdir().unwrap();
    let mut cell = CellFile {
        imaging: SimImaging::Realistic,
        ..CellFile::default()
    };
    cell.files.data_dir = dir.path().join("data");
    cell.files.calibration = dir.path().join("data/calibration.json");
    cell.files.records = dir.path().join("data/records.xml");
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let addr = listener.local_addr().unwrap();
    let console = Console::start(cell, None, hardware::from_cell_file(), addr, None).unwrap();
    let shared = console.shared.clone();
    rt.spawn(console.serve(listener, std::future::pending()));

    let submit = |c: Command| rt.block_on(shared.submit(c)).unwrap();
    submit(Command::View(View::Board));
    submit(Command::Calibrate);
    wait_job(&shared);

    for view in [View::Board, View::Workpiece] {
        submit(Command::View(view));
        let mut live = Live::connect(addr);
        live.frame(); // the first frame may predate the view change
        let (mut lat, mut sizes) = (Vec::new(), Vec::new());
        let t0 = Instant::now();
        let mut n = 0;
        while t0.elapsed().as_secs_f64() < seconds {
            let (_, size, l) = live.frame();
            lat.push(l);
            sizes.push(size as f64);
            n += 1;
        }
        let dt = t0.elapsed().as_secs_f64();
        let max = lat.iter().cloned().fold(0.0, f64::max);
        println!(
            "{view:?} view: {n} frames in {dt:.1} s = {:.1} frames/s; latency median {:.0} ms, max {:.0} ms; PNG {:.0} kB",
            n as f64 / dt,
            median(&mut lat),
            max,
            median(&mut sizes) / 1e3
        );
    }

    // An iterative measurement with no viewer, then with a viewer that reads one frame a second.
    let measure = |label: &str| {
        // From the nominal pose of hole 1 each time (the same start deviation).
        submit(Command::Approach);
        wait_job(&shared);
        let t0 = Instant::now();
        submit(Command::Measure {
            iterative: true,
            record: false,
        });
        let j = wait_job(&shared);
        println!(
            "iterative measurement, {label}: {:.2} s, {} images, {}",
            t0.elapsed().as_secs_f64(),
            j.steps.len(),
            j.state
        );
    };
    std::thread::sleep(Duration::from_millis(500));
    measure("no viewer");
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s2 = stop.clone();
    let viewer = std::thread::spawn(move || {
        let mut live = Live::connect(addr);
        while !s2.load(std::sync::atomic::Ordering::SeqCst) {
            live.frame();
            std::thread::sleep(Duration::from_secs(1));
        }
    });
    std::thread::sleep(Duration::from_millis(500));
    measure("a slow viewer connected");
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    let _ = viewer.join();
}
