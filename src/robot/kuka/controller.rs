//! A simulated KUKA controller: KUKAVARPROXY's protocol on a TCP port, backed by the simulated
//! robot, with the KRL program of `data/krl/drillvision_link.src` run as a thread
//! (spec/robot-link.md#simulated-controller). Faults can be injected for the tests: a
//! connection dropped after a move is commanded, malformed replies, a controller that stops
//! answering.

use super::{krl, status, wire, Variables};
use crate::robot::{Pose, Robot, SimRobot};
use std::collections::HashMap;
use std::io::Write;
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

/// Faults the simulated controller injects (all off by default).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ControllerFaults {
    /// After the first write of the command number (applied), close the connection without
    /// replying, as a network drop in the middle of a move would.
    pub drop_after_first_command: bool,
    /// Reply to reads of this variable with a malformed message (a value length beyond the
    /// body).
    pub malformed_replies_to: Option<String>,
    /// After this many requests in all, read requests and never reply.
    pub silent_after: Option<usize>,
    /// Reply with the request's message id plus this (0: the right id).
    pub reply_id_offset: u16,
}

impl ControllerFaults {
    /// No faults.
    pub fn none() -> Self {
        Self::default()
    }
}

/// Configuration of the simulated controller.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// How long the simulated robot takes for a move.
    pub move_duration: Duration,
    /// The KRL program's limit on one move (`DV_MAX_MOVE`), mm.
    pub max_move_mm: f64,
    /// The injected faults.
    pub faults: ControllerFaults,
}

impl Default for ControllerConfig {
    /// 20 ms per move, 50 mm per move, no faults.
    fn default() -> Self {
        Self {
            move_duration: Duration::from_millis(20),
            max_move_mm: 50.0,
            faults: ControllerFaults::none(),
        }
    }
}

impl ControllerConfig {
    /// Sets the faults.
    pub fn with_faults(mut self, faults: ControllerFaults) -> Self {
        self.faults = faults;
        self
    }
}

#[derive(Debug)]
struct Globals {
    robot: SimRobot,
    values: HashMap<String, String>,
}

#[derive(Debug)]
struct Shared {
    globals: Mutex<Globals>,
    config: ControllerConfig,
    names: Variables,
    stop: AtomicBool,
    requests: AtomicUsize,
    command_writes: AtomicUsize,
    moves: AtomicUsize,
    dropped: AtomicBool,
    /// A clone of each open connection (by number), to shut them down on stop; a connection's
    /// thread removes its own when it ends, so a long-running server holds only open ones.
    streams: Mutex<HashMap<u64, TcpStream>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A simulated controller serving KUKAVARPROXY's protocol; stops when dropped.
#[derive(Debug)]
pub struct SimController {
    address: SocketAddr,
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
}

/// `$POS_ACT` as a KRC reports it: an `E6POS` with status, turn and external axes.
fn e6pos(pose: &Pose) -> String {
    let frame = krl::format_frame(pose);
    let inner = frame.trim_start_matches('{').trim_end_matches('}');
    format!("{{E6POS: {inner}, S 2, T 35, E1 0.0, E2 0.0, E3 0.0, E4 0.0, E5 0.0, E6 0.0}}")
}

impl SimController {
    /// Serves `robot` on `address` (`127.0.0.1:0` picks a free port; see
    /// [`SimController::address`]).
    pub fn start(
        robot: SimRobot,
        address: &str,
        config: ControllerConfig,
    ) -> std::io::Result<Self> {
        let listener = TcpListener::bind(address)?;
        listener.set_nonblocking(true)?;
        let address = listener.local_addr()?;
        let names = Variables::default();
        let here = robot.pose().map_err(std::io::Error::other)?;
        let values = HashMap::from([
            (names.target.clone(), krl::format_frame(&here)),
            (names.command.clone(), "0".to_owned()),
            (names.ack.clone(), "0".to_owned()),
            (names.status.clone(), status::DONE.to_string()),
            ("DV_MAX_MOVE".to_owned(), format!("{}", config.max_move_mm)),
        ]);
        let shared = Arc::new(Shared {
            globals: Mutex::new(Globals { robot, values }),
            config,
            names,
            stop: AtomicBool::new(false),
            requests: AtomicUsize::new(0),
            command_writes: AtomicUsize::new(0),
            moves: AtomicUsize::new(0),
            dropped: AtomicBool::new(false),
            streams: Mutex::new(HashMap::new()),
        });
        let accept = {
            let shared = shared.clone();
            std::thread::spawn(move || accept_loop(listener, shared))
        };
        let program = {
            let shared = shared.clone();
            std::thread::spawn(move || krl_program(shared))
        };
        Ok(Self {
            address,
            shared,
            threads: vec![accept, program],
        })
    }

