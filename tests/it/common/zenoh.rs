//! Zenoh on loopback for the live tests: a free port, a peer that connects to it (multicast
//! scouting off, listening nowhere), `rmw_zenoh` keys, and a recording's messages published at
//! a multiple of real time.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::{Duration, Instant};

use robot_vitals::live::zenoh::{self, Wait as _};
use robot_vitals::live::{self, MonitorOptions, keys};
use robot_vitals::profile::Profile;
use robot_vitals::recording::{self, RosType};

/// One recorded message: topic, type, log time, payload.
pub type Recorded = (String, RosType, u64, Vec<u8>);

/// Every message of `path` of a type the crate decodes, in log-time order.
pub fn messages(path: &Path) -> Vec<Recorded> {
    let mut rec = recording::open(path).expect("open the sample");
    let topics: Vec<recording::Topic> = rec.info().topics.clone();
    let names: Vec<&str> = topics.iter().map(|t| t.name.as_str()).collect();
    let mut out = Vec::new();
    rec.read(&names, &mut |m| {
        if let Some(ty) = m.topic.ros_type() {
            out.push((m.topic.name.clone(), ty, m.log_time_ns, m.data.to_vec()));
        }
    })
    .expect("read the sample");
    out
}

/// A TCP port free on loopback now.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").expect("a free port").local_addr().expect("its address").port()
}

/// The monitor of these tests: the husky profile, a peer listening on loopback `port` (the
/// test's peer connects to it), `rmw_zenoh` keys, header stamps, nothing written, stopping by itself
/// after `limit`. A test changes what it needs with `..loopback_options(port, limit)`.
pub fn loopback_options(port: u16, limit: Duration) -> MonitorOptions {
    MonitorOptions {
        profile: Profile::built_in("husky").expect("built-in husky"),
        connection: live::Connection {
            mode: live::Mode::Peer,
            connect: Vec::new(),
            listen: vec![format!("tcp/127.0.0.1:{port}")],
            config: None,
        },
        key_format: live::KeyFormat::RmwZenoh,
        domain: 0,
        node: live::Node::default(),
        stamps: live::Stamps::Header,
        record: None,
        csv: None,
        duration: Some(limit),
        history_s: live::engine::DEFAULT_HISTORY_S,
    }
}

/// A peer with multicast scouting off, listening nowhere, connecting to the monitor's port.
pub fn peer(port: u16) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"peer\"").unwrap();
    c.insert_json5("scouting/multicast/enabled", "false").unwrap();
    c.insert_json5("listen/endpoints", "[]").unwrap();
    c.insert_json5("connect/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]")).unwrap();
    // The monitor may not be listening yet: keep trying for a while rather than fail at once.
    c.insert_json5("connect/timeout_ms", "10000").unwrap();
    zenoh::open(c).wait().expect("open the test's session")
}

/// The `rmw_zenoh` key of `topic` of `ros_type` on domain 0 (a dummy type hash).
pub fn key(topic: &str, ros_type: &str) -> String {
    format!("0/{}/{}/RIHS01_{}", topic.trim_start_matches('/'), keys::dds_type(ros_type), "0".repeat(64))
}

/// Publishes a message of the wrong type on a mapped topic until `answered` (given at most
/// 100 ms to look) says the monitor warned of it: then its subscriptions are in place.
pub fn until_subscribed(session: &zenoh::Session, answered: &mut dyn FnMut(Duration) -> bool) {
    let probe = key("/odometry/filtered", "std_msgs/msg/String");
    let until = Instant::now() + Duration::from_secs(20);
    while Instant::now() < until {
        session.put(&probe, vec![0u8, 1, 0, 0]).wait().expect("put");
        if answered(Duration::from_millis(100)) {
            return;
        }
    }
    panic!("the monitor never answered on loopback");
}

/// Publishes `messages` at `speed` × real time of their log times.
pub fn replay(session: &zenoh::Session, messages: &[Recorded], speed: f64) {
    let Some(first) = messages.first().map(|m| m.2) else { return };
    let start = Instant::now();
    let publishers: BTreeMap<String, zenoh::pubsub::Publisher<'static>> = messages
        .iter()
        .map(|(topic, ty, _, _)| key(topic, ty.ros2_name()))
        .collect::<BTreeSet<_>>()
        .into_iter()
        .map(|k| (k.clone(), session.declare_publisher(k).wait().expect("publisher")))
        .collect();
    for (topic, ty, t, data) in messages {
        let due = Duration::from_secs_f64((t - first) as f64 * 1e-9 / speed);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        publishers[&key(topic, ty.ros2_name())].put(data.clone()).wait().expect("put");
    }
}
