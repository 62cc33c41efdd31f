//! The monitor in the ROS 2 graph, as `rmw_zenoh` puts a node there: one liveliness token for
//! the node and one for each of its publishers and subscriptions, held for the whole session,
//! and a GID for each entity, the hash of its token.
//!
//! Why. `rmw_zenoh` keeps no graph of its own: every context builds one from the liveliness
//! tokens under `@ros2_lv/<domain>/`. Without them `ros2 topic echo /diagnostics` cannot find
//! the type, `ros2 topic list`, `ros2 bag record -a`, foxglove_bridge and PlotJuggler never see
//! the monitor's topics, and `ros2 topic info` shows the robot's topics with no subscriber.
//!
//! The formats, as `rmw_zenoh_cpp` 0.2.4 and later (Jazzy) write them (`liveliness_utils.cpp`,
//! `docs/design.md`):
//! - a node: `@ros2_lv/<domain>/<zid>/<nid>/<nid>/NN/<enclave>/<namespace>/<node>`;
//! - a publisher (`MP`) or subscription (`MS`):
//!   `@ros2_lv/<domain>/<zid>/<nid>/<eid>/MP/<enclave>/<namespace>/<node>/<topic>/<dds type>/<RIHS01 hash>/<qos>`;
//! - every name mangled, `/` → `%` (so the default enclave and namespace `/` are `%`, and
//!   `/diagnostics` is `%diagnostics`); `<zid>` the session's id as Zenoh prints it; `<nid>`
//!   and `<eid>` numbers unique within the session;
//! - `<qos>` compact ([`Qos::keyexpr`]): each field left empty where it equals `rmw_zenoh`'s
//!   default (reliable, volatile, keep-last 42, infinite deadline and lifespan, automatic
//!   liveliness with an infinite lease);
//! - an entity's GID: the XXH3-128 of its token, its low 64 bits then its high 64 bits, each
//!   little-endian ([`gid`]); it goes in every sample's attachment, so that a subscriber tells
//!   publishers apart and counts a gap in one publisher's sequence as a lost message.
//!
//! This module only makes the strings ([`Entities`]) and holds the tokens ([`Graph`]); what the
//! monitor publishes and subscribes is the caller's.

use zenoh::Wait as _;

use super::LiveError;

/// The prefix of every graph token: a hermetic Zenoh namespace that `*` and `**` never match.
pub const ADMIN_SPACE: &str = "@ros2_lv";

/// The node name when none is given.
pub const DEFAULT_NODE_NAME: &str = "robot_vitals";

/// `rmw_zenoh`'s default history depth: a depth equal to it is left out of the QoS string.
pub const RMW_ZENOH_DEFAULT_DEPTH: u32 = 42;

/// `rmw_qos_reliability_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    /// `RMW_QOS_POLICY_RELIABILITY_RELIABLE` (1), `rmw_zenoh`'s default.
    Reliable = 1,
    /// `RMW_QOS_POLICY_RELIABILITY_BEST_EFFORT` (2).
    BestEffort = 2,
}

/// `rmw_qos_durability_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// `RMW_QOS_POLICY_DURABILITY_TRANSIENT_LOCAL` (1).
    TransientLocal = 1,
    /// `RMW_QOS_POLICY_DURABILITY_VOLATILE` (2), `rmw_zenoh`'s default.
    Volatile = 2,
}

/// The QoS of one of the monitor's entities: keep-last history, infinite deadline and lifespan,
/// automatic liveliness (the only kinds it uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// Keep-last depth, messages.
    pub depth: u32,
}

impl Qos {
    /// `rmw_zenoh`'s compact form: `<reliability>:<durability>:<history>,<depth>:<deadline s>,
    /// <deadline ns>:<lifespan s>,<lifespan ns>:<liveliness>,<lease s>,<lease ns>`, each value
    /// the policy's enum number, left empty where it is `rmw_zenoh`'s default. Depth 1,
    /// reliable, volatile: `::,1:,:,:,,`.
    pub fn keyexpr(&self) -> String {
        let reliability = match self.reliability {
            Reliability::Reliable => String::new(),
            r => (r as u8).to_string(),
        };
        let durability = match self.durability {
            Durability::Volatile => String::new(),
            d => (d as u8).to_string(),
        };
        let depth = match self.depth {
            RMW_ZENOH_DEFAULT_DEPTH => String::new(),
            d => d.to_string(),
        };
        // Keep-last history, infinite deadline and lifespan and automatic liveliness are
        // `rmw_zenoh`'s defaults: empty.
        format!("{reliability}:{durability}:,{depth}:,:,:,,")
    }
}

