//! `analyze --out x.mcap --with-input`: the recording's own rosbag2 metadata of each topic (the
//! QoS its publishers offered, its type hash), so that a copied channel keeps them.
//!
//! Where rosbag2 keeps them: in an MCAP file, each channel's metadata (`offered_qos_profiles`,
//! `topic_type_hash`), read here from the file's summary only (its footer names where that
//! starts; bounded by [`MAX_SUMMARY_BYTES`]); in a `.db3` file, the `topics` table's columns of
//! those names; in a rosbag2 directory, `metadata.yaml` (each topic's `offered_qos_profiles`
//! and `type_description_hash`). Whatever cannot be read is simply not known: the copy gets the
//! defaults, and nothing here stops the export.
//!
//! The QoS is rewritten in the layout this tool's files declare (rosbag2 metadata version 9,
//! [`super::writer::ROS_DISTRO`]): older bags write the policies as numbers, which a Jazzy reader
//! no longer takes ([`normalise_qos`]).

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::recording::{Format, RecordingInfo};

/// The largest summary section read, bytes: far above any real recording's channel list.
pub const MAX_SUMMARY_BYTES: u64 = 64 * 1024 * 1024;

/// One topic as a storage writes it: name, `offered_qos_profiles` as it is, type hash.
type Raw = (String, Option<String>, Option<String>);

/// What the recording says of one topic.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TopicMetadata {
    /// `offered_qos_profiles`, in version 9's layout ([`normalise_qos`]).
    pub offered_qos_profiles: Option<String>,
    /// The RIHS01 type hash, when recorded (not empty).
    pub type_hash: Option<String>,
}

/// The metadata of each topic of the recording `info`, by topic name as recorded.
pub fn read(info: &RecordingInfo) -> HashMap<String, TopicMetadata> {
    let raw: Vec<Raw> = match info.format {
        Format::Mcap => mcap_channels(&info.path).unwrap_or_default(),
        Format::Db3 => db3_topics(&info.path).unwrap_or_default(),
        Format::Rosbag2 | Format::Rosbag2Sqlite => metadata_yaml(&info.path).unwrap_or_default(),
        Format::Bag => Vec::new(),
    };
    raw.into_iter()
        .map(|(topic, qos, hash)| {
            let metadata = TopicMetadata {
                offered_qos_profiles: qos.as_deref().and_then(normalise_qos),
                type_hash: hash.filter(|h| h.starts_with("RIHS01_")),
            };
            (topic, metadata)
        })
        .collect()
}

/// A little-endian reader over a record body that fails (`None`) instead of running past it.
struct Cursor<'a>(&'a [u8]);

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if n > self.0.len() {
            return None;
        }
        let (head, tail) = self.0.split_at(n);
        self.0 = tail;
        Some(head)
    }

    fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.take(2)?.try_into().ok()?))
    }

    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }

    fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).ok()
    }
}

/// An MCAP Channel record's topic and metadata.
fn channel_record(body: &[u8]) -> Option<(String, BTreeMap<String, String>)> {
    let mut c = Cursor(body);
    let _id = c.u16()?;
    let _schema = c.u16()?;
    let topic = c.string()?;
    let _encoding = c.string()?;
    let map_len = c.u32()? as usize;
    let mut map = Cursor(c.take(map_len)?);
    let mut metadata = BTreeMap::new();
    while !map.0.is_empty() {
        let key = map.string()?;
        let value = map.string()?;
        metadata.insert(key, value);
    }
    Some((topic, metadata))
}

