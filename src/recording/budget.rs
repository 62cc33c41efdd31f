//! The read budget: every bound the readers keep against a hostile recording, in one place.
//!
//! Each length, count and offset in a recording comes from the file, so each is bounded before
//! it costs memory, time or disk:
//!
//! | what | bound | how |
//! | --- | --- | --- |
//! | a record, chunk or message, decompressed | [`MAX_RECORD_BYTES`] | checked before anything is allocated; decompression stops at the size claimed (`bounded`) |
//! | decompressed chunks held at once by one read | [`HELD_CHUNK_BYTES`], or a single chunk larger than that alone | MCAP chunks are read ahead of their delivery only as far as fits, however many cores there are; a bag's overlapping chunks are merged within it, and one that does not fit is skipped with a warning |
//! | a chunk decompressed | once per read, however often an index names it | MCAP chunk indexes and bag chunk infos are de-duplicated by offset, checked against the file's size, and an entry that overlaps another chunk is skipped |
//! | topics, MCAP channels, bag connections, `.db3` topics | [`MAX_TOPICS`] per recording | a recording that lists more is refused at open; below it, topics are found by hash map, never by a search per topic |
//! | `metadata.yaml` | [`MAX_METADATA_BYTES`] | read no further |
//! | decompressed copies of `.db3.zstd` files in `TMPDIR` | [`MAX_TEMP_BYTES`] per recording, each listed file once | the copy's name is removed as soon as SQLite has it open (see below) |
//! | ticks of the grid | [`crate::sampling::MAX_TICKS`] | the grid stops there with a warning |
//!
//! What a read holds is therefore about [`HELD_CHUNK_BYTES`] of decompressed chunks, plus the
//! compressed bytes of the chunks being decompressed, plus what the analysis keeps per tick. The
//! MCAP reader also keeps up to 64 MiB of chunk buffers for reuse (none over 16 MiB), which
//! a chunk in use may hold more capacity of than it needs.
//!
//! A `.db3.zstd` must be decompressed to a file, since SQLite reads pages at random. The copy
//! is named in `TMPDIR` only while it is written and opened; then its name is removed
//! (on Unix), so the disk it takes is given back when the recording is dropped, and a process
//! killed after that point (by any signal, SIGKILL included) leaves nothing behind. A process
//! killed while a copy is being decompressed leaves that one partial `robot-vitals-*.db3` in
//! `TMPDIR`. Elsewhere than Unix the copy keeps its name until the recording is dropped.

/// Largest record (or decompressed chunk, or message) a reader accepts, bytes. ROS recorders
/// write chunks of a few MiB; anything near this is a corrupt length, and refusing it bounds
/// allocation.
pub const MAX_RECORD_BYTES: usize = 256 * 1024 * 1024;

/// Decompressed chunk bytes one read holds at once, whatever the number of cores: the chunks
/// being delivered and those being decompressed beside them. A single chunk may be up to
/// [`MAX_RECORD_BYTES`], and is then read alone.
pub const HELD_CHUNK_BYTES: u64 = 256 * 1024 * 1024;

/// Most topics (MCAP channels, bag connections, `.db3` topics) a recording may list. Every MCAP
/// channel id fits (they are 16-bit); real recordings list hundreds.
pub const MAX_TOPICS: usize = 1 << 16;

/// Largest `metadata.yaml` read, bytes. rosbag2 writes a few KiB per hundred topics.
pub const MAX_METADATA_BYTES: u64 = 16 * 1024 * 1024;

/// Most bytes of decompressed `.db3.zstd` copies one recording may put in `TMPDIR`. Recorders
/// split bags far below this; a bag whose files decompress past it is refused rather than left
/// to fill the disk.
pub const MAX_TEMP_BYTES: u64 = 16 << 30;
