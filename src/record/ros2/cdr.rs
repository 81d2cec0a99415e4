//! CDR payloads as ROS 2 writes them: the encapsulation header `00 01 00 00` (plain CDR,
//! little-endian), then the message, serialised by `cdr-encoding` (RustDDS's CDR crate)
//! through serde. Alignment counts from the end of the header, as the XCDR1 rules and
//! Fast-CDR have it; `cdr-encoding` counts from the start of its own output, so the
//! header is written before it.

use crate::record::error::RecordError;
use crate::record::sink::Sink;
use byteorder::LittleEndian;

/// CDR_LE, options 0.
pub const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// `message` as a ROS 2 CDR payload.
pub fn encode_into(buf: &mut Vec<u8>, message: &impl serde::Serialize) {
    buf.extend_from_slice(&ENCAPSULATION);
    cdr_encoding::to_writer::<_, LittleEndian, _>(&mut *buf, message)
        .expect("the ROS 2 messages serialise to CDR");
}

/// A ROS 2 CDR payload (little-endian, the encapsulation header first) decoded, if it is
/// one and holds exactly a `T`.
pub fn decode<T: serde::de::DeserializeOwned>(payload: &[u8]) -> Option<T> {
    let body = payload.strip_prefix(&ENCAPSULATION)?;
    let (value, used) = cdr_encoding::from_bytes::<T, LittleEndian>(body).ok()?;
    (used == body.len()).then_some(value)
}

/// Writes `message` on `topic` at `ns` simulated nanoseconds, as a ROS 2 CDR payload.
pub fn write(
    sink: &mut Sink,
    topic: &str,
    ns: u64,
    message: &impl serde::Serialize,
) -> Result<(), RecordError> {
    sink.write_with(topic, ns, |buf| encode_into(buf, message))
}
