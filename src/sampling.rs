//! From a recording's message stream to the sampled inputs on the tick grid.
//!
//! Ticks are t_k = t_s + k·Δ with Δ = 1 / `sampling.rate_hz`; t_s is the log time of the first
//! goal message, or of the first message on any mapped topic when there is no goal topic. Every
//! input is zero-order held: its value at t_k is that of the latest message with log time ≤ t_k.
//! The grid runs to the last message on a mapped topic; where the analysis ends (T_comp) is the
//! analysis's business, since it depends on the goal tolerance and not on the reading.
//!
//! What is kept is what the vitals need and no more: poses per tick, the IMU's z acceleration
//! per message (a few bytes each, for the jerk window), and one scan per tick (the latest at or
//! before it).
//!
//! What is decoded is no more than that either. A scan is the one large message, and at the
//! paper's 1 Hz with a 10 Hz laser nine scans in ten are replaced before a tick takes them: so a
//! scan is only checked when it arrives ([`messages::locate_scan`]: every length and its
//! geometry), the bytes of its ranges are copied into a reused buffer (the message borrows the
//! reader's chunk), and they are decoded when a tick takes the scan. An undecodable scan is
//! therefore reported when it arrives, whether or not a tick would have taken it, exactly as when
//! every scan was decoded, and the scan held before it stays held. Odometry comes at 20 Hz or
//! more and most of it is replaced before a tick takes it too: it is checked on arrival
//! ([`messages::decode_odometry`]) and its heading, the costly part (an Euler angle from the
//! orientation), taken when a tick takes it. The other inputs are small and decoded on arrival.
//!
//! Over 600 lines: the sampler is one pass over the recording's messages onto the tick grid,
//! with the rules for each role's message beside the pass that applies them.

use std::collections::HashMap;

use crate::inputs::{Input, InputStatus, Ticks};
use crate::profile::Profile;
use crate::recording::messages::{Endian, LocatedScan, PlanarPose};
use crate::recording::{
    Decoded, Encoding, RawMessage, Recording, RecordingError, RecordingInfo, RosType, Scan, Topic, Warning,
    messages,
};

/// Most ticks a grid may have: 2^20, twelve days at 1 Hz. A longer grid is far more often a log
/// time that jumps (a corrupt stamp, a clock reset) than a real run, and it would take gigabytes:
/// the grid stops there, with a warning, and later messages are not sampled.
pub const MAX_TICKS: usize = 1 << 20;

/// Why a recording gave no ticks.
#[derive(Debug, thiserror::Error)]
pub enum SamplingError {
    /// The recording could not be read.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// Nothing on the mapped topics.
    #[error("{}: no message on any topic the profile maps ({topics})", path.display())]
    Empty {
        /// The recording.
        path: std::path::PathBuf,
        /// The mapped topics.
        topics: String,
    },
}

#[derive(Clone)]
struct Role {
    input: Input,
    ty: RosType,
    encoding: Encoding,
}

/// Each input's status, and the roles that each recorded topic fills (in the order of the inputs).
type Resolved = (Vec<(Input, InputStatus)>, Vec<(String, Vec<Role>)>);

/// Each input's status against what a recording holds under `profile`, in [`Input::ALL`]
/// order, before any message is read: which topic fills it, or why none can. `inspect` prints
/// these; [`sample`] starts from them (and then says which topics gave no usable message).
pub fn input_statuses(info: &RecordingInfo, profile: &Profile) -> Vec<(Input, InputStatus)> {
    resolve(info, profile).0
}

