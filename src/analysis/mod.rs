//! The analysis of one recording under one profile: every vital's three stages, P(suffering),
//! the health, the adverse events and T_comp, cached stage by stage.
//!
//! Each stage remembers the parameter values it was computed with (its *key*). [`Analysis::update`]
//! with a changed profile recomputes a stage only when its key changed or a stage before it was
//! recomputed, so changing a sigmoid constant recomputes one P series, the combination and the
//! health, and nothing else. The sampled inputs ([`Ticks`]) are not touched: a change of the
//! sampling rate or of the topics needs a new read, which [`needs_resample`] tells.
//!
//! A live analysis grows instead: [`Analysis::extend`] appends ticks and computes the new ticks
//! alone (each vital's [`Vital::signal_from`] and [`Vital::event_from`], the windowed sums
//! carried on from their state, the adverse events from the last one on), to the same bits as
//! [`Analysis::new`] on all the ticks at once, since every stage is causal. Offline the analysis
//! ends at T_comp; an open-ended one ([`Analysis::with_open_end`], what a monitor runs) goes on
//! past it, since the robot does.
//!
//! Here the pipeline, once for the whole series ([`Analysis::update`]) and for the new ticks
//! ([`Analysis::extend`]), sharing each step (P of an event, the combination at a tick, the
//! alarms and adverse events); in `keys` what each cached stage was computed with, one typed key
//! per stage; in `end` where the analysis ends (T_comp, or §V's abort); in `summary` the numbers
//! `analyze` prints.
//!
//! Over 600 lines: the one pipeline, whole and tick by tick, and the accessors every command
//! reads; its keys, T_comp's search and the summary are the submodules.

use std::sync::Arc;

use serde::Serialize;

mod end;
mod keys;
mod summary;

use crate::alarm::{self, AlarmState};
use crate::health::{self, AdverseEvent, AlarmRule, WindowSum};
use crate::inputs::Ticks;
use crate::profile::Profile;
use crate::settings::HealthSettings;
use crate::vitals::{Stage, Vital, registry};
pub use end::End;
use end::{EndRule, EndSearch};
use keys::{CombineKey, EventsKey, HealthKey, StageKey};
pub use summary::Summary;

/// Whether going from `old` to `new` needs the recording read again (the tick grid or the
/// inputs change), rather than an [`Analysis::update`]. The goal tolerance is one: the sampler
/// merges a goal message within it of the goal held into that goal.
pub fn needs_resample(old: &Profile, new: &Profile) -> bool {
    old.sampling != new.sampling
        || old.topics != new.topics
        || old.goal != new.goal
        || old.task.goal_tolerance != new.task.goal_tolerance
}

/// Whether a vital could be computed on this recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "state", content = "reason", rename_all = "snake_case")]
pub enum Observability {
    /// All its inputs are there.
    Observed,
    /// An input is missing; why.
    Unobserved(String),
}

/// One vital's three series, one value per tick (`None`: unobserved at that tick).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VitalSeries {
    /// Stage 1.
    pub signal: Vec<Option<f64>>,
    /// Stage 2.
    pub event: Vec<Option<f64>>,
    /// Stage 3: P(suffering | event).
    pub p: Vec<Option<f64>>,
}

#[derive(Debug, Clone, Default)]
struct VitalCache {
    series: VitalSeries,
    /// Per stage (signal, event, P), what it was computed with.
    keys: [Option<StageKey>; 3],
}

/// What an [`Analysis::update`] recomputed, so that a viewer resends only that.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Changes {
    /// Per vital (registry order): the first stage recomputed, if any.
    pub vitals: Vec<Option<Stage>>,
    /// P(suffering) and the health were recomputed.
    pub health: bool,
    /// The end of the analysis (T_comp) moved.
    pub end: bool,
    /// The adverse events were recomputed.
    pub events: bool,
}

impl Changes {
    /// Whether anything was recomputed.
    pub fn any(&self) -> bool {
        self.health || self.end || self.events || self.vitals.iter().any(Option::is_some)
    }
}

