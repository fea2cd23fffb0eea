//! The [`Robot`] over KUKAVARPROXY: `$POS_ACT` for the pose, and a move as a sequence-numbered
//! handshake with the KRL program `data/krl/drillvision_link.src` (spec/robot-link.md).

use super::krl;
use super::wire::{self, WireError};
use super::{LinkError, Variables};
use crate::robot::{Pose, Robot, RobotError};
use std::io::{ErrorKind, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// How to reach the controller and how long to wait for it.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkConfig {
    /// `host:port` of KUKAVARPROXY (port 7000 on a KRC4).
    pub address: String,
    /// Longest wait for a TCP connection.
    pub connect_timeout: Duration,
    /// Longest wait for the reply to one request.
    pub reply_timeout: Duration,
    /// Longest wait for the controller to acknowledge a move.
    pub move_timeout: Duration,
    /// Pause between two reads of the acknowledgement while a move runs.
    pub poll_interval: Duration,
    /// Connection attempts after a lost connection before giving up.
    pub reconnect_attempts: u32,
    /// Names of the KRL variables of the handshake.
    pub variables: Variables,
}

impl LinkConfig {
    /// The defaults for a controller at `address`: 2 s to connect, 1 s per reply, 60 s per
    /// move, the acknowledgement read every 10 ms, 3 reconnection attempts.
    pub fn new(address: impl Into<String>) -> Self {
        Self {
            address: address.into(),
            connect_timeout: Duration::from_secs(2),
            reply_timeout: Duration::from_secs(1),
            move_timeout: Duration::from_secs(60),
            poll_interval: Duration::from_millis(10),
            reconnect_attempts: 3,
            variables: Variables::default(),
        }
    }

    /// Sets the reply timeout.
    pub fn with_reply_timeout(mut self, t: Duration) -> Self {
        self.reply_timeout = t;
        self
    }

    /// Sets the move timeout.
    pub fn with_move_timeout(mut self, t: Duration) -> Self {
        self.move_timeout = t;
        self
    }

    /// Sets the poll interval.
    pub fn with_poll_interval(mut self, t: Duration) -> Self {
        self.poll_interval = t;
        self
    }
}

#[derive(Debug)]
struct Connection {
    stream: Option<TcpStream>,
    next_id: u16,
}

/// A KUKA robot reached through KUKAVARPROXY.
#[derive(Debug)]
pub struct KukaRobot {
    config: LinkConfig,
    address: SocketAddr,
    connection: Mutex<Connection>,
}

/// Whether an I/O error is the controller not answering in time (as opposed to a broken
/// connection).
fn is_timeout(e: &std::io::Error) -> bool {
    matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut)
}

impl KukaRobot {
    /// Connects to the controller and reads `$POS_ACT` once, so that a wrong address or a
    /// proxy without a robot program fails here rather than at the first move.
    pub fn connect(config: LinkConfig) -> Result<Self, LinkError> {
        let address = config
            .address
            .to_socket_addrs()
            .map_err(|source| LinkError::Connect {
                address: config.address.clone(),
                source,
            })?
            .next()
            .ok_or_else(|| LinkError::Connect {
                address: config.address.clone(),
                source: std::io::Error::new(ErrorKind::NotFound, "the name resolves to nothing"),
            })?;
        let robot = Self {
            config,
            address,
            connection: Mutex::new(Connection {
                stream: None,
                next_id: 0,
            }),
        };
        robot.pose_of_controller()?;
        Ok(robot)
    }

    /// The address connected to.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    fn lock(&self) -> MutexGuard<'_, Connection> {
        self.connection
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn open(&self) -> Result<TcpStream, LinkError> {
        let connect_error = |source| LinkError::Connect {
            address: self.config.address.clone(),
            source,
        };
        let stream = TcpStream::connect_timeout(&self.address, self.config.connect_timeout)
            .map_err(connect_error)?;
        stream
            .set_read_timeout(Some(self.config.reply_timeout))
            .and_then(|()| stream.set_write_timeout(Some(self.config.reply_timeout)))
            .and_then(|()| stream.set_nodelay(true))
            .map_err(connect_error)?;
        Ok(stream)
    }

    /// One request and its reply on the current connection (opened if there is none). Any
    /// failure drops the connection, so that a late reply is never read as the next one.
    fn exchange(&self, name: &str, value: Option<&str>) -> Result<String, LinkError> {
        let mut c = self.lock();
        let id = c.next_id;
        c.next_id = c.next_id.wrapping_add(1);
        let request = wire::encode_request(id, name, value).map_err(|e| LinkError::Request {
            variable: name.to_owned(),
            source: e,
        })?;
        if c.stream.is_none() {
            c.stream = Some(self.open()?);
        }
        let stream = c.stream.as_mut().expect("opened above");
        let during = |what: &str| format!("{what} {name}");
        let result = stream
            .write_all(&request)
            .map_err(|e| (e, "sending"))
            .and_then(|()| wire::read_message(stream).map_err(|e| (e, "awaiting the reply to")));
        let (reply_id, body) = match result {
            Ok(m) => m,
            Err((e, what)) => {
                c.stream = None;
                //= spec/robot-link.md#move-handshake
                //# Every request MUST end within the reply timeout, and every move within the
                //# move timeout, with an error naming the controller's address and what was
                //# awaited.
                return Err(if is_timeout(&e) {
                    LinkError::Timeout {
                        address: self.config.address.clone(),
                        awaited: during("the reply to a request for"),
                        after: self.config.reply_timeout,
                    }
                } else {
                    LinkError::Io {
                        address: self.config.address.clone(),
                        during: during(what),
                        source: e,
                    }
                });
            }
        };
        let protocol = |detail: String| LinkError::Protocol {
            address: self.config.address.clone(),
            variable: name.to_owned(),
            detail,
        };
        //= spec/robot-link.md#wire-format
        //# A reply whose message id differs from the request's MUST be refused as a protocol
        //# error naming both ids.
        if reply_id != id {
            c.stream = None;
            return Err(protocol(format!(
                "reply has message id {reply_id}, the request had {id}"
            )));
        }
        let reply = wire::decode_reply(id, &body).map_err(|e: WireError| {
            c.stream = None;
            protocol(e.to_string())
        })?;
        if !reply.ok {
            return Err(LinkError::Refused {
                address: self.config.address.clone(),
                variable: name.to_owned(),
            });
        }
        Ok(reply.value)
    }

