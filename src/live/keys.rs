//! How a ROS 2 topic is named on Zenoh: the key expressions of the two ways ROS 2 speaks it.
//!
//! - [`KeyFormat::RmwZenoh`], ROS 2's own Zenoh middleware (`rmw_zenoh_cpp`, tier 1 since
//!   Jazzy): `<domain>/<topic without its leading slash>/<type>/<type hash>`, the type in its
//!   DDS spelling (`nav_msgs::msg::dds_::Odometry_`) and the hash the RIHS01 hash of its
//!   definition. A topic is subscribed with a wildcard for the type and the hash
//!   (`0/odom/*/*`: exactly those two chunks after it, so `/odom/raw` is not taken for `/odom`),
//!   and the type a key names is checked against the inputs the topic fills.
//! - [`KeyFormat::Ros2Dds`], `zenoh-bridge-ros2dds` in front of a DDS system: the topic name
//!   alone, without its leading slash; the key names no type.
//!
//! Publishing under `rmw_zenoh` needs the type hash of what is published: the two types this
//! tool publishes carry their real RIHS01 hashes ([`type_hash`], computed from their
//! definitions as `rosidl` computes them), so that an `rmw_zenoh` subscriber of `/diagnostics`
//! (the diagnostic aggregator, `ros2 topic echo`) matches the key.

/// The two key formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum KeyFormat {
    /// `rmw_zenoh`: `<domain>/<topic>/<type>/<type hash>`.
    #[default]
    #[value(name = "rmw_zenoh")]
    RmwZenoh,
    /// `zenoh-bridge-ros2dds`: the topic name alone.
    #[value(name = "ros2dds")]
    Ros2Dds,
}

/// `std_msgs/msg/Float64`'s RIHS01 type hash as rosidl publishes it (Jazzy); what
/// [`type_hash`] computes (a test checks it).
pub const FLOAT64_HASH: &str = "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a";

/// `std_msgs/msg/Bool`'s RIHS01 type hash as rosidl publishes it (Jazzy).
pub const BOOL_HASH: &str = "RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9";

/// `diagnostic_msgs/msg/DiagnosticArray`'s RIHS01 type hash as rosidl publishes it (Jazzy).
pub const DIAGNOSTIC_ARRAY_HASH: &str =
    "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e";

/// The RIHS01 hash of a type this tool writes or reads, computed from its definition
/// ([`crate::export::type_hash`]); `None` for another.
pub fn type_hash(ros_type: &str) -> Option<String> {
    crate::export::type_hash::rihs01(ros_type)
}

/// A topic name as a key's chunks: without its leading (and any trailing) slash.
fn bare(topic: &str) -> &str {
    topic.trim_matches('/')
}

/// The key expression that subscribes to `topic` in `format` on ROS domain `domain`.
pub fn subscription(format: KeyFormat, domain: u32, topic: &str) -> String {
    match format {
        KeyFormat::RmwZenoh => format!("{domain}/{}/*/*", bare(topic)),
        KeyFormat::Ros2Dds => bare(topic).to_owned(),
    }
}

/// The key `topic` of ROS type `ros_type` (`std_msgs/msg/Float64`) is published on.
pub fn publication(format: KeyFormat, domain: u32, topic: &str, ros_type: &str) -> String {
    match format {
        KeyFormat::RmwZenoh => {
            let hash = type_hash(ros_type).unwrap_or_else(|| "TypeHashNotSupported".to_owned());
            format!("{domain}/{}/{}/{hash}", bare(topic), dds_type(ros_type))
        }
        KeyFormat::Ros2Dds => bare(topic).to_owned(),
    }
}

/// A received key, read: the topic (with a leading slash) and, under `rmw_zenoh`, the ROS type
/// name the key gives (`nav_msgs/msg/Odometry`), or the type chunk as it came when it is not a
/// DDS type name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Key {
    /// The topic, `/odom`.
    pub topic: String,
    /// The type the key names, in ROS spelling where it is a DDS type name.
    pub type_name: Option<String>,
}