/// The QoS of the monitor's `/diagnostics` publisher: as `diagnostic_updater` offers it
/// (reliable, volatile, depth 1), so that the aggregator and `ros2 topic echo` match it.
pub const DIAGNOSTICS_QOS: Qos =
    Qos { reliability: Reliability::Reliable, durability: Durability::Volatile, depth: 1 };

/// The QoS of the health's publisher: rclcpp's usual `QoS(10)`.
pub const HEALTH_QOS: Qos =
    Qos { reliability: Reliability::Reliable, durability: Durability::Volatile, depth: 10 };

/// The QoS of the monitor's subscriptions: best effort, which matches a reliable publisher and
/// a best-effort one alike (sensor drivers offer best effort), so that no QoS is incompatible.
pub const SUBSCRIPTION_QOS: Qos =
    Qos { reliability: Reliability::BestEffort, durability: Durability::Volatile, depth: 10 };

/// A name `/` → `%`, as every part of a token is written.
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// Why a node name or namespace was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NameError {
    /// Not a ROS node name.
    #[error("`{0}` is not a ROS node name: letters, digits and `_`, not starting with a digit")]
    NodeName(String),
    /// Not a ROS namespace.
    #[error("`{0}` is not a ROS namespace: `/`, or `/`-separated names of letters, digits and `_`")]
    Namespace(String),
}

fn is_ros_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Checks a node name (`robot_vitals`), for the command line.
pub fn node_name(s: &str) -> Result<String, NameError> {
    if is_ros_name(s) { Ok(s.to_owned()) } else { Err(NameError::NodeName(s.to_owned())) }
}

/// Checks a namespace: `/` or `/a/b`; a missing leading slash is added, as `ros2 run
/// --ros-args -r __ns:=` takes one.
pub fn namespace(s: &str) -> Result<String, NameError> {
    let full = if s.starts_with('/') { s.to_owned() } else { format!("/{s}") };
    let ok = full == "/" || full[1..].split('/').all(is_ros_name);
    if ok { Ok(full) } else { Err(NameError::Namespace(s.to_owned())) }
}

/// The monitor's node in the graph.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Node {
    /// The node's name (`robot_vitals`).
    pub name: String,
    /// Its namespace (`/`).
    pub namespace: String,
    /// Its SROS enclave (`/`, none).
    pub enclave: String,
}

impl Default for Node {
    fn default() -> Self {
        Self { name: DEFAULT_NODE_NAME.to_owned(), namespace: "/".to_owned(), enclave: "/".to_owned() }
    }
}

/// A publisher or subscription of the node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// The topic, absolute (`/diagnostics`).
    pub topic: String,
    /// Its ROS type (`diagnostic_msgs/msg/DiagnosticArray`).
    pub ros_type: String,
    /// Its RIHS01 hash.
    pub type_hash: String,
    /// Its QoS.
    pub qos: Qos,
}

/// The XXH3-128 of a token as `rmw_zenoh` makes a GID of it: the low 64 bits then the high 64
/// bits, each little-endian (`memcpy` of the hash's halves on the little-endian machines ROS
/// runs on).
pub fn gid(token: &str) -> [u8; 16] {
    // xxhash-rust's `xxh3`: the stable XXH3 (0.8) that rmw_zenoh hashes with. (twox-hash 1.6,
    // which zenoh's lz4_flex builds anyway, implements a pre-0.8 draft of XXH3 whose values
    // differ, 0 for an empty input among them; turning this feature on rebuilds the Rerun
    // crates that use xxhash-rust once.)
    let hash = xxhash_rust::xxh3::xxh3_128(token.as_bytes());
    let mut out = [0u8; 16];
    out[..8].copy_from_slice(&(hash as u64).to_le_bytes());
    out[8..].copy_from_slice(&((hash >> 64) as u64).to_le_bytes());
    out
}