/// The analysis of one recording, kept up to date with a profile.
#[derive(Debug, Clone)]
pub struct Analysis {
    ticks: Arc<Ticks>,
    profile: Profile,
    observability: Vec<Observability>,
    vitals: Vec<VitalCache>,
    combine_key: Option<CombineKey>,
    p_suffering: Vec<Option<f64>>,
    /// The tick that ends the health's warm-up ([`health::ends_warm_up`]), once found.
    warm_start: Option<usize>,
    /// P(suffering) from the end of the warm-up on: what the health is taken over.
    p_complete: Vec<Option<f64>>,
    /// Each tick's entropy term P·log_b P of `p_complete`, what the health's window sums.
    health_terms: Vec<Option<f64>>,
    window_mean_p: Vec<Option<f64>>,
    alarms: Vec<Option<AlarmRule>>,
    health_key: Option<HealthKey>,
    health: Vec<Option<f64>>,
    /// The windowed sums of the health and of the window mean after the last tick, for
    /// [`Analysis::extend`].
    health_sum: WindowSum,
    mean_sum: WindowSum,
    end_key: Option<EndRule>,
    end: End,
    /// Whether the analysis goes on past T_comp ([`Analysis::with_open_end`]).
    open_end: bool,
    end_search: EndSearch,
    events_key: Option<EventsKey>,
    /// The alarm's state after the last tick of `alarms`, for [`Analysis::extend`].
    alarm_state: AlarmState,
    events: Vec<AdverseEvent>,
}

fn observability(vital: &dyn Vital, ticks: &Ticks) -> Observability {
    for input in vital.inputs() {
        let status = ticks.status(*input);
        if !status.available() {
            return Observability::Unobserved(format!("{}: {status}", input.role()));
        }
    }
    Observability::Observed
}

impl Analysis {
    /// Analyses `ticks` under `profile`.
    pub fn new(ticks: Arc<Ticks>, profile: &Profile) -> Self {
        Self::ending(ticks, profile, false)
    }

    /// Analyses `ticks` under `profile` open-ended, as [`Analysis::with_open_end`] would make
    /// it, without first analysing it cut at T_comp.
    pub fn new_open_ended(ticks: Arc<Ticks>, profile: &Profile) -> Self {
        Self::ending(ticks, profile, true)
    }

    fn ending(ticks: Arc<Ticks>, profile: &Profile, open_end: bool) -> Self {
        let observability = registry().iter().map(|v| observability(*v, &ticks)).collect();
        let mut analysis = Self {
            ticks,
            profile: profile.clone(),
            observability,
            vitals: vec![VitalCache::default(); registry().len()],
            combine_key: None,
            p_suffering: Vec::new(),
            warm_start: None,
            p_complete: Vec::new(),
            health_terms: Vec::new(),
            window_mean_p: Vec::new(),
            alarms: Vec::new(),
            health_key: None,
            health: Vec::new(),
            health_sum: WindowSum::new(profile.health.window),
            mean_sum: WindowSum::new(profile.health.window),
            end_key: None,
            end: End { ticks: 0, reached: false, t_comp_s: None, aborted_s: None },
            open_end,
            end_search: EndSearch::default(),
            events_key: None,
            alarm_state: AlarmState::new(0),
            events: Vec::new(),
        };
        analysis.update(profile);
        analysis
    }

