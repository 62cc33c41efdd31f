//! `monitor`'s latency (issue 12: p99 under 5 ms): from the message that completes a tick to the
//! health being published, after an hour of history, on the one-hour reference patrol (the
//! husky profile as shipped, 1 Hz; the file `read.rs` simulates into
//! `$TMPDIR/robot-vitals-bench/patrol_1h.mcap`, made here too when absent).
//!
//! Two measurements:
//! - criterion's `tick_after_1h`: [`LiveSession::offer`] of a message that completes a tick,
//!   with an hour of ticks behind it, and the CDR of what that tick publishes
//!   ([`publish::messages`]): the engine's share.
//! - a pass over the whole hour, every message offered in order (header stamps, so the times are
//!   the recording's) and what each step makes published through Zenoh on loopback to a
//!   subscriber in another session of this process: per tick, the time from the offer to the
//!   return of the `put`s (handed to Zenoh) and to the subscriber's callback receiving the
//!   health (on the wire and back); p50, p99 and max over the first and the last five minutes,
//!   printed to stderr, so that growth with the history would show.

// A benchmark that cannot set up panics: that is its report.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use robot_vitals::live::session::Outbox;
use robot_vitals::live::zenoh::{self, Wait as _};
use robot_vitals::live::{LiveSession, Stamps, keys, publish};
use robot_vitals::profile::Profile;
use robot_vitals::recording::{self, RosType};

/// The one-hour patrol, simulated on first use.
fn patrol_hour() -> PathBuf {
    robot_vitals::testkit::cached_patrol_hour()
}

type Message = (String, String, u64, Vec<u8>);

/// Every message of the husky profile's topics, with its type as an `rmw_zenoh` key names it.
fn messages(profile: &Profile) -> Vec<Message> {
    let mut rec = recording::open(&patrol_hour()).expect("open the patrol");
    let session = LiveSession::new(profile, Stamps::Header);
    let topics: Vec<String> = session.topics().to_vec();
    let names: Vec<&str> = topics.iter().map(String::as_str).collect();
    let mut out = Vec::new();
    rec.read(&names, &mut |m| {
        let ty = m.topic.ros_type().map_or(RosType::Odometry.ros2_name(), RosType::ros2_name);
        out.push((m.topic.name.clone(), ty.to_owned(), m.log_time_ns, m.data.to_vec()));
    })
    .expect("read the patrol");
    out
}

fn percentiles(label: &str, mut v: Vec<Duration>) {
    if v.is_empty() {
        return;
    }
    v.sort();
    let at = |q: f64| v[((v.len() as f64 * q).ceil() as usize).clamp(1, v.len()) - 1];
    eprintln!(
        "{label:<52} n {:>4}  p50 {:>8.3} ms  p99 {:>8.3} ms  max {:>8.3} ms",
        v.len(),
        at(0.5).as_secs_f64() * 1e3,
        at(0.99).as_secs_f64() * 1e3,
        v[v.len() - 1].as_secs_f64() * 1e3
    );
}