/// Settles each input's status against the recording, and which topic fills it.
fn resolve(info: &RecordingInfo, profile: &Profile) -> Resolved {
    let mut statuses = Vec::new();
    let mut roles: Vec<(String, Vec<Role>)> = Vec::new();
    for input in Input::ALL {
        let candidates = profile.topic_candidates(input);
        // The profile's fixed goal stands in wherever no goal topic can: none mapped, or none
        // of the mapped ones in the recording (and, after the read, none with a message).
        let fixed = input == Input::Goal && profile.goal.is_some();
        let present = candidates.iter().find_map(|name| info.topic(name));
        let status = match present {
            None if candidates.is_empty() && fixed => InputStatus::FixedGoal("no goal topic mapped".into()),
            None if candidates.is_empty() => InputStatus::NotMapped,
            None if fixed => {
                InputStatus::FixedGoal(format!("no {} topic in the recording", candidates.join(" or ")))
            }
            None => InputStatus::Missing(candidates.join(" or ")),
            Some(topic) => match (topic.ros_type(), topic.wire()) {
                (Some(ty), Some(encoding)) if input.accepts(ty) => {
                    let role = Role { input, ty, encoding };
                    match roles.iter_mut().find(|(name, _)| *name == topic.name) {
                        Some((_, r)) => r.push(role),
                        None => roles.push((topic.name.clone(), vec![role])),
                    }
                    InputStatus::Topic(topic.name.clone())
                }
                (Some(ty), _) if !input.accepts(ty) => {
                    InputStatus::WrongType { topic: topic.name.clone(), found: topic.type_name.clone() }
                }
                (None, _) => {
                    InputStatus::WrongType { topic: topic.name.clone(), found: topic.type_name.clone() }
                }
                (Some(_), _) => InputStatus::UnknownEncoding {
                    topic: topic.name.clone(),
                    encoding: topic.encoding.clone(),
                },
            },
        };
        statuses.push((input, status));
    }
    (statuses, roles)
}

/// The latest scan, checked but its ranges not decoded, until a tick takes it: its geometry and
/// the bytes of its ranges, copied into a buffer reused from scan to scan (the message borrows
/// the reader's chunk), so holding one costs a copy and no allocation.
#[derive(Clone)]
struct PendingScan {
    geometry: Scan,
    ranges: Vec<u8>,
    endian: Endian,
    /// Whether it holds a scan no tick has taken yet.
    fresh: bool,
}

impl Default for PendingScan {
    fn default() -> Self {
        Self { geometry: Scan::default(), ranges: Vec::new(), endian: Endian::Little, fresh: false }
    }
}

impl PendingScan {
    /// Holds a checked scan in place of the one before.
    fn hold(&mut self, scan: &LocatedScan<'_>) {
        self.geometry.clone_from(&scan.scan);
        self.ranges.clear();
        self.ranges.extend_from_slice(scan.ranges);
        self.endian = scan.endian;
        self.fresh = true;
    }

    /// The scan, decoded, if one arrived since the last take.
    fn take(&mut self) -> Option<Scan> {
        std::mem::take(&mut self.fresh).then(|| Scan {
            ranges: messages::ranges_from(&self.ranges, self.endian),
            ..self.geometry.clone()
        })
    }
}

/// A mapped topic while a read goes by: the roles it fills and the log time of its last message.
#[derive(Clone)]
struct Mapped {
    roles: Vec<Role>,
    last_time: Option<u64>,
}

/// A message as it arrives: decoded, or for a scan, checked and located, or for odometry,
/// checked with its heading left for the tick that takes it (see the module doc).
enum Arrived<'a> {
    Decoded(Decoded),
    Scan(LocatedScan<'a>),
    Odometry(PlanarPose),
}

/// What became of one message offered to the sampler.
#[derive(Debug, PartialEq)]
pub enum Outcome {
    /// Taken: decoded and held for the next tick (or counted for the grid's start).
    Used,
    /// Skipped: older than the topic's message before it (time runs backwards).
    Backwards {
        /// The log time of that message before, nanoseconds.
        last_ns: u64,
    },
    /// Skipped: the payload does not decode as its type.
    Undecodable(messages::DecodeError),
    /// Skipped: the grid is full ([`MAX_TICKS`]).
    Full,
}