    /// Brings the analysis up to date with `profile`, recomputing only the stages whose
    /// parameters changed and those after them. The profile's sampling and topics are assumed
    /// unchanged (see [`needs_resample`]).
    pub fn update(&mut self, profile: &Profile) -> Changes {
        // A handle of its own, so that the T_comp search below can borrow the analysis.
        let ticks = Arc::clone(&self.ticks);
        let ticks = &*ticks;
        let dt = ticks.dt_s;
        let mut changes = Changes { vitals: vec![None; registry().len()], ..Default::default() };
        for (i, vital) in registry().iter().enumerate() {
            let cache = &mut self.vitals[i];
            if self.observability[i] != Observability::Observed {
                if cache.series.signal.len() != ticks.len() {
                    cache.series = VitalSeries {
                        signal: vec![None; ticks.len()],
                        event: vec![None; ticks.len()],
                        p: vec![None; ticks.len()],
                    };
                    changes.vitals[i] = Some(Stage::Signal);
                }
                continue;
            }
            let ctx = profile.context(*vital, dt);
            let mut dirty = false;
            for stage in [Stage::Signal, Stage::Event, Stage::Probability] {
                let slot = match stage {
                    Stage::Signal => 0,
                    Stage::Event => 1,
                    Stage::Probability => 2,
                };
                let key = StageKey::of(*vital, profile, dt, stage);
                if !dirty && cache.keys[slot].as_ref() == Some(&key) {
                    continue;
                }
                if !dirty {
                    changes.vitals[i] = Some(stage);
                }
                dirty = true;
                let s = &mut cache.series;
                match stage {
                    Stage::Signal => s.signal = vital.signal(&ctx, ticks),
                    Stage::Event => s.event = vital.event(&ctx, &s.signal),
                    Stage::Probability => s.p = vital.p_series(&ctx, &s.event),
                }
                cache.keys[slot] = Some(key);
            }
        }

        // P(suffering): the enabled, observed vitals with their weights.
        let combine_key = CombineKey::of(profile, |id, i| takes_part(profile, &self.observability, id, i));
        let vitals_changed = changes.vitals.iter().any(Option::is_some);
        let members = members(&self.vitals, &self.observability, profile);
        if vitals_changed || self.combine_key.as_ref() != Some(&combine_key) {
            let mode = profile.health.combine;
            self.p_suffering = (0..ticks.len()).map(|k| combined_at(mode, &members, k)).collect();
            self.warm_start = find_warm_start(ticks, &members, 0);
            self.p_complete = health::after_warm_up(&self.p_suffering, self.warm_start);
            self.combine_key = Some(combine_key);
            changes.health = true;
        }
        let h = &profile.health;
        let health_key = HealthKey::of(h);
        if changes.health || self.health_key.as_ref() != Some(&health_key) {
            // As `health::health` and `health::window_mean` compute them, keeping the sums'
            // state for `extend`.
            let (mut hs, mut ms) = (WindowSum::new(h.window), WindowSum::new(h.window));
            self.health_terms = health::EntropyTerm::new(h.log_base).series(&self.p_complete);
            self.health = (0..ticks.len()).map(|k| hs.push(&self.health_terms, k, |t| t)).collect();
            let w = h.window.max(1) as f64;
            self.window_mean_p =
                (0..ticks.len()).map(|k| ms.push(&self.p_complete, k, |v| v).map(|s| s / w)).collect();
            (self.health_sum, self.mean_sum) = (hs, ms);
            self.health_key = Some(health_key);
            changes.health = true;
        }
        if self.end_key != Some(EndRule::of(profile)) {
            self.end_search = EndSearch::default();
            let end = self.end_search.scan(ticks, EndRule::of(profile), self.open_end);
            changes.end = end != self.end;
            self.end = end;
            self.end_key = Some(EndRule::of(profile));
        }
        let events_key = EventsKey::of(h, self.end.ticks);
        if changes.health || vitals_changed || self.events_key.as_ref() != Some(&events_key) {
            let cut = cut_at(&members, self.end.ticks);
            (self.alarms, self.alarm_state, self.events) =
                alarms_and_events(h, dt, self.end.ticks, &self.health, &self.window_mean_p, &cut);
            self.events_key = Some(events_key);
            changes.events = true;
        }
        self.profile = profile.clone();
        changes
    }

    /// The analysis going on past T_comp (`open`), as a monitor runs it: the robot goes on
    /// after reaching its goal, and so do the series, the alarms and the adverse events; T_comp
    /// is still found and reported in [`Analysis::end`]. Ticks up to T_comp have the values of
    /// the analysis that ends there.
    pub fn with_open_end(mut self, open: bool) -> Self {
        if self.open_end != open {
            self.open_end = open;
            self.end_key = None;
            let profile = self.profile.clone();
            self.update(&profile);
        }
        self
    }

