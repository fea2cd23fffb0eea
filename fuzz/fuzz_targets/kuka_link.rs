//! The robot link's readers of what a controller sends: replies and requests of the
//! KUKAVARPROXY wire format and KRL poses; what parses is well-formed (re-encodes to the same
//! bytes, or holds finite numbers).
#![no_main]

use drillvision::robot::kuka::{krl, wire};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut cursor = std::io::Cursor::new(data);
    if let Ok((id, body)) = wire::read_message(&mut cursor) {
        assert!(body.len() <= wire::MAX_BODY);
        if let Ok(r) = wire::decode_request(id, &body) {
            let again = wire::encode_request(id, &r.name, r.value.as_deref()).unwrap();
            assert_eq!(&again[4..], &body[..]);
        }
        let _ = wire::decode_reply(id, &body);
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(p) = krl::parse_pose(text) {
            assert!(p.is_finite());
        }
    }
});
