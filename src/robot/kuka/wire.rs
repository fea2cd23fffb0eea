//! The KUKAVARPROXY wire format (spec/robot-link.md#wire-format): every message is a 16-bit
//! message id and a 16-bit length of the rest, big-endian, then the body. A request's body is
//! the mode (0 read, 1 write), the variable name and, for a write, the value, each text field
//! behind its own 16-bit length. A reply's body is the mode, the value and three status bytes,
//! the last of which is 1 when the controller did what was asked.
//!
//! Pure functions over bytes, so that the client, the simulated controller and the fuzz target
//! share one reading of the format. The 16-bit length fields bound every message to 64 KiB.

use std::io::Read;

/// Largest body a 16-bit length field can announce, bytes.
pub const MAX_BODY: usize = u16::MAX as usize;

/// Read or write, as the mode byte says.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Mode 0: read a variable.
    Read,
    /// Mode 1: write a variable.
    Write,
}

impl Mode {
    fn byte(self) -> u8 {
        match self {
            Mode::Read => 0,
            Mode::Write => 1,
        }
    }
}

/// What is wrong with a message.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// A variable name or value is not printable ASCII (KRL names and values are).
    #[error("{what} {text:?} is not printable ASCII")]
    NotAscii {
        /// "variable name" or "value".
        what: &'static str,
        /// The offending text.
        text: String,
    },
    /// A field does not fit its 16-bit length (or the message its length field).
    #[error("{what} of {len} bytes does not fit the protocol's 16-bit length field")]
    TooLong {
        /// Which field.
        what: &'static str,
        /// Its length, bytes.
        len: usize,
    },
    /// The body ends before a field it announces.
    #[error("message body of {len} bytes ends inside its {field}")]
    Truncated {
        /// The field that is cut.
        field: &'static str,
        /// Length of the body, bytes.
        len: usize,
    },
    /// The mode byte is neither 0 (read) nor 1 (write).
    #[error("unknown mode byte {0} (0 is read, 1 is write)")]
    UnknownMode(u8),
    /// Bytes follow the last field of a request.
    #[error("{0} bytes after the request's last field")]
    TrailingBytes(usize),
}

/// A request as the controller receives it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Request {
    /// The message id, echoed in the reply.
    pub id: u16,
    /// Read or write.
    pub mode: Mode,
    /// The variable's name.
    pub name: String,
    /// The value to write (`None` for a read).
    pub value: Option<String>,
}

/// A reply as the client receives it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reply {
    /// The message id of the request it answers.
    pub id: u16,
    /// The mode byte as sent.
    pub mode: u8,
    /// The variable's value (after a write, the value written) as text.
    pub value: String,
    /// Whether the last status byte is 1 (the controller did what was asked).
    pub ok: bool,
}

fn printable(what: &'static str, text: &str) -> Result<(), WireError> {
    if text.bytes().all(|b| (0x20..0x7f).contains(&b)) {
        Ok(())
    } else {
        Err(WireError::NotAscii {
            what,
            text: text.to_owned(),
        })
    }
}

fn push_field(out: &mut Vec<u8>, what: &'static str, bytes: &[u8]) -> Result<(), WireError> {
    let len = u16::try_from(bytes.len()).map_err(|_| WireError::TooLong {
        what,
        len: bytes.len(),
    })?;
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(bytes);
    Ok(())
}

fn frame(id: u16, body: Vec<u8>) -> Result<Vec<u8>, WireError> {
    let len = u16::try_from(body.len()).map_err(|_| WireError::TooLong {
        what: "message",
        len: body.len(),
    })?;
    let mut out = Vec::with_capacity(4 + body.len());
    out.extend_from_slice(&id.to_be_bytes());
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(&body);
    Ok(out)
}