    /// Appends to the sampled inputs through `grow` (which only appends: ticks, scans, IMU
    /// samples, and sets the statuses, warnings and times of the last messages) and analyses the
    /// new ticks alone, to the same values as [`Analysis::new`] on all the ticks (see the module
    /// doc). The observability of each vital stays what it was when the analysis was made.
    ///
    /// The cost is that of the new ticks (each vital's window over them), not of the history,
    /// except for an adverse event under way, whose dominant vital is summed over its span.
    /// Ticks held elsewhere too (an [`Arc`] clone of [`Analysis::ticks`], a clone of the
    /// analysis) are copied first, once.
    pub fn extend(&mut self, grow: impl FnOnce(&mut Ticks)) -> Changes {
        let from = self.ticks.len();
        grow(Arc::make_mut(&mut self.ticks));
        let n = self.ticks.len();
        if n == from {
            // Most messages complete no tick: nothing to compute (T_comp's search, which a new
            // goal restarts, waits for the next tick, the first it could be found at).
            return Changes { vitals: vec![None; registry().len()], ..Default::default() };
        }
        let profile = self.profile.clone();
        if n < from {
            // Not an append: start again (the contract says this does not happen).
            let fresh = Analysis::ending(self.ticks.clone(), &profile, self.open_end);
            *self = fresh;
            return Changes {
                vitals: vec![Some(Stage::Signal); registry().len()],
                health: true,
                end: true,
                events: true,
            };
        }
        let ticks = &*self.ticks;
        let dt = ticks.dt_s;
        for (i, vital) in registry().iter().enumerate() {
            let s = &mut self.vitals[i].series;
            if self.observability[i] != Observability::Observed {
                for series in [&mut s.signal, &mut s.event, &mut s.p] {
                    series.resize(n, None);
                }
                continue;
            }
            let ctx = profile.context(*vital, dt);
            // The contracts say exactly n − from values; a vital that breaks them is cut or
            // padded rather than shifting every later tick.
            s.signal.truncate(from);
            s.signal.extend(vital.signal_from(&ctx, ticks, from));
            s.signal.resize(n, None);
            s.event.truncate(from);
            let new = vital.event_from(&ctx, &s.signal, &s.event);
            s.event.extend(new);
            s.event.resize(n, None);
            s.p.truncate(from);
            s.p.extend(vital.p_series(&ctx, &s.event[from..]));
        }
        let members = members(&self.vitals, &self.observability, &profile);
        if self.warm_start.is_none() {
            self.warm_start = find_warm_start(ticks, &members, from);
        }
        let h = &profile.health;
        let w = h.window.max(1) as f64;
        let term = health::EntropyTerm::new(h.log_base);
        for k in from..n {
            self.p_suffering.push(combined_at(h.combine, &members, k));
            self.p_complete.push(health::after_warm_up_at(&self.p_suffering, self.warm_start, k));
            self.health_terms.push(self.p_complete[k].map(|p| term.of(p)));
            self.health.push(self.health_sum.push(&self.health_terms, k, |t| t));
            self.window_mean_p.push(self.mean_sum.push(&self.p_complete, k, |v| v).map(|s| s / w));
        }
        let old_n = self.end.ticks;
        let end = self.end_search.scan(ticks, EndRule::of(&profile), self.open_end);
        let end_moved = end != self.end;
        self.end = end;
        let new_n = end.ticks;
        let members = cut_at(&members, new_n);
        let old_events = self.events.len();
        if new_n < old_n || self.alarms.len() != old_n {
            (self.alarms, self.alarm_state, self.events) =
                alarms_and_events(h, dt, new_n, &self.health, &self.window_mean_p, &members);
        } else if new_n > old_n {
            let on: Vec<(&str, &[Option<f64>])> = members.iter().map(|(id, _, p)| (*id, *p)).collect();
            self.alarms.extend(alarm::extend(
                &mut self.alarm_state,
                h,
                dt,
                old_n,
                &self.health[..new_n],
                &self.window_mean_p[..new_n],
                &on,
            ));
            // Only an event that reached the last tick can grow: find the events again from its
            // start (or from the new ticks), with the W − 1 ticks before for its dominant vital.
            let rescan = match self.events.last() {
                Some(e) if e.end_tick + 1 >= old_n => e.start_tick,
                _ => old_n,
            };
            self.events.retain(|e| e.start_tick < rescan);
            let s0 = rescan.saturating_sub(h.window.max(1) - 1);
            let cut: Vec<health::Member<'_>> = members.iter().map(|(id, w, p)| (*id, *w, &p[s0..])).collect();
            let found =
                health::adverse_events(&self.alarms[s0..new_n], &self.health[s0..new_n], dt, h.window, &cut);
            for mut e in found.into_iter().filter(|e| e.start_tick + s0 >= rescan) {
                e.start_tick += s0;
                e.end_tick += s0;
                e.start_s = e.start_tick as f64 * dt;
                e.end_s = e.end_tick as f64 * dt;
                self.events.push(e);
            }
        }
        self.events_key = Some(EventsKey::of(h, new_n));
        Changes {
            vitals: vec![Some(Stage::Signal); registry().len()],
            health: true,
            end: end_moved,
            events: self.events.len() != old_events || new_n > old_n,
        }
    }

    /// The sampled inputs.
    pub fn ticks(&self) -> &Arc<Ticks> {
        &self.ticks
    }

    /// The profile the analysis is up to date with.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Ticks analysed: up to T_comp, or to the end of the recording.
    pub fn len(&self) -> usize {
        self.end.ticks
    }

