//! Shared by the console's tests: an in-process console on the simulated cell (loopback, an
//! ephemeral port, its files in a temporary folder) and a small HTTP/1.1 client over
//! `std::net::TcpStream` (no client library: the requests are written out as a browser or an
//! attacker would send them, headers included).

#![allow(dead_code)]

use drillvision::console::cell::SimImaging;
use drillvision::console::{hardware, CellFile, Console};
use serde_json::Value;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// A running console.
pub struct TestConsole {
    /// Where it listens.
    pub addr: SocketAddr,
    /// The cell's folder (cell.toml, console-data/).
    pub dir: tempfile::TempDir,
    /// The access token, if any.
    pub token: Option<String>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for TestConsole {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl TestConsole {
    /// Starts a console on the simulated cell (ideal imaging: fast frames in debug builds).
    pub fn start(token: Option<&str>) -> Self {
        Self::start_with(token, |_| {})
    }

    /// As [`start`], with the cell file changed by `edit` first.
    pub fn start_with(token: Option<&str>, edit: impl FnOnce(&mut CellFile)) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let mut cell = CellFile {
            imaging: SimImaging::Ideal,
            ..CellFile::default()
        };
        edit(&mut cell);
        let path = dir.path().join("cell.toml");
        cell.save(&path).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let token_s = token.map(str::to_string);
        let p2: PathBuf = path.clone();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
                let addr = listener.local_addr().unwrap();
                let cell = CellFile::load(&p2).unwrap();
                let console =
                    Console::start(cell, Some(p2), hardware::from_cell_file(), addr, token_s)
                        .unwrap();
                tx.send(addr).unwrap();
                console
                    .serve(listener, async {
                        let _ = stop_rx.await;
                    })
                    .await
                    .unwrap();
            });
        });
        let addr = rx.recv_timeout(Duration::from_secs(60)).unwrap();
        Self {
            addr,
            dir,
            token: token.map(str::to_string),
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    /// The Host header a browser on this machine sends.
    pub fn host(&self) -> String {
        self.addr.to_string()
    }

    /// The headers of a page of this console: Host, and the token when there is one.
    pub fn base_headers(&self) -> Vec<(String, String)> {
        let mut h = vec![("Host".to_string(), self.host())];
        if let Some(t) = &self.token {
            h.push(("X-Console-Token".into(), t.clone()));
        }
        h
    }

    /// GET with this console's base headers plus `extra`.
    pub fn get(&self, path: &str, extra: &[(&str, &str)]) -> Response {
        let mut h = self.base_headers();
        h.extend(extra.iter().map(|(a, b)| (a.to_string(), b.to_string())));
        request(self.addr, "GET", path, &h, None)
    }

    /// POST of a JSON body with this console's base headers, its own Origin, and `extra`.
    pub fn post(&self, path: &str, body: &str, extra: &[(&str, &str)]) -> Response {
        let mut h = self.base_headers();
        h.push(("Origin".into(), format!("http://{}", self.host())));
        h.push(("Content-Type".into(), "application/json".into()));
        h.extend(extra.iter().map(|(a, b)| (a.to_string(), b.to_string())));
        request(self.addr, "POST", path, &h, Some(body.as_bytes()))
    }

    /// Claims control; returns the session id.
    pub fn claim(&self) -> String {
        let r = self.post("/api/session", "{}", &[]);
        assert_eq!(r.status, 200, "{}", r.text());
        r.json()["session"].as_str().unwrap().to_string()
    }

    /// A controlling session's POST.
    pub fn act(&self, session: &str, path: &str, body: &str) -> Response {
        self.post(path, body, &[("X-Console-Session", session)])
    }

    /// The state, as seen by `session`.
    pub fn state(&self, session: &str) -> Value {
        let r = self.get("/api/state", &[("X-Console-Session", session)]);
        assert_eq!(r.status, 200, "{}", r.text());
        r.json()
    }

    /// Waits until job `id` is no longer running; returns its final status.
    pub fn wait_job(&self, session: &str, id: u64, timeout: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let s = self.state(session);
            let j = &s["job"];
            if j["id"].as_u64() == Some(id) && j["state"] != "running" && s["busy"] == false {
                return j.clone();
            }
            assert!(
                t0.elapsed() < timeout,
                "job {id} still running after {timeout:?}: {j}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Runs a job action and waits for it; panics unless it is `done`.
    pub fn run_job(&self, session: &str, path: &str, body: &str) -> Value {
        let r = self.act(session, path, body);
        assert_eq!(r.status, 200, "{path}: {}", r.text());
        let id = r.json()["job"].as_u64().unwrap();
        let j = self.wait_job(session, id, Duration::from_secs(120));
        assert_eq!(j["state"], "done", "{path}: {j}");
        j
    }
}

/// An HTTP response.
pub struct Response {
    /// Status code.
    pub status: u16,
    /// Header lines, lower-case names.
    pub headers: Vec<(String, String)>,
    /// Body bytes.
    pub body: Vec<u8>,
}

impl Response {
    /// The body as text.
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
    /// The body as JSON.
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }
    /// A header's value.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
}

/// One HTTP/1.1 request with `Connection: close`; the response read to the end.
pub fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(String, String)],
    body: Option<&[u8]>,
) -> Response {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let mut req = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    for (n, v) in headers {
        req.push_str(&format!("{n}: {v}\r\n"));
    }
    if let Some(b) = body {
        req.push_str(&format!("Content-Length: {}\r\n", b.len()));
    }
    req.push_str("\r\n");
    s.write_all(req.as_bytes()).unwrap();
    if let Some(b) = body {
        s.write_all(b).unwrap();
    }
    // Read the header block, then the body by its length (a server may keep the connection
    // open despite `Connection: close`), by its chunks, or to the end.
    let mut raw = Vec::new();
    let mut buf = [0u8; 65536];
    let head_end = loop {
        if let Some(p) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            break p + 4;
        }
        let n = s.read(&mut buf).unwrap();
        assert!(n > 0, "connection closed before the headers");
        raw.extend_from_slice(&buf[..n]);
    };
    let head = String::from_utf8_lossy(&raw[..head_end]).to_ascii_lowercase();
    let length = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse::<usize>().ok());
    let chunked = head.contains("transfer-encoding: chunked");
    loop {
        let body = raw.len() - head_end;
        if length.is_some_and(|n| body >= n) || (chunked && raw.ends_with(b"0\r\n\r\n")) {
            break;
        }
        let n = s.read(&mut buf).unwrap();
        if n == 0 {
            break;
        }
        raw.extend_from_slice(&buf[..n]);
    }
    parse_response(&raw)
}

/// Parses a complete HTTP/1.1 response (content-length or chunked body).
pub fn parse_response(raw: &[u8]) -> Response {
    let end = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a header block");
    let head = String::from_utf8_lossy(&raw[..end]).into_owned();
    let mut lines = head.split("\r\n");
    let status: u16 = lines
        .next()
        .unwrap()
        .split(' ')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(n, v)| (n.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    let mut body = raw[end + 4..].to_vec();
    if headers
        .iter()
        .any(|(n, v)| n == "transfer-encoding" && v.contains("chunked"))
    {
        let mut out = Vec::new();
        let mut rest = &body[..];
        loop {
            let nl = rest.windows(2).position(|w| w == b"\r\n").unwrap();
            let size =
                usize::from_str_radix(String::from_utf8_lossy(&rest[..nl]).trim(), 16).unwrap();
            if size == 0 {
                break;
            }
            out.extend_from_slice(&rest[nl + 2..nl + 2 + size]);
            rest = &rest[nl + 2 + size + 2..];
        }
        body = out;
    }
    Response {
        status,
        headers,
        body,
    }
}