    /// The address served.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Moves the robot program has executed.
    pub fn moves(&self) -> usize {
        self.shared.moves.load(Ordering::SeqCst)
    }

    /// Writes of the command number received (a move is commanded by one).
    pub fn command_writes(&self) -> usize {
        self.shared.command_writes.load(Ordering::SeqCst)
    }

    /// Connections open now.
    pub fn open_connections(&self) -> usize {
        lock(&self.shared.streams).len()
    }

    /// Requests received.
    pub fn requests(&self) -> usize {
        self.shared.requests.load(Ordering::SeqCst)
    }

    /// Stops serving: closes every connection and joins the threads.
    pub fn stop(mut self) {
        self.shut_down();
    }

    fn shut_down(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for (_, s) in lock(&self.shared.streams).drain() {
            let _ = s.shutdown(Shutdown::Both);
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for SimController {
    fn drop(&mut self) {
        self.shut_down();
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    let mut connections: Vec<JoinHandle<()>> = Vec::new();
    let mut number = 0u64;
    while !shared.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, _)) => {
                let _ = stream.set_nonblocking(false);
                let _ = stream.set_nodelay(true);
                number += 1;
                if let Ok(clone) = stream.try_clone() {
                    lock(&shared.streams).insert(number, clone);
                }
                let shared = shared.clone();
                let id = number;
                connections.retain(|c| !c.is_finished());
                connections.push(std::thread::spawn(move || {
                    serve(stream, &shared);
                    lock(&shared.streams).remove(&id);
                }));
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(2));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    for c in connections {
        let _ = c.join();
    }
}

/// One client connection: requests in, replies out, until the client or the controller closes.
fn serve(mut stream: TcpStream, shared: &Shared) {
    while let Ok((id, body)) = wire::read_message(&mut stream) {
        if shared.stop.load(Ordering::SeqCst) {
            return;
        }
        let n = shared.requests.fetch_add(1, Ordering::SeqCst) + 1;
        if shared.config.faults.silent_after.is_some_and(|k| n > k) {
            continue;
        }
        let Ok(request) = wire::decode_request(id, &body) else {
            let _ = stream.write_all(&wire::encode_reply(id, 0, "", false).unwrap_or_default());
            continue;
        };
        let name = request.name.to_ascii_uppercase();
        let mode = u8::from(request.value.is_some());
        if request.value.is_none()
            && shared.config.faults.malformed_replies_to.as_deref() == Some(name.as_str())
        {
            // A value length of 200 with 3 bytes behind it.
            let _ =
                stream.write_all(&[(id >> 8) as u8, id as u8, 0, 6, 0, 0, 200, b'{', b'X', b' ']);
            continue;
        }
        let (value, ok) = match &request.value {
            None => read_global(shared, &name),
            Some(v) => write_global(shared, &name, v),
        };
        if request.value.is_some()
            && name == shared.names.command
            && ok
            && shared.config.faults.drop_after_first_command
            && !shared.dropped.swap(true, Ordering::SeqCst)
        {
            let _ = stream.shutdown(Shutdown::Both);
            return;
        }
        let reply_id = id.wrapping_add(shared.config.faults.reply_id_offset);
        let Ok(reply) = wire::encode_reply(reply_id, mode, &value, ok) else {
            return;
        };
        if stream.write_all(&reply).is_err() {
            return;
        }
    }
}

fn read_global(shared: &Shared, name: &str) -> (String, bool) {
    let g = lock(&shared.globals);
    if name == shared.names.pose {
        return match g.robot.pose() {
            Ok(p) => (e6pos(&p), true),
            Err(_) => (String::new(), false),
        };
    }
    match g.values.get(name) {
        Some(v) => (v.clone(), true),
        None => (String::new(), false),
    }
}

//= spec/robot-link.md#simulated-controller
//# The simulated controller MUST refuse writes to system variables and to names the
//# program does not declare, and writes whose value is not of the variable's type.
/// A write, checked against the variable's KRL type; system variables (`$...`) and unknown
/// names are refused, as KUKAVARPROXY refuses what the controller does not accept.
fn write_global(shared: &Shared, name: &str, value: &str) -> (String, bool) {
    let mut g = lock(&shared.globals);
    if name.starts_with('$') || !g.values.contains_key(name) {
        return (String::new(), false);
    }
    let valid = if name == shared.names.target {
        krl::parse_pose(value).is_ok()
    } else {
        let number: Option<f64> = value.trim().parse().ok();
        if name == "DV_MAX_MOVE" {
            number.is_some_and(|v| v.is_finite() && v >= 0.0)
        } else {
            krl::parse_int(value).is_some()
        }
    };
    if !valid {
        return (String::new(), false);
    }
    if name == shared.names.command {
        shared.command_writes.fetch_add(1, Ordering::SeqCst);
    }
    g.values.insert(name.to_owned(), value.to_owned());
    (value.to_owned(), true)
}

/// The KRL program's loop (`data/krl/drillvision_link.src`): wait for a command number other
/// than the acknowledged one, check the target against `DV_MAX_MOVE`, move, write the status,
/// then acknowledge.
//= spec/robot-link.md#simulated-controller
//# The simulated program MUST check the target against DV_MAX_MOVE before moving, and
//# MUST write the status before the acknowledgement.
fn krl_program(shared: Arc<Shared>) {
    let names = &shared.names;
    let int = |g: &Globals, n: &str| g.values.get(n).and_then(|v| krl::parse_int(v));
    while !shared.stop.load(Ordering::SeqCst) {
        let job = {
            let g = lock(&shared.globals);
            match (int(&g, &names.command), int(&g, &names.ack)) {
                (Some(c), Some(a)) if c != a => Some(c),
                _ => None,
            }
        };
        let Some(command) = job else {
            std::thread::sleep(Duration::from_millis(1));
            continue;
        };
        let code = {
            let mut g = lock(&shared.globals);
            let target = g.values.get(&names.target).map(|t| krl::parse_pose(t));
            let max: f64 = g
                .values
                .get("DV_MAX_MOVE")
                .and_then(|v| v.trim().parse().ok())
                .unwrap_or(0.0);
            match (target, g.robot.pose()) {
                (Some(Ok(target)), Ok(now)) => {
                    if (now.inverse() * target).translation_part().norm().0 > max {
                        status::TOO_FAR
                    } else if g.robot.move_to(&target).is_ok() {
                        shared.moves.fetch_add(1, Ordering::SeqCst);
                        status::DONE
                    } else {
                        status::UNREACHABLE
                    }
                }
                _ => status::UNREACHABLE,
            }
        };
        std::thread::sleep(shared.config.move_duration);
        let mut g = lock(&shared.globals);
        g.values.insert(names.status.clone(), code.to_string());
        g.values.insert(names.ack.clone(), command.to_string());
    }
}
