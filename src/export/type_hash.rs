//! RIHS01 type hashes (REP-2011) of the types this tool writes and reads, computed from their
//! definitions in [`super::schema`] as `rosidl_generator_type_description` computes them when a
//! message package is built: the SHA-256 of the type description as JSON.
//!
//! Why here. ROS 2 since Iron names a type by its hash as well as its name: `rmw_zenoh` puts it
//! in every topic's key and graph token (a subscription on the wrong hash matches nothing), and
//! rosbag2 records it as each channel's `topic_type_hash`. Hard-coding the hashes would leave
//! them unchecked against the definitions this tool encodes; computing them ties the two, and
//! the tests check the results against the values the ROS packages publish.
//!
//! The description hashed: `{"type_description": T, "referenced_type_descriptions": [R…]}`,
//! where each is `{"type_name": "pkg/msg/Name", "fields": [{"name", "type": {"type_id",
//! "capacity", "string_capacity", "nested_type_name"}}…]}` in field order, the referenced types
//! (every type reached through the fields, once) sorted by name; serialised as Python's
//! `json.dumps` with `", "` and `": "` separators, no indent, keys in that order. Default values
//! and constants are not part of it.

use sha2::{Digest, Sha256};

use super::schema;

/// `type_id` of a field's element type (rosidl's `FieldType.msg`); an array adds 48, a bounded
/// sequence 96, an unbounded sequence 144.
fn primitive_type_id(ros2msg_type: &str) -> Option<u8> {
    Some(match ros2msg_type {
        "int8" => 2,
        // rosidl maps `char` to uint8 and `byte` to octet.
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

const NESTED_TYPE_ID: u8 = 1;
const ARRAY_OFFSET: u8 = 48;
const UNBOUNDED_SEQUENCE_OFFSET: u8 = 144;

/// One field of a type description.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Field {
    name: String,
    type_id: u8,
    capacity: u64,
    /// `pkg/msg/Name` for a nested type, empty otherwise.
    nested: String,
}

/// `std_msgs/Header` (a definition's spelling) as a type description names it:
/// `std_msgs/msg/Header`.
fn full_name(short: &str) -> String {
    match short.split_once('/') {
        Some((package, name)) if !name.contains('/') => format!("{package}/msg/{name}"),
        _ => short.to_owned(),
    }
}

/// The fields of a `ros2msg` definition, constants skipped; `None` when a line is not one this
/// reader knows (a bounded string or sequence: no type here has one).
fn fields(definition: &str) -> Option<Vec<Field>> {
    let mut out = Vec::new();
    for line in definition.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        let (Some(ty), Some(name)) = (words.next(), words.next()) else { continue };
        // `byte OK=0`: a constant, not a field.
        if name.contains('=') {
            continue;
        }
        let (base, offset, capacity) = match ty.split_once('[') {
            None => (ty, 0, 0),
            Some((base, "]")) => (base, UNBOUNDED_SEQUENCE_OFFSET, 0),
            Some((base, size)) => (base, ARRAY_OFFSET, size.strip_suffix(']')?.parse().ok()?),
        };
        let (id, nested) = match primitive_type_id(base) {
            Some(id) => (id, String::new()),
            None if base.contains('/') => (NESTED_TYPE_ID, full_name(base)),
            None => return None,
        };
        out.push(Field { name: name.to_owned(), type_id: id + offset, capacity, nested });
    }
    Some(out)
}

/// A JSON string of an identifier or type name (ASCII letters, digits, `_` and `/`: nothing
/// to escape; anything else is refused so that the text is exactly Python's).
fn json_string(s: &str) -> Option<String> {
    s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'/').then(|| format!("\"{s}\""))
}

fn individual_description(type_name: &str, fields: &[Field]) -> Option<String> {
    let fields: Option<Vec<String>> = fields
        .iter()
        .map(|f| {
            let nested = if f.nested.is_empty() { "\"\"".to_owned() } else { json_string(&f.nested)? };
            Some(format!(
                "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": 0, \"nested_type_name\": {nested}}}}}",
                json_string(&f.name)?,
                f.type_id,
                f.capacity,
            ))
        })
        .collect();
    Some(format!("{{\"type_name\": {}, \"fields\": [{}]}}", json_string(type_name)?, fields?.join(", ")))
}

