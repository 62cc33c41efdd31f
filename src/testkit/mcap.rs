//! An MCAP writer for any [`Message`]s: one schema and one channel per topic, added at the
//! topic's first message, every message's sequence its index in the list. The layout (chunk
//! size and compression, profile, summary) is the caller's `mcap::WriteOptions`.
//!
//! The simulator has its own writer (`sim::writer::SimWriter`): it streams a long run with its
//! five channels declared up front and a sequence per channel, as `ros2 bag record` does,
//! where this one takes a test's whole list of messages on whatever topics it names.

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use super::{Message, Schema};
use crate::export::writer::WriteError;
use crate::recording::Encoding;

/// The MCAP message encoding and schema encoding of `encoding`'s payloads.
fn encodings(encoding: Encoding) -> (&'static str, &'static str) {
    match encoding {
        Encoding::Cdr => ("cdr", "ros2msg"),
        Encoding::Ros1 => ("ros1", "ros1msg"),
    }
}

/// Writes `messages`, in the order given, as an MCAP to `out` laid out by `options`, payloads
/// in `encoding` and schemas from `schema`; returns `out` once the file is finished.
pub fn write<W: Write + Seek>(
    out: W,
    options: mcap::WriteOptions,
    encoding: Encoding,
    schema: Schema,
    messages: &[Message],
) -> Result<W, mcap::McapError> {
    let (message_encoding, schema_encoding) = encodings(encoding);
    let mut writer = options.create(out)?;
    let mut channels: BTreeMap<&str, u16> = BTreeMap::new();
    for (i, m) in messages.iter().enumerate() {
        let channel = match channels.get(m.topic.as_str()) {
            Some(c) => *c,
            None => {
                let text = schema.definition(&m.type_name);
                let s = writer.add_schema(&m.type_name, schema_encoding, text.as_bytes())?;
                let c = writer.add_channel(s, &m.topic, message_encoding, &BTreeMap::new())?;
                channels.insert(&m.topic, c);
                c
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: i as u32,
            log_time: m.t_ns,
            publish_time: m.t_ns,
        };
        writer.write_to_known_channel(&header, &m.data)?;
    }
    writer.finish()?;
    Ok(writer.into_inner())
}

/// [`write()`] to the file `path`.
pub fn write_file(
    path: &Path,
    options: mcap::WriteOptions,
    encoding: Encoding,
    schema: Schema,
    messages: &[Message],
) -> Result<(), WriteError> {
    let io = |source| WriteError::Io { path: path.to_owned(), source };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut out = write(BufWriter::new(file), options, encoding, schema, messages)
        .map_err(|source| WriteError::Mcap { path: path.to_owned(), source })?;
    out.flush().map_err(io)
}

/// [`write()`] to memory.
pub fn to_bytes(
    options: mcap::WriteOptions,
    encoding: Encoding,
    schema: Schema,
    messages: &[Message],
) -> Result<Vec<u8>, mcap::McapError> {
    Ok(write(std::io::Cursor::new(Vec::new()), options, encoding, schema, messages)?.into_inner())
}