/// The zero-order-hold state while the stream goes by.
#[derive(Clone)]
struct Sampler<'p> {
    dt_ns: f64,
    start_ns: Option<u64>,
    starts_on_goal: bool,
    fixed_goal: Option<[f64; 2]>,
    /// `task.goal_tolerance`: a goal message within it of the goal held is the same goal (a
    /// goal re-clicked 1 cm away, or re-sent), which neither restarts T_comp's search nor
    /// starts a new lag for goal progress.
    goal_tolerance_m: f64,
    /// The odometry held, its heading taken when a tick takes it (see the module doc).
    ekf: Option<PlanarPose>,
    raw: Option<PlanarPose>,
    goal: Option<[f64; 2]>,
    /// The latest scan, checked but not decoded, not yet held by a tick.
    pending_scan: PendingScan,
    held_scan: Option<u32>,
    /// Whether skipped messages are counted for [`Sampler::finish`]'s warnings (offline); live,
    /// the caller reports each [`Outcome`] as it comes.
    collect: bool,
    backwards: HashMap<String, (u64, u64)>,
    bad: HashMap<(String, String), (u64, u64)>,
    /// Per input (in [`Input::ALL`] order): log times of its first and last usable message, and
    /// how many, for [`crate::inputs::is_silent`].
    heard: [Option<(u64, u64, u64)>; Input::ALL.len()],
    /// Once the grid is full: the log time of the first message past it, and how many followed.
    full: Option<(u64, u64)>,
    path: &'p std::path::Path,
}

impl<'p> Sampler<'p> {
    /// No message seen yet, under `profile`: the grid starts on the first goal message when
    /// `starts_on_goal`, and skipped messages are counted for the warnings when `collect`.
    fn new(profile: &Profile, starts_on_goal: bool, collect: bool, path: &'p std::path::Path) -> Self {
        Sampler {
            dt_ns: 1e9 / profile.sampling.rate_hz,
            start_ns: None,
            starts_on_goal,
            fixed_goal: profile.goal.map(|g| [g.x, g.y]),
            goal_tolerance_m: profile.task.goal_tolerance,
            ekf: None,
            raw: None,
            goal: None,
            pending_scan: PendingScan::default(),
            held_scan: None,
            collect,
            backwards: HashMap::new(),
            bad: HashMap::new(),
            heard: [None; Input::ALL.len()],
            full: None,
            path,
        }
    }

    /// The log time of the next tick, once the grid has started and while it fits in 64 bits.
    ///
    /// Checked, where it wrapped: near `u64::MAX` (a corrupt log time) or with a Δ of years, the
    /// sum came round to a small time, below every message, and the grid filled to
    /// [`MAX_TICKS`] from seconds of data (a panic in debug builds). A tick past `u64::MAX` ns is
    /// after every message there can be, so `None` ends the grid: no tick is missing, and none
    /// is made up.
    fn next_tick_ns(&self, ticks: &Ticks) -> Option<u64> {
        let start = self.start_ns?;
        // The offset, a float cast, saturates; the sum is what could wrap.
        start.checked_add((ticks.len() as f64 * self.dt_ns).round() as u64)
    }

    /// Emits every tick strictly before `t_ns`: all messages at or before those ticks are in.
    fn emit_before(&mut self, ticks: &mut Ticks, t_ns: u64) {
        while let Some(tick) = self.next_tick_ns(ticks) {
            if tick >= t_ns {
                break;
            }
            if ticks.len() >= MAX_TICKS {
                self.full.get_or_insert((t_ns, 0));
                break;
            }
            self.emit(ticks);
        }
    }