//= spec/robot-link.md#wire-format
//# A variable name or value that is not printable ASCII, or does not fit its 16-bit length
//# field, MUST be refused before anything is sent.
/// The bytes of a request: `value` `None` reads the variable `name`, `Some` writes it.
pub fn encode_request(id: u16, name: &str, value: Option<&str>) -> Result<Vec<u8>, WireError> {
    printable("variable name", name)?;
    let mode = if value.is_some() {
        Mode::Write
    } else {
        Mode::Read
    };
    let mut body = vec![mode.byte()];
    push_field(&mut body, "variable name", name.as_bytes())?;
    if let Some(v) = value {
        printable("value", v)?;
        push_field(&mut body, "value", v.as_bytes())?;
    }
    frame(id, body)
}

/// The bytes of a reply to request `id`.
pub fn encode_reply(id: u16, mode: u8, value: &str, ok: bool) -> Result<Vec<u8>, WireError> {
    let mut body = vec![mode];
    push_field(&mut body, "value", value.as_bytes())?;
    body.extend_from_slice(&[0, 1, u8::from(ok)]);
    frame(id, body)
}

/// A 16-bit length and the field behind it, from `body[at..]`.
fn take_field<'a>(
    body: &'a [u8],
    at: &mut usize,
    field: &'static str,
) -> Result<&'a [u8], WireError> {
    let truncated = WireError::Truncated {
        field,
        len: body.len(),
    };
    let len_bytes = body.get(*at..*at + 2).ok_or(truncated.clone())?;
    let len = usize::from(u16::from_be_bytes([len_bytes[0], len_bytes[1]]));
    let start = *at + 2;
    let bytes = body.get(start..start + len).ok_or(truncated)?;
    *at = start + len;
    Ok(bytes)
}

fn text(what: &'static str, bytes: &[u8]) -> Result<String, WireError> {
    let s = String::from_utf8_lossy(bytes).into_owned();
    printable(what, &s)?;
    Ok(s)
}

/// Parses a request's body (the bytes after the 4-byte header).
pub fn decode_request(id: u16, body: &[u8]) -> Result<Request, WireError> {
    let mode = match body.first() {
        Some(0) => Mode::Read,
        Some(1) => Mode::Write,
        Some(&b) => return Err(WireError::UnknownMode(b)),
        None => {
            return Err(WireError::Truncated {
                field: "mode byte",
                len: 0,
            })
        }
    };
    let mut at = 1;
    let name = text("variable name", take_field(body, &mut at, "variable name")?)?;
    let value = match mode {
        Mode::Read => None,
        Mode::Write => Some(text("value", take_field(body, &mut at, "value")?)?),
    };
    if at != body.len() {
        return Err(WireError::TrailingBytes(body.len() - at));
    }
    Ok(Request {
        id,
        mode,
        name,
        value,
    })
}

//= spec/robot-link.md#wire-format
//# A reply whose body ends inside a field it announces, or that lacks the three status bytes,
//# MUST be refused as a protocol error.
/// Parses a reply's body (the bytes after the 4-byte header) to request `id`.
pub fn decode_reply(id: u16, body: &[u8]) -> Result<Reply, WireError> {
    let mode = *body.first().ok_or(WireError::Truncated {
        field: "mode byte",
        len: 0,
    })?;
    let mut at = 1;
    let value = String::from_utf8_lossy(take_field(body, &mut at, "value")?).into_owned();
    let status = body
        .get(at..)
        .filter(|s| s.len() >= 3)
        .ok_or(WireError::Truncated {
            field: "status bytes",
            len: body.len(),
        })?;
    Ok(Reply {
        id,
        mode,
        value,
        ok: status.last() == Some(&1),
    })
}