/// The whole hour through Zenoh on loopback (see the module doc).
fn through_zenoh(profile: &Profile, all: &[Message]) {
    let port = std::net::TcpListener::bind("127.0.0.1:0").expect("a port").local_addr().expect("addr").port();
    let config = |listen: bool| {
        let mut c = zenoh::Config::default();
        c.insert_json5("mode", "\"peer\"").unwrap();
        c.insert_json5("scouting/multicast/enabled", "false").unwrap();
        let here = format!("[\"tcp/127.0.0.1:{port}\"]");
        c.insert_json5("listen/endpoints", if listen { &here } else { "[]" }).unwrap();
        c.insert_json5("connect/endpoints", if listen { "[]" } else { &here }).unwrap();
        c
    };
    let monitor = zenoh::open(config(true)).wait().expect("the monitor's session");
    let robot = zenoh::open(config(false)).wait().expect("the robot's session");
    let keys: Vec<String> = publish::TOPICS
        .iter()
        .map(|(t, ty)| keys::publication(keys::KeyFormat::RmwZenoh, 0, t, ty))
        .collect();
    // With rmw_zenoh's attachment, as the monitor publishes: a GID per publisher.
    let gids: Vec<[u8; 16]> = keys.iter().map(|k| robot_vitals::live::graph::gid(k)).collect();
    let mut outbox = Outbox::declare(&monitor, &keys, &gids).expect("publishers");
    let (tx, rx) = channel::<Instant>();
    let _sub = robot
        .declare_subscriber(keys[1].clone())
        .callback(move |_| {
            let _ = tx.send(Instant::now());
        })
        .wait()
        .expect("subscriber");
    // The subscription reaches the monitor's session: wait for one health to come back.
    let until = Instant::now() + Duration::from_secs(10);
    while rx.try_recv().is_err() && Instant::now() < until {
        outbox.put(1, vec![0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0], 0).expect("put");
        std::thread::sleep(Duration::from_millis(50));
    }
    while rx.try_recv().is_ok() {}
    let mut live = LiveSession::new(profile, Stamps::Header);
    let (mut engine, mut put, mut wire) = (Vec::new(), Vec::new(), Vec::new());
    for (topic, ty, t, data) in all {
        let start = Instant::now();
        let step = live.offer(topic, Some(ty), *t, data);
        let out = publish::messages(live.analysis(), &step);
        let computed = start.elapsed();
        let healths = out.iter().filter(|m| m.topic == 1).count();
        for m in out {
            outbox.put(m.topic, m.payload, *t).expect("put");
        }
        let handed = start.elapsed();
        if step.ticks.is_empty() {
            continue;
        }
        let tick = step.ticks.end - 1;
        engine.push((tick, computed));
        put.push((tick, handed));
        for _ in 0..healths {
            if let Ok(at) = rx.recv_timeout(Duration::from_secs(1)) {
                wire.push((tick, at.duration_since(start)));
            }
        }
    }
    let n = live.analysis().ticks().len();
    eprintln!("{n} ticks over the hour; latency per tick-completing message:");
    for (label, v) in [
        ("offer + CDR (engine)", &engine),
        ("… + put (handed to Zenoh)", &put),
        ("… + to the subscriber (loopback)", &wire),
    ] {
        let first: Vec<Duration> = v.iter().filter(|(k, _)| *k < 300).map(|(_, d)| *d).collect();
        let last: Vec<Duration> = v.iter().filter(|(k, _)| *k + 300 >= n).map(|(_, d)| *d).collect();
        percentiles(&format!("{label}, first 5 min"), first);
        percentiles(&format!("{label}, last 5 min (1 h of history)"), last);
        percentiles(&format!("{label}, whole hour"), v.iter().map(|(_, d)| *d).collect());
    }
    let _ = robot.close().wait();
    let _ = monitor.close().wait();
}

fn bench(c: &mut Criterion) {
    let profile = Profile::built_in("husky").expect("husky");
    let all = messages(&profile);
    through_zenoh(&profile, &all);

    // All but the last five minutes as history, then the tail's tick-completing messages timed.
    let last = all.last().map_or(0, |m| m.2);
    let split = all.partition_point(|m| m.2 + 300_000_000_000 < last);
    let mut base = LiveSession::new(&profile, Stamps::Header);
    for (topic, ty, t, data) in &all[..split] {
        base.offer(topic, Some(ty), *t, data);
    }
    let tail = &all[split..];
    let mut group = c.benchmark_group("live");
    group.sample_size(20).measurement_time(Duration::from_secs(20));
    group.bench_function("tick_after_1h", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut done = 0;
            while done < iters {
                // A fresh copy of the hour for each pass over the tail; its first message (untimed)
                // makes it copy the shared ticks.
                let mut live = base.clone();
                let (topic, ty, t, data) = &tail[0];
                live.offer(topic, Some(ty), *t, data);
                for (topic, ty, t, data) in &tail[1..] {
                    let start = Instant::now();
                    let step = live.offer(topic, Some(ty), *t, data);
                    let out = publish::messages(live.analysis(), &step);
                    let elapsed = start.elapsed();
                    std::hint::black_box(out);
                    if !step.ticks.is_empty() {
                        total += elapsed;
                        done += 1;
                        if done == iters {
                            break;
                        }
                    }
                }
            }
            total
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