    fn emit(&mut self, ticks: &mut Ticks) {
        let now_ns = self.next_tick_ns(ticks).unwrap_or(0);
        let mut silent = 0u8;
        for (i, input) in Input::ALL.iter().enumerate() {
            if let Some((first, last, count)) = self.heard[i]
                && *input != Input::Goal
                && crate::inputs::is_silent(now_ns, first, last, count)
            {
                silent |= 1 << i;
            }
        }
        ticks.silent.push(silent);
        ticks.ekf.push(self.ekf.as_ref().map(PlanarPose::pose2));
        ticks.raw.push(self.raw.as_ref().map(PlanarPose::pose2));
        ticks.goal.push(self.goal.or(self.fixed_goal));
        if let Some(scan) = self.pending_scan.take() {
            ticks.scans.push(scan);
            self.held_scan = Some(ticks.scans.len() as u32 - 1);
        }
        ticks.scan.push(self.held_scan);
    }

    /// Takes one message of a mapped topic: `mapped` is the topic's roles and the log time of
    /// its last message.
    fn message(&mut self, ticks: &mut Ticks, msg: RawMessage<'_>, mapped: &mut Mapped) -> Outcome {
        if let Some((_, skipped)) = &mut self.full {
            *skipped += 1;
            return Outcome::Full;
        }
        let t = msg.log_time_ns;
        let topic = &msg.topic.name;
        match mapped.last_time {
            Some(last) if t < last => {
                if self.collect {
                    let entry = self.backwards.entry(topic.clone()).or_insert((t, 0));
                    entry.1 += 1;
                }
                return Outcome::Backwards { last_ns: last };
            }
            _ => mapped.last_time = Some(t),
        }
        let roles = &mapped.roles;
        let Some(first) = roles.first() else { return Outcome::Used };
        // A scan is checked now and its ranges decoded when a tick takes it (see the module doc).
        let arrived = match first.ty {
            RosType::LaserScan => messages::locate_scan(first.encoding, msg.data).map(Arrived::Scan),
            RosType::Odometry => messages::decode_odometry(first.encoding, msg.data).map(Arrived::Odometry),
            ty => messages::decode(ty, first.encoding, msg.data).map(Arrived::Decoded),
        };
        let decoded = match arrived {
            Ok(d) => d,
            Err(e) => {
                if self.collect {
                    let entry = self.bad.entry((topic.clone(), e.to_string())).or_insert((t, 0));
                    entry.1 += 1;
                }
                return Outcome::Undecodable(e);
            }
        };
        if self.start_ns.is_none() {
            let is_goal = roles.iter().any(|r| r.input == Input::Goal);
            if !self.starts_on_goal || is_goal {
                self.start_ns = Some(t);
            }
        } else {
            self.emit_before(ticks, t);
            if let Some((_, skipped)) = &mut self.full {
                *skipped += 1;
                return Outcome::Full;
            }
        }
        ticks.end_ns = ticks.end_ns.max(t);
        for role in roles {
            let heard = self.heard[role.input.index()].get_or_insert((t, t, 0));
            *heard = (heard.0, t, heard.2 + 1);
            match (&role.input, &decoded) {
                (Input::EkfOdometry, Arrived::Odometry(p)) => self.ekf = Some(*p),
                (Input::RawOdometry, Arrived::Odometry(p)) => self.raw = Some(*p),
                (Input::Imu, Arrived::Decoded(Decoded::Imu { accel_z_m_per_s2 })) => {
                    ticks.imu_accel_z.push((t, *accel_z_m_per_s2))
                }
                (Input::Goal, Arrived::Decoded(Decoded::Pose(p))) => {
                    let same =
                        self.goal.is_some_and(|[gx, gy]| (gx - p.x).hypot(gy - p.y) <= self.goal_tolerance_m);
                    if !same {
                        self.goal = Some([p.x, p.y]);
                        ticks.last_goal_ns = Some(t);
                    }
                }
                (Input::Scan, Arrived::Scan(scan)) => self.pending_scan.hold(scan),
                _ => {}
            }
        }
        Outcome::Used
    }

