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
    let mut out = Vec::new();
    let error = stream_into(codec, data, claimed, &mut out);
    (out, error)
}

/// How many times its compressed bytes a chunk may claim and still be decompressed in one call
/// into a buffer of the size it claims ([`decompress_whole_into`]). ROS chunks come out at 2–10
/// times their compressed size; a chunk claiming more is decompressed as data comes instead, so
/// that a few compressed bytes claiming 256 MiB do not size a buffer.
const WHOLE_RATIO: u64 = 64;

/// Decompresses all of `data` as `codec` into `out` (cleared first, its capacity kept), where
/// the caller wants exactly `claimed` bytes or an error (the MCAP reader's indexed path, whose
/// read budget already counts `claimed`). Gives the error that stopped it, as [`decompress`] does,
/// with what came out before it in `out`.
///
/// zstd, the codec of nearly every MCAP file, is decompressed in one call into `out`'s spare
/// capacity when the claim is plausible for the compressed size (at most [`WHOLE_RATIO`] times
/// it, and within [`MAX_RECORD_BYTES`]): no copy through a small buffer, no streaming window,
/// and no fresh pages where `out` is a buffer used before (the copy through the small buffer alone
/// was 8 % of `analyze`'s cycles on one core, issue 25). Otherwise, for the other codecs, and for a chunk that fails so, this is [`decompress`]
/// into `out`.
pub(crate) fn decompress_whole_into(
    codec: Codec,
    data: &[u8],
    claimed: u64,
    out: &mut Vec<u8>,
) -> Option<io::Error> {
    debug_assert!(claimed <= MAX_RECORD_BYTES as u64);
    out.clear();
    let plausible = claimed <= (data.len() as u64).saturating_mul(WHOLE_RATIO).saturating_add(64 * 1024);
    if codec == Codec::Zstd && plausible && claimed <= MAX_RECORD_BYTES as u64 {
        // One more byte than claimed, so that a chunk holding more than it says is seen to (as
        // `decompress` does): it then fills the buffer past `claimed`, or fails for want of room.
        out.reserve_exact(claimed as usize + 1);
        let whole = ZSTD.with_borrow_mut(|dctx| {
            let dctx = match dctx {
                Some(d) => d,
                None => match zstd::bulk::Decompressor::new() {
                    Ok(d) => dctx.insert(d),
                    Err(e) => return Err(e),
                },
            };
            dctx.decompress_to_buffer(data, out)
        });
        if whole.is_ok() {
            return None;
        }
        // A damaged chunk (or one larger than it claims, which one call cannot say): streamed
        // again, so that it fails as it always did, with what came out before the damage.
        out.clear();
    }
    stream_into(codec, data, claimed, out)
}

/// [`decompress`] into `out`, which is empty: the buffer starts at what the chunk claims but no
/// more than a few times the compressed bytes, and grows as data comes, to `claimed + 1` at most.
fn stream_into(codec: Codec, data: &[u8], claimed: u64, out: &mut Vec<u8>) -> Option<io::Error> {
    out.reserve(claimed.min(data.len() as u64 * 8 + 4096) as usize);
    let limit = claimed.saturating_add(1) as usize;
    let result = match codec {
        Codec::Bz2 => read_up_to(bzip2::read::BzDecoder::new(data), out, limit),
        Codec::Lz4 => lz4::Decoder::new(data).and_then(|d| read_up_to(d, out, limit)),
        Codec::Zstd => zstd::stream::read::Decoder::new(data).and_then(|d| read_up_to(d, out, limit)),
    };
    result.err()
}

thread_local! {
    /// Each thread's zstd decompression context, made once: a context is a few hundred KiB of
    /// tables, and a read decompresses hundreds of chunks on each thread of the pool.
    static ZSTD: std::cell::RefCell<Option<zstd::bulk::Decompressor<'static>>> =
        const { std::cell::RefCell::new(None) };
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

#[cfg(test)]
mod tests {
    use super::*;

    fn zstd(data: &[u8]) -> Vec<u8> {
        zstd::bulk::compress(data, 3).unwrap()
    }

    /// Records of a plausible shape: compressible, not trivially.
    fn records(n: usize) -> Vec<u8> {
        (0..n).map(|i| ((i * 7919) % 251) as u8 ^ (i / 1000) as u8).collect()
    }

    #[test]
    fn whole_decompression_gives_what_streaming_gives_into_a_reused_buffer() {
        let mut out = Vec::new();
        for n in [0, 1, 4096, 100_000, 1 << 20] {
            let data = records(n);
            let compressed = zstd(&data);
            let error = decompress_whole_into(Codec::Zstd, &compressed, n as u64, &mut out);
            assert!(error.is_none(), "{n}: {error:?}");
            assert!(out == data, "{n} bytes");
            let (streamed, error) = decompress(Codec::Zstd, &compressed, n as u64);
            assert!(error.is_none() && streamed == out, "{n} bytes streamed");
        }
    }

    #[test]
    fn a_chunk_holding_more_than_it_claims_is_seen_to() {
        let data = records(50_000);
        let compressed = zstd(&data);
        for claimed in [49_999u64, 10_000, 0] {
            // A buffer from a larger chunk: its capacity must not hide the excess.
            let mut out = Vec::with_capacity(200_000);
            let error = decompress_whole_into(Codec::Zstd, &compressed, claimed, &mut out);
            assert!(
                error.is_some() || out.len() as u64 > claimed,
                "{claimed}: {} bytes, {error:?}",
                out.len()
            );
            // And as streaming sees it, whatever the buffer: one byte past the claim.
            let mut fresh = Vec::new();
            assert!(decompress_whole_into(Codec::Zstd, &compressed, claimed, &mut fresh).is_none());
            assert_eq!(fresh.len() as u64, claimed + 1, "{claimed}");
        }
    }

    #[test]
    fn an_implausible_claim_does_not_size_the_buffer() {
        // 16 MiB of zeros compress to a few hundred bytes: far past WHOLE_RATIO, so streamed,
        // and the buffer grows with the data rather than being sized by the claim up front.
        let data = vec![0u8; 16 << 20];
        let compressed = zstd(&data);
        assert!((compressed.len() as u64) * WHOLE_RATIO < data.len() as u64);
        let mut out = Vec::new();
        assert!(decompress_whole_into(Codec::Zstd, &compressed, data.len() as u64, &mut out).is_none());
        assert!(out == data);
        // A claim the data does not back: what comes out is what is there, and no more is held.
        let mut out = Vec::new();
        let small = zstd(&records(1000));
        let error = decompress_whole_into(Codec::Zstd, &small, 200 << 20, &mut out);
        assert!(error.is_none() && out.len() == 1000, "{error:?}, {} bytes", out.len());
        assert!(out.capacity() < 1 << 20, "{} bytes reserved for a claim of 200 MiB", out.capacity());
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        let mut out = Vec::new();
        for bytes in [&b""[..], b"\x28\xb5\x2f\xfd", b"not zstd at all", &[0xff; 64]] {
            let error = decompress_whole_into(Codec::Zstd, bytes, 1000, &mut out);
            assert!(error.is_some() || out.len() != 1000, "{bytes:?}");
        }
    }
}