    /// Whether no tick was analysed.
    pub fn is_empty(&self) -> bool {
        self.end.ticks == 0
    }

    /// Where the analysis ends.
    pub fn end(&self) -> End {
        self.end
    }

    /// Whether vital `i` (registry order) is observed, and if not why.
    pub fn observability(&self, i: usize) -> &Observability {
        &self.observability[i]
    }

    /// Vital `i`'s series, up to the end of the analysis.
    pub fn vital(&self, i: usize) -> VitalView<'_> {
        let n = self.end.ticks;
        let s = &self.vitals[i].series;
        VitalView { signal: &s.signal[..n], event: &s.event[..n], p: &s.p[..n] }
    }

    /// P(suffering) per tick, up to the end of the analysis.
    pub fn p_suffering(&self) -> &[Option<f64>] {
        &self.p_suffering[..self.end.ticks]
    }

    /// Health per tick, up to the end of the analysis.
    pub fn health(&self) -> &[Option<f64>] {
        &self.health[..self.end.ticks]
    }

    /// The mean P(suffering) of each tick's health window, where the health is defined: what
    /// `health.alarm_p_above` is compared with.
    pub fn window_mean_p(&self) -> &[Option<f64>] {
        &self.window_mean_p[..self.end.ticks]
    }

    /// The alarm rule that holds at each tick, if any.
    pub fn alarms(&self) -> &[Option<AlarmRule>] {
        &self.alarms
    }

    /// The adverse events.
    pub fn adverse_events(&self) -> &[AdverseEvent] {
        &self.events
    }
}

/// One vital's series, cut at the end of the analysis.
#[derive(Debug, Clone, Copy)]
pub struct VitalView<'a> {
    /// Stage 1.
    pub signal: &'a [Option<f64>],
    /// Stage 2.
    pub event: &'a [Option<f64>],
    /// Stage 3.
    pub p: &'a [Option<f64>],
}

impl<'a> VitalView<'a> {
    /// The series of `stage`.
    pub fn stage(self, stage: Stage) -> &'a [Option<f64>] {
        match stage {
            Stage::Signal => self.signal,
            Stage::Event => self.event,
            Stage::Probability => self.p,
        }
    }
}

/// A scalar series of an analysis, named by what it is rather than by where it is drawn: one
/// stage of one vital (registry index), the combined P(suffering), or the health.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SeriesKey {
    /// A vital's stage.
    Vital {
        /// The vital's index in [`crate::vitals::registry`].
        index: usize,
        /// The stage.
        stage: Stage,
    },
    /// P(suffering), the vitals combined.
    PSuffering,
    /// The health.
    Health,
}

impl SeriesKey {
    /// The values of this series in `analysis`, one per analysed tick.
    pub fn values(self, analysis: &Analysis) -> &[Option<f64>] {
        match self {
            Self::Vital { index, stage } => analysis.vital(index).stage(stage),
            Self::PSuffering => analysis.p_suffering(),
            Self::Health => analysis.health(),
        }
    }
}

/// Why [`analyze_file`] gave no analysis: the recording could not be opened, or opened but
/// gave no ticks. The inner error is shown in the message rather than as a source, so that a
/// chain printer (`{:#}`) names each cause once.
#[derive(Debug, thiserror::Error)]
pub enum AnalyseError {
    /// Opening failed: no such file, not a recording, a header that cannot be read.
    #[error("opening the recording: {0}")]
    Open(crate::recording::RecordingError),
    /// Reading the messages onto the tick grid failed.
    #[error("sampling the recording: {0}")]
    Sample(crate::sampling::SamplingError),
}

/// Opens the recording at `path`, samples it under `profile` and analyses it: what every
/// command starts with. `progress` gets the fraction read.
pub fn analyze_file(
    path: &std::path::Path,
    profile: &Profile,
    progress: &mut dyn FnMut(f64),
) -> Result<(crate::recording::RecordingInfo, Analysis), AnalyseError> {
    let (info, sampled) = open_and_sample(path, profile, progress)?;
    let ticks = sampled.map_err(AnalyseError::Sample)?;
    Ok((info, Analysis::new(Arc::new(ticks), profile)))
}