    //= spec/robot-link.md#move-handshake
    //# A read that fails because the connection was lost MUST be sent again on a new
    //# connection, up to the configured number of attempts; a timeout MUST NOT be retried.
    /// A request, sent again on a new connection after a lost one when `retry` (reads, and
    /// writes whose repetition changes nothing).
    fn request(&self, name: &str, value: Option<&str>, retry: bool) -> Result<String, LinkError> {
        let mut attempt = 0;
        loop {
            match self.exchange(name, value) {
                Err(e @ (LinkError::Io { .. } | LinkError::Connect { .. }))
                    if retry && attempt < self.config.reconnect_attempts =>
                {
                    attempt += 1;
                    // A short, growing pause: a controller restarting its proxy needs a moment.
                    std::thread::sleep(Duration::from_millis(20 * u64::from(attempt)));
                    drop(e);
                }
                other => return other,
            }
        }
    }

    /// Reads a KRL variable as text (sent again on a new connection after a lost one).
    pub fn read_variable(&self, name: &str) -> Result<String, LinkError> {
        self.request(name, None, true)
    }

    /// Writes a KRL variable (a global of `$config.dat`) once and returns the value the
    /// controller reports back. A lost connection is an error: whether the write arrived is
    /// for the caller to find out by reading the variable.
    pub fn write_variable(&self, name: &str, value: &str) -> Result<String, LinkError> {
        self.request(name, Some(value), false)
    }

    fn read_int(&self, name: &str) -> Result<i64, LinkError> {
        let text = self.read_variable(name)?;
        krl::parse_int(&text).ok_or_else(|| LinkError::BadValue {
            variable: name.to_owned(),
            value: text,
            expected: "an INT",
        })
    }

    fn pose_of_controller(&self) -> Result<Pose, LinkError> {
        let name = &self.config.variables.pose;
        let text = self.read_variable(name)?;
        krl::parse_pose(&text).map_err(|e| LinkError::BadValue {
            variable: name.clone(),
            value: e.text,
            expected: "a KRL pose {X, Y, Z, A, B, C}",
        })
    }

    /// The handshake of one move (spec/robot-link.md#move-handshake).
    fn command_move(&self, target: &Pose) -> Result<(), LinkError> {
        let v = &self.config.variables;
        let ack = self.read_int(&v.ack)?;
        let cmd = self.read_int(&v.command)?;
        //= spec/robot-link.md#move-handshake
        //# A move MUST be requested only when the command number equals the acknowledged
        //# number (no move in progress), by writing the target before the command number.
        if cmd != ack {
            return Err(LinkError::Busy { command: cmd, ack });
        }
        // Writing the target again changes nothing while no move is requested.
        self.request(&v.target, Some(&krl::format_frame(target)), true)?;
        let seq = if ack >= i64::from(i32::MAX) || ack < 0 {
            1
        } else {
            ack + 1
        };
        //= spec/robot-link.md#move-handshake
        //# After a lost connection the link MUST read the command number before writing it
        //# again, so that no move is commanded twice.
        if let Err(e) = self.write_variable(&v.command, &seq.to_string()) {
            if !matches!(e, LinkError::Io { .. }) {
                return Err(e);
            }
            // The write may have reached the controller before the connection failed.
            if self.read_int(&v.command)? != seq {
                self.write_variable(&v.command, &seq.to_string())?;
            }
        }
        let start = Instant::now();
        loop {
            if self.read_int(&v.ack)? == seq {
                break;
            }
            if start.elapsed() > self.config.move_timeout {
                return Err(LinkError::Timeout {
                    address: self.config.address.clone(),
                    awaited: format!("{} = {seq} (the end of the move)", v.ack),
                    after: self.config.move_timeout,
                });
            }
            std::thread::sleep(self.config.poll_interval);
        }
        //= spec/robot-link.md#move-handshake
        //# A non-zero status after a move MUST be reported as a controller error with its
        //# code.
        match self.read_int(&v.status)? {
            0 => Ok(()),
            code => Err(LinkError::MoveFailed { code }),
        }
    }
}

impl Robot for KukaRobot {
    fn pose(&self) -> Result<Pose, RobotError> {
        Ok(self.pose_of_controller()?)
    }

    fn move_to(&mut self, target: &Pose) -> Result<(), RobotError> {
        if !target.is_finite() {
            return Err(RobotError::InvalidMotion(format!(
                "target pose is not finite: {target}"
            )));
        }
        Ok(self.command_move(target)?)
    }
}
