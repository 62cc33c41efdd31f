//! Writing ROS data: the analysis as ROS messages ([`diagnostics`]) and as an MCAP file of ROS 2
//! topics ([`mcap`], `analyze --out x.mcap`), on an MCAP writer ([`writer`]) with the `ros2msg`
//! schemas of the types this tool writes ([`schema`]) and their RIHS01 type hashes
//! ([`type_hash`]); `--with-input` keeps the recording's own channel metadata
//! ([`source_metadata`]). The simulator writes its recordings through the writer.

pub mod diagnostics;
pub mod mcap;
pub mod schema;
pub mod source_metadata;
pub mod type_hash;
pub mod writer;