    fn finish(mut self, mut ticks: Ticks, statuses: Vec<(Input, InputStatus)>) -> Ticks {
        ticks.start_ns = self.start_ns.unwrap_or(0);
        if self.start_ns.is_some() {
            let end = ticks.end_ns;
            self.emit_before(&mut ticks, end.saturating_add(1));
        }
        let path = self.path.to_owned();
        if let Some((t, n)) = self.full {
            ticks.warnings.push(Warning {
                file: path.clone(),
                topic: None,
                time_s: Some(t as f64 * 1e-9),
                message: format!(
                    "the tick grid stops at its limit of {MAX_TICKS} ticks ({:.0} s at {} Hz): {n} message(s) \
                     from here on were not sampled (does the log time jump far ahead?)",
                    MAX_TICKS as f64 * ticks.dt_s,
                    1.0 / ticks.dt_s
                ),
            });
        }
        for (topic, (t, n)) in self.backwards {
            ticks.warnings.push(Warning {
                file: path.clone(),
                topic: Some(topic),
                time_s: Some(t as f64 * 1e-9),
                message: format!(
                    "time runs backwards: {n} message(s) older than the one before them were skipped"
                ),
            });
        }
        for ((topic, reason), (t, n)) in self.bad {
            ticks.warnings.push(Warning {
                file: path.clone(),
                topic: Some(topic),
                time_s: Some(t as f64 * 1e-9),
                message: format!("{n} message(s) skipped: {reason}"),
            });
        }
        let heard = self.heard;
        let used = |input: Input| heard[input.index()].is_some();
        ticks.inputs = statuses
            .into_iter()
            .map(|(input, status)| match status {
                InputStatus::Topic(t) if !used(input) => {
                    if input == Input::Goal && self.fixed_goal.is_some() {
                        (input, InputStatus::FixedGoal(format!("no usable message on {t}")))
                    } else {
                        (input, InputStatus::NoMessages(t))
                    }
                }
                s => (input, s),
            })
            .collect();
        ticks
    }
}

/// Reads `recording` and samples the inputs that `profile` maps onto the tick grid.
///
/// `progress` is called now and then with the fraction of the recording's time range read.
pub fn sample(
    recording: &mut dyn Recording,
    profile: &Profile,
    progress: &mut dyn FnMut(f64),
) -> Result<Ticks, SamplingError> {
    let (statuses, roles) = resolve(recording.info(), profile);
    let info = recording.info().clone();
    let goal_from_topic =
        statuses.iter().any(|(i, s)| *i == Input::Goal && matches!(s, InputStatus::Topic(_)));
    let goal_topic = statuses.iter().find_map(|(i, s)| match s {
        InputStatus::Topic(t) if *i == Input::Goal => info.topic(t),
        _ => None,
    });
    let goal_has_messages = goal_from_topic && goal_topic.is_some_and(|t| t.message_count != Some(0));
    let run = |recording: &mut dyn Recording, starts_on_goal: bool, progress: &mut dyn FnMut(f64)| {
        let mut sampler = Sampler::new(profile, starts_on_goal, true, &info.path);
        let topics: Vec<&str> = roles.iter().map(|(name, _)| name.as_str()).collect();
        // Each run starts with no message seen. Five topics at most: found by name, which
        // costs less than hashing it for every message.
        let mut mapped: Vec<Mapped> =
            roles.iter().map(|(_, r)| Mapped { roles: r.clone(), last_time: None }).collect();
        let span = match (info.start_ns, info.end_ns) {
            (Some(a), Some(b)) if b > a => Some((a, (b - a) as f64)),
            _ => None,
        };
        let mut seen = 0u64;
        let mut ticks = Ticks { dt_s: 1.0 / profile.sampling.rate_hz, ..Default::default() };
        let outcome = recording.read(&topics, &mut |msg| {
            seen += 1;
            if seen.is_multiple_of(4096)
                && let Some((a, span)) = span
            {
                progress((msg.log_time_ns.saturating_sub(a) as f64 / span).min(1.0));
            }
            if let Some(i) = roles.iter().position(|(name, _)| *name == msg.topic.name) {
                sampler.message(&mut ticks, msg, &mut mapped[i]);
            }
        })?;
        ticks.warnings.extend(outcome.warnings);
        Ok::<_, SamplingError>(sampler.finish(ticks, statuses.clone()))
    };
    let mut ticks = run(recording, goal_has_messages, progress)?;
    if ticks.is_empty() && goal_has_messages && ticks.end_ns > 0 {
        // The goal topic was listed but carried nothing usable: start on the first message.
        ticks = run(recording, false, progress)?;
    }
    progress(1.0);
    if ticks.end_ns == 0 && ticks.is_empty() {
        let topics: Vec<&str> = roles.iter().map(|(name, _)| name.as_str()).collect();
        return Err(SamplingError::Empty { path: info.path.clone(), topics: topics.join(", ") });
    }
    Ok(ticks)
}