/// The type description of `ros2_name` (`nav_msgs/msg/Odometry`) as the JSON text rosidl hashes;
/// `None` for a type [`super::schema`] does not define (or one of its dependencies).
pub fn hashable_description(ros2_name: &str) -> Option<String> {
    let own =
        |name: &str| -> Option<Vec<Field>> { fields(schema::own_definition(&name.replace("/msg/", "/"))?) };
    let top = own(ros2_name)?;
    let mut referenced: std::collections::BTreeMap<String, Vec<Field>> = std::collections::BTreeMap::new();
    let mut queue: Vec<String> = top.iter().map(|f| f.nested.clone()).filter(|n| !n.is_empty()).collect();
    while let Some(name) = queue.pop() {
        if referenced.contains_key(&name) {
            continue;
        }
        let fields = own(&name)?;
        queue.extend(fields.iter().map(|f| f.nested.clone()).filter(|n| !n.is_empty()));
        referenced.insert(name, fields);
    }
    let referenced: Option<Vec<String>> =
        referenced.iter().map(|(name, fields)| individual_description(name, fields)).collect();
    Some(format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        individual_description(ros2_name, &top)?,
        referenced?.join(", ")
    ))
}

/// The RIHS01 hash of `ros2_name` (`std_msgs/msg/Float64`): `RIHS01_` and 64 hex digits;
/// `None` for a type [`super::schema`] does not define.
pub fn rihs01(ros2_name: &str) -> Option<String> {
    let digest = Sha256::digest(hashable_description(ros2_name)?.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    Some(format!("RIHS01_{hex}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hashes the ROS 2 Jazzy message packages publish (their generated
    /// `get_type_hash`, what `ros2 topic info -v` prints), copied from there: not computed here.
    const PUBLISHED: [(&str, &str); 9] = [
        ("std_msgs/msg/Bool", "RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9"),
        (
            "builtin_interfaces/msg/Time",
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
        ),
        ("std_msgs/msg/Float64", "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a"),
        (
            "diagnostic_msgs/msg/DiagnosticArray",
            "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
        ),
        ("nav_msgs/msg/Odometry", "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"),
        ("sensor_msgs/msg/Imu", "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b"),
        (
            "sensor_msgs/msg/LaserScan",
            "RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828",
        ),
        (
            "geometry_msgs/msg/PoseStamped",
            "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
        ),
        (
            "geometry_msgs/msg/PoseWithCovarianceStamped",
            "RIHS01_26432f9803e43727d3c8f668d1fdb3c630f548af631e2f4e31382371bfea3b6e",
        ),
    ];

    #[test]
    fn computed_hashes_equal_the_published_ones() {
        for (ty, published) in PUBLISHED {
            assert_eq!(rihs01(ty).as_deref(), Some(published), "{ty}");
        }
    }

    #[test]
    fn the_description_is_json_in_pythons_layout_without_defaults_or_constants() {
        assert_eq!(
            hashable_description("builtin_interfaces/msg/Time").as_deref(),
            Some(
                "{\"type_description\": {\"type_name\": \"builtin_interfaces/msg/Time\", \"fields\": [\
                 {\"name\": \"sec\", \"type\": {\"type_id\": 6, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}, \
                 {\"name\": \"nanosec\", \"type\": {\"type_id\": 7, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}]}, \
                 \"referenced_type_descriptions\": []}"
            )
        );
        let status = hashable_description("diagnostic_msgs/msg/DiagnosticArray").unwrap_or_default();
        // `byte OK=0` … are constants; `level` is a byte (octet, 16); `values` an unbounded
        // sequence of a nested type (1 + 144).
        assert!(!status.contains("\"OK\""), "{status}");
        assert!(status.contains("{\"name\": \"level\", \"type\": {\"type_id\": 16,"), "{status}");
        assert!(status.contains("{\"name\": \"values\", \"type\": {\"type_id\": 145, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"diagnostic_msgs/msg/KeyValue\"}}"));
        // Referenced types sorted by name, each once.
        let order: Vec<&str> =
            status.match_indices("{\"type_name\": \"").map(|(i, _)| &status[i + 15..i + 40]).collect();
        assert_eq!(order.len(), 5, "{order:?}");
        assert!(rihs01("std_msgs/msg/String").is_none());
    }
}