/// Reads `key` as `format` puts a topic: `None` when it is not such a key (another domain, too
/// few chunks).
pub fn parse(format: KeyFormat, domain: u32, key: &str) -> Option<Key> {
    match format {
        KeyFormat::Ros2Dds => Some(Key { topic: format!("/{}", bare(key)), type_name: None }),
        KeyFormat::RmwZenoh => {
            let rest = key.strip_prefix(&format!("{domain}/"))?;
            let (rest, _hash) = rest.rsplit_once('/')?;
            let (topic, ty) = rest.rsplit_once('/')?;
            if topic.is_empty() {
                return None;
            }
            let type_name = ros_type(ty).unwrap_or_else(|| ty.to_owned());
            Some(Key { topic: format!("/{topic}"), type_name: Some(type_name) })
        }
    }
}

/// The DDS spelling of a ROS 2 type name: `nav_msgs/msg/Odometry` → `nav_msgs::msg::dds_::Odometry_`.
pub fn dds_type(ros_type: &str) -> String {
    match ros_type.rsplit_once('/') {
        Some((namespace, name)) => format!("{}::dds_::{name}_", namespace.replace('/', "::")),
        None => ros_type.to_owned(),
    }
}

/// The ROS 2 spelling of a DDS type name, `None` when it is not one.
pub fn ros_type(dds: &str) -> Option<String> {
    let (namespace, name) = dds.rsplit_once("::dds_::")?;
    let name = name.strip_suffix('_')?;
    if namespace.is_empty() || name.is_empty() {
        return None;
    }
    Some(format!("{}/{name}", namespace.replace("::", "/")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rmw_zenoh_keys_name_domain_topic_type_and_hash() {
        assert_eq!(subscription(KeyFormat::RmwZenoh, 0, "/odometry/filtered"), "0/odometry/filtered/*/*");
        assert_eq!(subscription(KeyFormat::Ros2Dds, 0, "/odometry/filtered"), "odometry/filtered");
        let key = "0/odometry/filtered/nav_msgs::msg::dds_::Odometry_/RIHS01_3cc97dc7";
        assert_eq!(
            parse(KeyFormat::RmwZenoh, 0, key),
            Some(Key { topic: "/odometry/filtered".into(), type_name: Some("nav_msgs/msg/Odometry".into()) })
        );
        assert_eq!(parse(KeyFormat::RmwZenoh, 1, key), None);
        assert_eq!(parse(KeyFormat::RmwZenoh, 0, "0/odom"), None);
        assert_eq!(
            publication(KeyFormat::RmwZenoh, 7, "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
            format!("7/diagnostics/diagnostic_msgs::msg::dds_::DiagnosticArray_/{DIAGNOSTIC_ARRAY_HASH}")
        );
        assert_eq!(
            publication(KeyFormat::Ros2Dds, 7, "/robot_vitals/health", "std_msgs/msg/Float64"),
            "robot_vitals/health"
        );
    }

    #[test]
    fn the_published_types_hash_to_rosidls_values() {
        assert_eq!(type_hash("std_msgs/msg/Float64").as_deref(), Some(FLOAT64_HASH));
        assert_eq!(type_hash("std_msgs/msg/Bool").as_deref(), Some(BOOL_HASH));
        assert_eq!(type_hash("diagnostic_msgs/msg/DiagnosticArray").as_deref(), Some(DIAGNOSTIC_ARRAY_HASH));
    }

    #[test]
    fn dds_and_ros_type_names_convert_both_ways() {
        for ros in ["nav_msgs/msg/Odometry", "sensor_msgs/msg/LaserScan", "std_msgs/msg/Float64"] {
            assert_eq!(ros_type(&dds_type(ros)).as_deref(), Some(ros));
        }
        assert_eq!(ros_type("Odometry"), None);
        assert_eq!(ros_type("nav_msgs::msg::dds_::Odometry"), None);
    }
}