fn mcap_channels(path: &Path) -> Option<Vec<Raw>> {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    // The footer record (opcode, length, summary start, summary offset start, CRC) and the magic.
    const FOOTER_AND_MAGIC: u64 = 1 + 8 + 20 + 8;
    const FOOTER: u8 = 0x02;
    const CHANNEL: u8 = 0x04;
    let mut file = File::open(path).ok()?;
    let size = file.metadata().ok()?.len();
    let footer_pos = size.checked_sub(FOOTER_AND_MAGIC)?;
    let mut footer = [0u8; FOOTER_AND_MAGIC as usize];
    file.seek(SeekFrom::Start(footer_pos)).ok()?;
    file.read_exact(&mut footer).ok()?;
    if footer[0] != FOOTER || &footer[29..] != MAGIC {
        return None;
    }
    let start = u64::from_le_bytes(footer[9..17].try_into().ok()?);
    let len =
        footer_pos.checked_sub(start).filter(|l| *l <= MAX_SUMMARY_BYTES && start >= MAGIC.len() as u64)?;
    let mut section = vec![0u8; usize::try_from(len).ok()?];
    file.seek(SeekFrom::Start(start)).ok()?;
    file.read_exact(&mut section).ok()?;
    let mut out = Vec::new();
    let mut rest = Cursor(&section);
    while !rest.0.is_empty() {
        let opcode = rest.take(1)?[0];
        let body_len = usize::try_from(u64::from_le_bytes(rest.take(8)?.try_into().ok()?)).ok()?;
        let body = rest.take(body_len)?;
        if opcode == CHANNEL
            && let Some((topic, metadata)) = channel_record(body)
        {
            out.push((
                topic,
                metadata.get("offered_qos_profiles").cloned(),
                metadata.get("topic_type_hash").cloned(),
            ));
        }
    }
    Some(out)
}

fn db3_topics(path: &Path) -> Option<Vec<Raw>> {
    let flags = rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY | rusqlite::OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let db = rusqlite::Connection::open_with_flags(path, flags).ok()?;
    // `type_description_hash` is Iron's and later; `offered_qos_profiles` Foxy's and later.
    let with_hash = db.prepare("SELECT name, offered_qos_profiles, type_description_hash FROM topics");
    let mut statement = match with_hash {
        Ok(s) => s,
        Err(_) => db.prepare("SELECT name, offered_qos_profiles, NULL FROM topics").ok()?,
    };
    let rows = statement
        .query_map([], |r| {
            Ok((r.get::<_, String>(0)?, r.get::<_, Option<String>>(1)?, r.get::<_, Option<String>>(2)?))
        })
        .ok()?;
    Some(rows.filter_map(Result::ok).collect())
}

fn metadata_yaml(dir: &Path) -> Option<Vec<Raw>> {
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).ok()?;
    let yaml: serde_yaml::Value = serde_yaml::from_str(&text).ok()?;
    let topics = yaml["rosbag2_bagfile_information"]["topics_with_message_count"].as_sequence()?;
    Some(
        topics
            .iter()
            .filter_map(|t| {
                let m = &t["topic_metadata"];
                let name = m["name"].as_str()?.to_owned();
                // A string before version 9, a YAML list from version 9 on.
                let qos = match &m["offered_qos_profiles"] {
                    serde_yaml::Value::String(s) => Some(s.clone()),
                    v @ serde_yaml::Value::Sequence(_) => serde_yaml::to_string(v).ok(),
                    _ => None,
                };
                Some((name, qos, m["type_description_hash"].as_str().map(str::to_owned)))
            })
            .collect(),
    )
}

/// A policy as rosbag2 writes it from version 9 on, from either layout: the `rmw` name, or the
/// enum's number (versions before 9).
fn policy(value: &serde_yaml::Value, names: &[&str]) -> Option<String> {
    match value {
        serde_yaml::Value::String(s) if names.contains(&s.as_str()) || s == "unknown" => Some(s.clone()),
        serde_yaml::Value::Number(n) => {
            let i = usize::try_from(n.as_u64()?).ok()?;
            Some(names.get(i).map_or("unknown", |s| s).to_owned())
        }
        _ => None,
    }
}

fn duration(value: &serde_yaml::Value) -> Option<(u64, u64)> {
    Some((value["sec"].as_u64()?, value["nsec"].as_u64()?))
}

