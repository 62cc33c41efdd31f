//! rosbag2's own compression of SQLite bags, as `metadata.yaml` names it: `compression_mode`
//! `FILE` (each `.db3` compressed whole, as `.db3.zstd`) or `MESSAGE` (each `data` blob a zstd
//! frame), with `compression_format` `zstd`, the only format rosbag2 ships.
//!
//! A compressed file is decompressed once, at open, to a temporary file (SQLite reads pages at
//! random, so it cannot read a stream), within the recording's share of `TMPDIR`
//! ([`crate::recording::budget::MAX_TEMP_BYTES`]; the budget says when the copy goes). A
//! compressed message is decompressed as it is delivered, at most [`MAX_RECORD_BYTES`].

use std::io::{Read, Write};
use std::path::Path;

use tempfile::TempPath;

use crate::recording::bounded::{Codec, decompress};
use crate::recording::{MAX_RECORD_BYTES, RecordingError};

/// The first bytes of a zstd frame.
pub(super) const ZSTD_MAGIC: [u8; 4] = [0x28, 0xB5, 0x2F, 0xFD];

/// rosbag2's compression of a bag, from its metadata.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    /// None.
    None,
    /// Whole files.
    File,
    /// Each message.
    Message,
}

/// The compression `mode` and `format` of `metadata.yaml` (either may be absent or empty),
/// refused with a reason naming `path` when it is not one this reader takes.
pub(super) fn mode(path: &Path, mode: Option<&str>, format: Option<&str>) -> Result<Mode, RecordingError> {
    let refuse = |reason: String| RecordingError::NotARecording { path: path.to_owned(), reason };
    let mode = match mode.map(str::to_ascii_uppercase).as_deref() {
        None | Some("" | "NONE") => return Ok(Mode::None),
        Some("FILE") => Mode::File,
        Some("MESSAGE") => Mode::Message,
        Some(_) => {
            return Err(refuse(format!(
                "rosbag2 compression mode `{}` is not read (FILE and MESSAGE are)",
                mode.unwrap_or_default()
            )));
        }
    };
    match format {
        Some(f) if f.eq_ignore_ascii_case("zstd") => Ok(mode),
        Some(f) => Err(refuse(format!("rosbag2 compression format `{f}` is not read (zstd is)"))),
        None => Err(refuse("rosbag2 compression without a compression_format".into())),
    }
}

/// Whether the file at `path` starts with a zstd frame (a `.db3.zstd`).
pub(super) fn is_zstd(path: &Path) -> Result<bool, RecordingError> {
    let mut magic = [0u8; 4];
    let mut file = crate::recording::files::open_regular(path)?;
    let mut n = 0;
    while n < magic.len() {
        match file.read(&mut magic[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) => return Err(RecordingError::io(path, e)),
        }
    }
    Ok(n == magic.len() && magic == ZSTD_MAGIC)
}

/// Decompresses the zstd file at `path` to a temporary file, at most `limit` bytes: the copy
/// (removed when dropped) and its size in bytes.
pub(super) fn decompress_file(path: &Path, limit: u64) -> Result<(TempPath, u64), RecordingError> {
    let corrupt = |reason: String| RecordingError::Corrupt { path: path.to_owned(), reason };
    let input = crate::recording::files::open_regular(path)?;
    let mut decoder = zstd::stream::read::Decoder::new(input).map_err(|e| RecordingError::io(path, e))?;
    let (mut out, temp) = tempfile::Builder::new()
        .prefix("robot-vitals-")
        .suffix(".db3")
        .tempfile()
        .map_err(|e| RecordingError::io(&std::env::temp_dir(), e))?
        .into_parts();
    let mut buf = vec![0u8; 1 << 16];
    let mut total = 0u64;
    loop {
        let n = match decoder.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(corrupt(format!("decompressing (zstd) after {total} bytes: {e}"))),
        };
        total += n as u64;
        if total > limit {
            return Err(corrupt(format!(
                "decompresses (zstd) to more than the {} MiB left of the recording's {} MiB share of the \
                 temporary directory; refused",
                limit >> 20,
                crate::recording::budget::MAX_TEMP_BYTES >> 20
            )));
        }
        out.write_all(&buf[..n]).map_err(|e| RecordingError::io(&temp, e))?;
    }
    out.flush().map_err(|e| RecordingError::io(&temp, e))?;
    Ok((temp, total))
}

/// Why one message of a bag with compressed messages could not be decompressed: the message
/// is skipped, and the first such reason is in the read's warning.
#[derive(Debug, thiserror::Error)]
pub(super) enum MessageDecompressError {
    /// The payload does not start with zstd's magic number.
    #[error("not a zstd frame, in a bag whose messages are compressed")]
    NotZstd,
    /// The frame decompresses to more than [`MAX_RECORD_BYTES`].
    #[error("decompresses to more than {} MiB", MAX_RECORD_BYTES >> 20)]
    TooLarge,
    /// zstd refused the frame.
    #[error("zstd: {0}")]
    Zstd(std::io::Error),
}

/// Decompresses one message's zstd frame, at most [`MAX_RECORD_BYTES`].
pub(super) fn decompress_message(data: &[u8]) -> Result<Vec<u8>, MessageDecompressError> {
    if !data.starts_with(&ZSTD_MAGIC) {
        return Err(MessageDecompressError::NotZstd);
    }
    match decompress(Codec::Zstd, data, MAX_RECORD_BYTES as u64) {
        (out, _) if out.len() > MAX_RECORD_BYTES => Err(MessageDecompressError::TooLarge),
        (out, None) => Ok(out),
        (_, Some(e)) => Err(MessageDecompressError::Zstd(e)),
    }
}