/// The sampler of a live stream (`robot-vitals monitor`): the same zero-order hold as [`sample`],
/// fed one message at a time, appending ticks to a [`Ticks`] the caller keeps (the one inside a
/// growing [`crate::analysis::Analysis`]). The messages are taken in the order they are given,
/// and a tick is emitted once a message past it arrives or [`LiveSampler::advance`] says time
/// has passed it, so that the same messages give the same ticks as [`sample`] on a recording of
/// them.
///
/// What differs from a recording is only what cannot be known in advance: every mapped topic is
/// taken to be there (an input's status is its topic from the start; a topic that never speaks
/// leaves its vitals without values, and its input silent), and with a goal topic mapped the
/// grid starts at the first goal message, as for a recording whose goal topic has messages.
#[derive(Clone)]
pub struct LiveSampler {
    sampler: Sampler<'static>,
    /// Per mapped topic (by name as the profile gives it): the topic as a recording would list
    /// it, its roles and the log time of its last message.
    topics: Vec<(Topic, Mapped)>,
    statuses: Vec<(Input, InputStatus)>,
    dt_s: f64,
}

impl LiveSampler {
    /// The sampler for `profile`'s topics.
    pub fn new(profile: &Profile) -> Self {
        let mut topics: Vec<(Topic, Mapped)> = Vec::new();
        let mut statuses = Vec::new();
        for input in Input::ALL {
            let candidates = profile.topic_candidates(input);
            let fixed = input == Input::Goal && profile.goal.is_some();
            let status = match candidates.first() {
                None if fixed => InputStatus::FixedGoal("no goal topic mapped".into()),
                None => InputStatus::NotMapped,
                Some(first) => InputStatus::Topic((*first).to_owned()),
            };
            statuses.push((input, status));
            for name in candidates {
                // The type is the first the role accepts until a message names its own.
                let ty = match input {
                    Input::EkfOdometry | Input::RawOdometry => RosType::Odometry,
                    Input::Imu => RosType::Imu,
                    Input::Scan => RosType::LaserScan,
                    Input::Goal => RosType::PoseStamped,
                };
                let role = Role { input, ty, encoding: Encoding::Cdr };
                match topics.iter_mut().find(|(t, _)| crate::recording::same_topic(&t.name, name)) {
                    Some((_, mapped)) => mapped.roles.push(role),
                    None => topics.push((
                        Topic {
                            name: name.to_owned(),
                            type_name: ty.ros2_name().to_owned(),
                            encoding: "cdr".into(),
                            message_count: None,
                        },
                        Mapped { roles: vec![role], last_time: None },
                    )),
                }
            }
        }
        let goal_mapped = !profile.topic_candidates(Input::Goal).is_empty();
        let sampler = Sampler::new(profile, goal_mapped, false, std::path::Path::new("live"));
        Self { sampler, topics, statuses, dt_s: 1.0 / profile.sampling.rate_hz }
    }

    /// No ticks yet, with the tick period and each input's status: what the live analysis
    /// starts from.
    pub fn empty_ticks(&self) -> Ticks {
        Ticks { dt_s: self.dt_s, inputs: self.statuses.clone(), ..Default::default() }
    }