/// Reads one message (header and body) from `r`: its id and body. The body is at most
/// [`MAX_BODY`] bytes, as the length field allows.
pub fn read_message(r: &mut impl Read) -> std::io::Result<(u16, Vec<u8>)> {
    let mut header = [0u8; 4];
    r.read_exact(&mut header)?;
    let id = u16::from_be_bytes([header[0], header[1]]);
    let len = usize::from(u16::from_be_bytes([header[2], header[3]]));
    let mut body = vec![0u8; len];
    r.read_exact(&mut body)?;
    Ok((id, body))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_read_request_is_laid_out_as_the_protocol_says() {
        // id 0x0102, body: mode 0, name length 8, "$POS_ACT" (hand-assembled bytes).
        let bytes = encode_request(0x0102, "$POS_ACT", None).unwrap();
        let mut want = vec![0x01, 0x02, 0x00, 11, 0, 0, 8];
        want.extend_from_slice(b"$POS_ACT");
        assert_eq!(bytes, want);
        let back = decode_request(0x0102, &bytes[4..]).unwrap();
        assert_eq!((back.mode, back.name.as_str()), (Mode::Read, "$POS_ACT"));
    }

    #[test]
    fn a_write_request_carries_the_value_behind_its_own_length() {
        let bytes = encode_request(7, "DV_CMD", Some("12")).unwrap();
        let mut want = vec![0, 7, 0, 13, 1, 0, 6];
        want.extend_from_slice(b"DV_CMD");
        want.extend_from_slice(&[0, 2]);
        want.extend_from_slice(b"12");
        assert_eq!(bytes, want);
        let back = decode_request(7, &bytes[4..]).unwrap();
        assert_eq!(back.value.as_deref(), Some("12"));
    }

    #[test]
    fn replies_round_trip_and_the_last_status_byte_decides() {
        let ok = encode_reply(9, 0, "TRUE", true).unwrap();
        assert_eq!(&ok[ok.len() - 3..], &[0, 1, 1]);
        let r = decode_reply(9, &ok[4..]).unwrap();
        assert!(r.ok);
        assert_eq!(r.value, "TRUE");
        let bad = encode_reply(9, 0, "", false).unwrap();
        assert!(!decode_reply(9, &bad[4..]).unwrap().ok);
    }

    //= spec/robot-link.md#wire-format
    //= type=test
    //# A variable name or value that is not printable ASCII, or does not fit its 16-bit length
    //# field, MUST be refused before anything is sent.
    #[test]
    fn bad_requests_are_refused_before_sending() {
        assert!(matches!(
            encode_request(1, "DV_\u{e9}", None),
            Err(WireError::NotAscii { .. })
        ));
        assert!(matches!(
            encode_request(1, "A", Some("x\ny")),
            Err(WireError::NotAscii { .. })
        ));
        let long = "X".repeat(70_000);
        assert!(matches!(
            encode_request(1, "A", Some(&long)),
            Err(WireError::TooLong { .. })
        ));
        // A value that fits its field but not the message.
        let near = "X".repeat(65_530);
        assert!(matches!(
            encode_request(1, "A", Some(&near)),
            Err(WireError::TooLong {
                what: "message",
                ..
            })
        ));
    }

    //= spec/robot-link.md#wire-format
    //= type=test
    //# A reply whose body ends inside a field it announces, or that lacks the three status bytes,
    //# MUST be refused as a protocol error.
    #[test]
    fn truncated_or_overlong_bodies_are_refused() {
        // A value length of 10 with 2 bytes behind it.
        assert!(matches!(
            decode_reply(1, &[0, 0, 10, b'a', b'b']),
            Err(WireError::Truncated { field: "value", .. })
        ));
        // No status bytes.
        assert!(matches!(
            decode_reply(1, &[0, 0, 1, b'a']),
            Err(WireError::Truncated {
                field: "status bytes",
                ..
            })
        ));
        assert!(matches!(
            decode_reply(1, &[]),
            Err(WireError::Truncated { .. })
        ));
        assert!(matches!(
            decode_request(1, &[2, 0, 0]),
            Err(WireError::UnknownMode(2))
        ));
        assert!(matches!(
            decode_request(1, &[0, 0, 1, b'A', b'!']),
            Err(WireError::TrailingBytes(1))
        ));
    }

    #[test]
    fn read_message_reads_exactly_one_message() {
        let mut two = encode_request(1, "A", None).unwrap();
        two.extend(encode_request(2, "B", None).unwrap());
        let mut r = std::io::Cursor::new(two);
        assert_eq!(read_message(&mut r).unwrap().0, 1);
        let (id, body) = read_message(&mut r).unwrap();
        assert_eq!(
            (id, decode_request(id, &body).unwrap().name.as_str()),
            (2, "B")
        );
        assert!(read_message(&mut r).is_err());
    }
}