/// The tokens of a node with its publishers and subscriptions, on one session: the node's id
/// is 0 and its entities are numbered from 1, publishers first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entities {
    /// The node's token.
    pub node: String,
    /// Each publisher's token, in the order given.
    pub publishers: Vec<String>,
    /// Each subscription's token, in the order given.
    pub subscriptions: Vec<String>,
}

impl Entities {
    /// The tokens of `node` on domain `domain` in the session `zid` (as Zenoh prints it).
    pub fn new(
        domain: u32,
        zid: &str,
        node: &Node,
        publishers: &[Endpoint],
        subscriptions: &[Endpoint],
    ) -> Self {
        let nid = 0;
        let head = |id: usize, kind: &str| {
            format!(
                "{ADMIN_SPACE}/{domain}/{zid}/{nid}/{id}/{kind}/{}/{}/{}",
                mangle(&node.enclave),
                mangle(&node.namespace),
                mangle(&node.name)
            )
        };
        let endpoint = |id: usize, kind: &str, e: &Endpoint| {
            format!(
                "{}/{}/{}/{}/{}",
                head(id, kind),
                mangle(&format!("/{}", e.topic.trim_start_matches('/'))),
                mangle(&super::keys::dds_type(&e.ros_type)),
                mangle(&e.type_hash),
                e.qos.keyexpr()
            )
        };
        let publishers: Vec<String> =
            publishers.iter().enumerate().map(|(i, e)| endpoint(1 + i, "MP", e)).collect();
        let first_sub = 1 + publishers.len();
        let subscriptions =
            subscriptions.iter().enumerate().map(|(i, e)| endpoint(first_sub + i, "MS", e)).collect();
        Self { node: head(nid, "NN"), publishers, subscriptions }
    }

    /// Every token, node first.
    pub fn all(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.node.as_str())
            .chain(self.publishers.iter().map(String::as_str))
            .chain(self.subscriptions.iter().map(String::as_str))
    }
}

/// The tokens declared on a session: held until [`Graph::undeclare`] (or the session closes),
/// so that the monitor is in the graph exactly while it runs.
pub struct Graph {
    tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

impl Graph {
    /// Declares every token of `entities` on `session`.
    pub fn declare(session: &zenoh::Session, entities: &Entities) -> Result<Self, LiveError> {
        let mut tokens = Vec::new();
        for token in entities.all() {
            let declared = session.liveliness().declare_token(token.to_owned()).wait().map_err(|e| {
                LiveError::Zenoh { what: format!("declaring the graph token {token}"), reason: e.to_string() }
            })?;
            tokens.push(declared);
        }
        Ok(Self { tokens })
    }