    /// The mapped topics, as the profile names them, with the inputs each fills.
    pub fn topics(&self) -> impl Iterator<Item = (&str, Vec<Input>)> + '_ {
        self.topics.iter().map(|(t, m)| (t.name.as_str(), m.roles.iter().map(|r| r.input).collect()))
    }

    /// Offers one message of `topic` (a mapped topic, with or without its leading slash) of type
    /// `ty`, CDR, at log time `t_ns`: the ticks before it are emitted into `ticks` first. A topic
    /// that is not mapped, or a type one of its inputs does not accept, is the caller's to refuse
    /// ([`LiveSampler::accepts`]); here it is ignored.
    pub fn message(
        &mut self,
        ticks: &mut Ticks,
        topic: &str,
        ty: RosType,
        t_ns: u64,
        data: &[u8],
    ) -> Outcome {
        let Some((known, mapped)) =
            self.topics.iter_mut().find(|(t, _)| crate::recording::same_topic(&t.name, topic))
        else {
            return Outcome::Used;
        };
        if !mapped.roles.iter().all(|r| r.input.accepts(ty)) {
            return Outcome::Used;
        }
        for role in &mut mapped.roles {
            role.ty = ty;
        }
        let outcome =
            self.sampler.message(ticks, RawMessage { topic: known, log_time_ns: t_ns, data }, mapped);
        if outcome == Outcome::Used {
            // The input is filled from the topic that spoke (the goal may have several).
            for role in &mapped.roles {
                if let Some((_, status)) = ticks.inputs.iter_mut().find(|(i, _)| *i == role.input) {
                    *status = InputStatus::Topic(known.name.clone());
                }
            }
        }
        if let Some(start) = self.sampler.start_ns {
            ticks.start_ns = start;
        }
        outcome
    }

    /// The type `topic`'s messages are decoded as when the transport does not say (a
    /// `zenoh-bridge-ros2dds` key has no type): the last type a message of it named, else the
    /// first its inputs accept (a goal: `geometry_msgs/msg/PoseStamped`, whose pose a
    /// `PoseWithCovarianceStamped` also starts with). `None` for a topic not mapped.
    pub fn default_type(&self, topic: &str) -> Option<RosType> {
        let (_, mapped) = self.topics.iter().find(|(t, _)| crate::recording::same_topic(&t.name, topic))?;
        mapped.roles.first().map(|r| r.ty)
    }

    /// Whether `topic` is mapped and `ty` is a type each of its inputs accepts.
    pub fn accepts(&self, topic: &str, ty: RosType) -> bool {
        self.topics
            .iter()
            .find(|(t, _)| crate::recording::same_topic(&t.name, topic))
            .is_some_and(|(_, m)| m.roles.iter().all(|r| r.input.accepts(ty)))
    }

    /// Emits every tick strictly before `t_ns` into `ticks`: time has passed them with no
    /// message (a silent robot still has ticks, and its inputs go silent on them).
    pub fn advance(&mut self, ticks: &mut Ticks, t_ns: u64) {
        if self.sampler.full.is_none() {
            self.sampler.emit_before(ticks, t_ns);
        }
    }

    /// The log time of the next tick to be emitted, once the grid has started.
    pub fn next_tick_ns(&self, ticks: &Ticks) -> Option<u64> {
        self.sampler.next_tick_ns(ticks)
    }

    /// Whether the grid is full ([`MAX_TICKS`]): no tick is emitted any more.
    pub fn is_full(&self) -> bool {
        self.sampler.full.is_some()
    }

    /// The ticks it samples into were cut to those from a later tick on
    /// ([`Ticks::keep_from`]): they now start at `start_ns` and their first `dropped_scans`
    /// scans are gone. The grid goes on where it was.
    pub fn rebase(&mut self, start_ns: u64, dropped_scans: u32) {
        if self.sampler.start_ns.is_some() {
            self.sampler.start_ns = Some(start_ns);
        }
        self.sampler.held_scan = self.sampler.held_scan.map(|i| i.saturating_sub(dropped_scans));
    }
}
