//! Reads whose size comes from the file, bounded before anything is allocated: reading at an
//! offset, and decompressing a chunk no further than the size it claims.
//!
//! Both container readers ([`super::bag`] and [`super::mcap`]) take every length from the file
//! they read, so both need the same two guards: a buffer is sized only by a length already
//! checked against the file (and [`MAX_RECORD_BYTES`]), and a decompressor's output grows with
//! what really comes out, never past what the chunk claims.

use std::fs::File;
use std::io::{self, Read};

use super::MAX_RECORD_BYTES;

/// Fills `buf` from `file` at `offset`, without moving a shared cursor (the chunks of one file
/// are read in parallel).
pub(crate) fn read_at(file: &File, offset: u64, buf: &mut [u8]) -> io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileExt;
        file.read_exact_at(buf, offset)
    }
    #[cfg(windows)]
    {
        use std::os::windows::fs::FileExt;
        let mut done = 0;
        while done < buf.len() {
            let n = file.seek_read(&mut buf[done..], offset + done as u64)?;
            if n == 0 {
                return Err(io::ErrorKind::UnexpectedEof.into());
            }
            done += n;
        }
        Ok(())
    }
}

/// The compressions the readers meet: bz2 and lz4 in bags, zstd and lz4 in MCAP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Codec {
    /// bzip2 (ROS 1 bags).
    Bz2,
    /// LZ4 frames (both).
    Lz4,
    /// Zstandard (MCAP).
    Zstd,
}

impl Codec {
    /// The name as the formats write it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Bz2 => "bz2",
            Self::Lz4 => "lz4",
            Self::Zstd => "zstd",
        }
    }
}

/// Decompresses `data` as `codec`, to at most `claimed + 1` bytes: one more than the chunk
/// claims, so that a chunk holding more than it says is seen to. Gives what came out, and the
/// error that stopped it if one did (what came out before an error is kept: that is the readable
/// prefix of a chunk cut short).
///
/// The buffer starts at what the chunk claims but no more than a few times the compressed bytes
/// at hand, so a corrupt size never sizes it; past that it grows only as data comes. `claimed`
/// above [`MAX_RECORD_BYTES`] is the caller's to refuse first.
pub(crate) fn decompress(codec: Codec, data: &[u8], claimed: u64) -> (Vec<u8>, Option<io::Error>) {
    debug_assert!(claimed <= MAX_RECORD_BYTES as u64);
    let mut out = Vec::with_capacity(claimed.min(data.len() as u64 * 8 + 4096) as usize);
    let limit = claimed.saturating_add(1) as usize;
    let result = match codec {
        Codec::Bz2 => read_up_to(bzip2::read::BzDecoder::new(data), &mut out, limit),
        Codec::Lz4 => lz4::Decoder::new(data).and_then(|d| read_up_to(d, &mut out, limit)),
        Codec::Zstd => zstd::stream::read::Decoder::new(data).and_then(|d| read_up_to(d, &mut out, limit)),
    };
    (out, result.err())
}

/// Reads `r` to its end into `out`, at most `limit` bytes. The buffer doubles as data comes but
/// never past `limit`: `read_to_end` reserves past a full buffer before it knows the data has
/// ended, so a chunk of 256 MiB ended in a buffer of 512 MiB.
fn read_up_to(mut r: impl Read, out: &mut Vec<u8>, limit: usize) -> io::Result<()> {
    // Read through a small buffer rather than into zeroed spare capacity: the zeroing would be a
    // second pass over the output.
    let mut buf = vec![0u8; 64 * 1024];
    while out.len() < limit {
        let want = buf.len().min(limit - out.len());
        match r.read(&mut buf[..want]) {
            Ok(0) => break,
            Ok(n) => {
                if out.capacity() - out.len() < n {
                    let grow = out.capacity().max(64 * 1024).min(limit - out.len()).max(n);
                    out.reserve_exact(grow);
                }
                out.extend_from_slice(&buf[..n]);
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}