    /// Takes the monitor out of the graph at once (the entities first, the node last, as
    /// `rmw_zenoh` destroys them), rather than when the session's lease runs out.
    pub fn undeclare(mut self) {
        while let Some(token) = self.tokens.pop() {
            // The session may be closing already: the token goes with it either way.
            let _ = token.undeclare().wait();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHATTER_HASH: &str = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";

    #[test]
    fn qos_strings_leave_rmw_zenohs_defaults_empty() {
        assert_eq!(DIAGNOSTICS_QOS.keyexpr(), "::,1:,:,:,,");
        assert_eq!(HEALTH_QOS.keyexpr(), "::,10:,:,:,,");
        assert_eq!(SUBSCRIPTION_QOS.keyexpr(), "2::,10:,:,:,,");
        let latched =
            Qos { reliability: Reliability::Reliable, durability: Durability::TransientLocal, depth: 42 };
        assert_eq!(latched.keyexpr(), ":1:,:,:,:,,");
    }

    /// The examples of `rmw_zenoh`'s `docs/design.md` (demo_nodes_cpp's talker and listener on
    /// domain 2), made by this module from their parts.
    #[test]
    fn tokens_equal_rmw_zenohs_documented_examples() {
        let listener = Node { name: "listener".into(), ..Node::default() };
        let entities = Entities::new(2, "aac3178e146ba6f1fc6e6a4085e77f21", &listener, &[], &[]);
        assert_eq!(entities.node, "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener");
        let chatter = |depth| Endpoint {
            topic: "/chatter".into(),
            ros_type: "std_msgs/msg/String".into(),
            type_hash: CHATTER_HASH.into(),
            qos: Qos { reliability: Reliability::Reliable, durability: Durability::Volatile, depth },
        };
        // The documented entities have id 10 (rclcpp's own come first); ours count from 1, so
        // the id is swapped in to compare the rest.
        let talker = Node { name: "talker".into(), ..Node::default() };
        let publisher = Entities::new(2, "8b20917502ee955ac4476e0266340d5c", &talker, &[chatter(7)], &[]);
        assert_eq!(
            publisher.publishers[0].replacen("/0/1/MP/", "/0/10/MP/", 1),
            format!(
                "@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/std_msgs::msg::dds_::String_/{CHATTER_HASH}/::,7:,:,:,,"
            )
        );
        let subscriber = Entities::new(2, "aac3178e146ba6f1fc6e6a4085e77f21", &listener, &[], &[chatter(10)]);
        assert_eq!(
            subscriber.subscriptions[0].replacen("/0/1/MS/", "/0/10/MS/", 1),
            format!(
                "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/std_msgs::msg::dds_::String_/{CHATTER_HASH}/::,10:,:,:,,"
            )
        );
    }

    /// What the port below reads back of an endpoint: topic, type, hash, the 6 QoS fields.
    type TopicInfo = (String, String, String, [String; 6]);

    /// A port of `rmw_zenoh`'s `Entity::make(keyexpr)` (`liveliness_utils.cpp`): what it checks
    /// before it takes a token into its graph, and what it reads back. `None` where it refuses.
    fn rmw_zenoh_parse(token: &str) -> Option<(String, Option<TopicInfo>)> {
        let parts: Vec<&str> = token.split('/').collect();
        // KEYEXPR_INDEX_MIN: every token has the parts up to the node name, none empty.
        if parts.len() < 9 || parts.iter().any(|p| p.is_empty()) || parts[0] != "@ros2_lv" {
            return None;
        }
        let kind = parts[5];
        if !["NN", "MP", "MS", "SS", "SC"].contains(&kind) || parts[1].parse::<usize>().is_err() {
            return None;
        }
        let node = parts[8].replace('%', "/");
        if kind == "NN" {
            return Some((node, None));
        }
        // KEYEXPR_INDEX_MAX: an endpoint has the topic, type, hash and QoS too.
        if parts.len() < 13 {
            return None;
        }
        // keyexpr_to_qos: 6 `:` fields; history, deadline, lifespan 2 `,` sub-fields, liveliness 3.
        let qos: Vec<&str> = parts[12].split(':').collect();
        let sub = |i: usize, n: usize| qos.get(i).is_some_and(|f| f.split(',').count() >= n);
        if qos.len() < 6 || !sub(2, 2) || !sub(3, 2) || !sub(4, 2) || !sub(5, 3) {
            return None;
        }
        let fields = [0, 1, 2, 3, 4, 5].map(|i| qos[i].to_owned());
        let topic =
            (parts[9].replace('%', "/"), parts[10].replace('%', "/"), parts[11].replace('%', "/"), fields);
        Some((node, Some(topic)))
    }

    #[test]
    fn rmw_zenohs_parser_takes_every_token_and_reads_back_what_went_in() {
        let node = Node { namespace: "/robot1".into(), ..Node::default() };
        let endpoint = |topic: &str, ros_type: &str, qos| Endpoint {
            topic: topic.into(),
            ros_type: ros_type.into(),
            type_hash: crate::live::keys::type_hash(ros_type).unwrap_or_default(),
            qos,
        };
        let publishers = [
            endpoint("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", DIAGNOSTICS_QOS),
            endpoint("/robot_vitals/health", "std_msgs/msg/Float64", HEALTH_QOS),
        ];
        let subscriptions = [endpoint("/front/scan", "sensor_msgs/msg/LaserScan", SUBSCRIPTION_QOS)];
        let e = Entities::new(0, "8b20917502ee955ac4476e0266340d5c", &node, &publishers, &subscriptions);
        assert_eq!(rmw_zenoh_parse(&e.node), Some(("robot_vitals".to_owned(), None)));
        for (token, want) in
            e.publishers.iter().chain(&e.subscriptions).zip(publishers.iter().chain(&subscriptions))
        {
            let (name, topic) = rmw_zenoh_parse(token).unwrap_or_else(|| panic!("refused: {token}"));
            assert_eq!(name, "robot_vitals");
            let (topic, ty, hash, qos) = topic.expect("an endpoint");
            assert_eq!(topic, want.topic);
            assert_eq!(ty, crate::live::keys::dds_type(&want.ros_type));
            assert_eq!(hash, want.type_hash);
            assert!(hash.starts_with("RIHS01_") && hash.len() == 71, "{hash}");
            // Reliability, durability, then history ",depth": the depth is the one field set.
            let reliability = if want.qos.reliability == Reliability::BestEffort { "2" } else { "" };
            assert_eq!((qos[0].as_str(), qos[1].as_str()), (reliability, ""), "{token}");
            assert_eq!(qos[2], format!(",{}", want.qos.depth));
        }
        // And it refuses what it should: an empty part, too few parts, a bad QoS.
        assert!(rmw_zenoh_parse("@ros2_lv/0/z/0/0/NN/%//n").is_none());
        assert!(rmw_zenoh_parse("@ros2_lv/0/z/0/1/MP/%/%/n/%t/T_/RIHS01_x").is_none());
        assert!(rmw_zenoh_parse("@ros2_lv/0/z/0/1/MP/%/%/n/%t/T_/RIHS01_x/::,1:,").is_none());
    }

    #[test]
    fn namespaces_and_node_names_are_checked_and_mangled() {
        assert_eq!(namespace("/"), Ok("/".into()));
        assert_eq!(namespace("robot1/arm"), Ok("/robot1/arm".into()));
        assert!(namespace("/robot 1").is_err() && namespace("//a").is_err() && namespace("/a/").is_err());
        assert!(node_name("robot_vitals").is_ok());
        assert!(node_name("1robot").is_err() && node_name("robot-vitals").is_err() && node_name("").is_err());
        let node = Node { namespace: "/robot1/arm".into(), ..Node::default() };
        let e = Entities::new(0, "1", &node, &[], &[]);
        assert_eq!(e.node, "@ros2_lv/0/1/0/0/NN/%/%robot1%arm/robot_vitals");
    }

    /// XXH3-128 of known inputs (the reference implementation's test vectors for an empty
    /// input and for "a"), laid out low half then high half.
    #[test]
    fn a_gid_is_the_xxh3_128_of_the_token_low_half_first() {
        // XXH3_128bits("") = 0x99aa06d3014798d86001c324468d497f.
        let empty = gid("");
        assert_eq!(u64::from_le_bytes(empty[..8].try_into().unwrap()), 0x6001c324468d497f);
        assert_eq!(u64::from_le_bytes(empty[8..].try_into().unwrap()), 0x99aa06d3014798d8);
        assert_ne!(gid("@ros2_lv/0/a/0/1/MP"), gid("@ros2_lv/0/a/0/2/MP"));
        // Every length class of XXH3-128 (≤ 16, 17–128, 129–240, > 240 bytes), against the
        // reference C implementation (python-xxhash 3.5's xxh3_128_intdigest).
        let token = "@ros2_lv/0/aac3178e146ba6f1fc6e6a4085e77f21/0/3/MS/%/%/robot_vitals/%odometry%filtered/nav_msgs::msg::dds_::Odometry_/RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0/::,10:,:,:,,";
        let long = format!("{token}{}", "y".repeat(120));
        let cases: [(&str, u128); 4] = [
            ("a", 0xa96faf705af16834e6c632b61e964e1f),
            (
                "@ros2_lv/0/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/robot_vitals",
                0x8f5f2f9194ebc9ec1473f98fe8519afe,
            ),
            (&"x".repeat(200), 0x062dfbe359870f1a0f7bed28ebd8500d),
            (&long, 0x42dc9f1c92d0e0a3b56e4ae5ffe8e5c3),
        ];
        for (input, want) in cases {
            let g = gid(input);
            let got = u128::from(u64::from_le_bytes(g[..8].try_into().unwrap()))
                | (u128::from(u64::from_le_bytes(g[8..].try_into().unwrap())) << 64);
            assert_eq!(got, want, "{} bytes", input.len());
        }
    }
}