/// [`analyze_file`], except that a recording with nothing on the topics the profile maps gives
/// an analysis of no ticks (every vital unobserved, each input saying why) instead of an error:
/// what the tuning window opens on, so that the mapping can be mended in its panel.
pub fn analyze_file_or_empty(
    path: &std::path::Path,
    profile: &Profile,
    progress: &mut dyn FnMut(f64),
) -> Result<(crate::recording::RecordingInfo, Analysis), AnalyseError> {
    let (info, sampled) = open_and_sample(path, profile, progress)?;
    let ticks = match sampled {
        Ok(ticks) => ticks,
        Err(crate::sampling::SamplingError::Empty { .. }) => Ticks {
            start_ns: info.start_ns.unwrap_or(0),
            dt_s: 1.0 / profile.sampling.rate_hz,
            inputs: crate::sampling::input_statuses(&info, profile),
            ..Default::default()
        },
        Err(e) => return Err(AnalyseError::Sample(e)),
    };
    Ok((info, Analysis::new(Arc::new(ticks), profile)))
}

/// Opens `path` and samples it under `profile`: what the recording holds, and its ticks or why
/// it gave none (an error opening it is the caller's at once).
fn open_and_sample(
    path: &std::path::Path,
    profile: &Profile,
    progress: &mut dyn FnMut(f64),
) -> Result<(crate::recording::RecordingInfo, Result<Ticks, crate::sampling::SamplingError>), AnalyseError> {
    let mut recording = crate::recording::open(path).map_err(AnalyseError::Open)?;
    let sampled = crate::sampling::sample(recording.as_mut(), profile, progress);
    Ok((recording.info().clone(), sampled))
}

/// The vitals that take part in the health under `profile` (enabled and observed): id, weight
/// and P series, in registry order. Shared by the whole analysis and the ticks a live one adds.
fn members<'a>(
    vitals: &'a [VitalCache],
    observability: &[Observability],
    profile: &Profile,
) -> Vec<(&'static str, f64, &'a [Option<f64>])> {
    registry()
        .iter()
        .enumerate()
        .filter(|(i, v)| takes_part(profile, observability, v.id(), *i))
        .map(|(i, v)| (v.id(), profile.weight(v.id()), vitals[i].series.p.as_slice()))
        .collect()
}

/// Whether vital `id` (registry index `i`) takes part in the health: enabled and observed.
fn takes_part(profile: &Profile, observability: &[Observability], id: &str, i: usize) -> bool {
    profile.enabled(id) && observability[i] == Observability::Observed
}

/// `members` with their P series cut to the first `n` ticks.
fn cut_at<'a>(members: &[health::Member<'a>], n: usize) -> Vec<health::Member<'a>> {
    members.iter().map(|(id, w, p)| (*id, *w, &p[..n])).collect()
}

/// P(suffering) at tick `k`: the members' P there, combined by `mode`.
fn combined_at(mode: health::Combine, members: &[health::Member<'_>], k: usize) -> Option<f64> {
    health::combine(mode, members.iter().filter_map(|(_, w, p)| p[k].map(|p| (*w, p))))
}

/// The alarm at each of the first `n` ticks (the end of the analysis) and the adverse events,
/// with the alarm's state after the last, for [`Analysis::extend`]; `members` are cut at `n`.
fn alarms_and_events(
    h: &HealthSettings,
    dt_s: f64,
    n: usize,
    health: &[Option<f64>],
    window_mean_p: &[Option<f64>],
    members: &[health::Member<'_>],
) -> (Vec<Option<AlarmRule>>, AlarmState, Vec<AdverseEvent>) {
    let on: Vec<(&str, &[Option<f64>])> = members.iter().map(|(id, _, p)| (*id, *p)).collect();
    let (alarms, state) = alarm::series(h, dt_s, &health[..n], &window_mean_p[..n], &on);
    let events = health::adverse_events(&alarms, &health[..n], dt_s, h.window, members);
    (alarms, state, events)
}

/// The first tick from `from` on that ends the health's warm-up ([`health::ends_warm_up`]):
/// every member vital whose inputs are all heard by then has a P.
fn find_warm_start(
    ticks: &Ticks,
    members: &[(&'static str, f64, &[Option<f64>])],
    from: usize,
) -> Option<usize> {
    let vitals: Vec<Option<&dyn Vital>> = members.iter().map(|(id, _, _)| crate::vitals::by_id(id)).collect();
    (from..ticks.len()).find(|&k| {
        let heard: Vec<(&[Option<f64>], bool)> = members
            .iter()
            .zip(&vitals)
            .map(|((_, _, p), v)| (*p, v.is_some_and(|v| v.inputs().iter().all(|i| ticks.heard(*i, k)))))
            .collect();
        health::ends_warm_up(&heard, k)
    })
}