/// A recording's `offered_qos_profiles` (either layout) in rosbag2's version 9 layout, as
/// [`super::writer::DEFAULT_OFFERED_QOS`] lays one profile out; `None` when it is not a list
/// of profiles (an empty string: nothing recorded).
pub fn normalise_qos(text: &str) -> Option<String> {
    let profiles: Vec<serde_yaml::Value> = serde_yaml::from_str(text).ok()?;
    if profiles.is_empty() {
        return None;
    }
    // The enums' numbers, in order (`rmw/types.h`); a gap is a retired value.
    const HISTORY: &[&str] = &["system_default", "keep_last", "keep_all"];
    const RELIABILITY: &[&str] = &["system_default", "reliable", "best_effort", "unknown", "best_available"];
    const DURABILITY: &[&str] =
        &["system_default", "transient_local", "volatile", "unknown", "best_available"];
    const LIVELINESS: &[&str] =
        &["system_default", "automatic", "unknown", "manual_by_topic", "unknown", "best_available"];
    let mut out = Vec::new();
    for p in &profiles {
        let time = |key: &str| -> Option<String> {
            let (sec, nsec) = duration(&p[key])?;
            Some(format!("  {key}:\n    sec: {sec}\n    nsec: {nsec}"))
        };
        out.push(format!(
            "- history: {}\n  depth: {}\n  reliability: {}\n  durability: {}\n{}\n{}\n  liveliness: {}\n{}\n  avoid_ros_namespace_conventions: {}",
            policy(&p["history"], HISTORY)?,
            p["depth"].as_u64()?,
            policy(&p["reliability"], RELIABILITY)?,
            policy(&p["durability"], DURABILITY)?,
            time("deadline")?,
            time("lifespan")?,
            policy(&p["liveliness"], LIVELINESS)?,
            time("liveliness_lease_duration")?,
            p["avoid_ros_namespace_conventions"].as_bool().unwrap_or(false),
        ));
    }
    Some(out.join("\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Humble bag's profile (metadata version 8: policies as numbers) and the same as Jazzy
    /// writes it.
    const HUMBLE: &str = "- history: 3\n  depth: 0\n  reliability: 2\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n";

    #[test]
    fn numbered_policies_become_jazzys_names_and_jazzys_stay() {
        let normalised = normalise_qos(HUMBLE).unwrap_or_default();
        assert!(
            normalised.starts_with(
                "- history: unknown\n  depth: 0\n  reliability: best_effort\n  durability: volatile\n"
            ),
            "{normalised}"
        );
        assert!(normalised.contains("\n  liveliness: automatic\n"), "{normalised}");
        assert_eq!(
            normalise_qos(crate::export::writer::DEFAULT_OFFERED_QOS).as_deref(),
            Some(crate::export::writer::DEFAULT_OFFERED_QOS)
        );
        assert_eq!(normalise_qos(""), None);
        assert_eq!(normalise_qos("not: a list"), None);
    }

    #[test]
    fn a_channel_record_is_read_within_its_bounds() {
        let string = |s: &str| [(s.len() as u32).to_le_bytes().as_slice(), s.as_bytes()].concat();
        let map = [string("topic_type_hash"), string("RIHS01_x")].concat();
        let body = [
            &1u16.to_le_bytes()[..],
            &2u16.to_le_bytes(),
            &string("/odom"),
            &string("cdr"),
            &(map.len() as u32).to_le_bytes(),
            &map,
        ]
        .concat();
        let (topic, metadata) = channel_record(&body).expect("a channel");
        assert_eq!(topic, "/odom");
        assert_eq!(metadata.get("topic_type_hash").map(String::as_str), Some("RIHS01_x"));
        // Cut anywhere, it is refused rather than read past its end.
        for n in 0..body.len() {
            assert!(channel_record(&body[..n]).is_none(), "cut at {n}");
        }
    }
}
