//! Unit tests of the fit's algebra and rules.

use super::curve::*;
use super::events::*;

use super::*;

#[test]
fn timestamps_are_utc_civil_dates() {
    let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_750_000_000);
    assert_eq!(utc_timestamp(t), "2025-06-15T15:06:40Z");
    assert_eq!(utc_timestamp(std::time::UNIX_EPOCH), "1970-01-01T00:00:00Z");
}

fn husky() -> Profile {
    Profile::built_in("husky").unwrap()
}

/// P of vital `id` at the raw event `e` under `constants` on the husky profile.
fn p_with(id: &str, constants: &[(&str, f64)], e: f64) -> f64 {
    let v = vitals::by_id(id).unwrap();
    let p = with_constants(&husky(), v, constants);
    v.p_suffering(&p.context(v, 1.0), e)
}

/// `n` events spread evenly over [lo, hi].
fn spread(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect()
}

#[test]
fn rounding_keeps_four_digits_in_the_asked_direction() {
    assert_eq!(round4(1.23456, Round::Nearest), 1.235);
    assert_eq!(round4(1.23441, Round::Up), 1.235);
    assert_eq!(round4(-1.23449, Round::Up), -1.235);
    assert_eq!(round4(1.23459, Round::Down), 1.234);
    assert_eq!(round4(0.000123456, Round::Down), 0.0001234);
    // Values already on four digits do not move by a last-place hair.
    assert_eq!(round4(0.2, Round::Up), 0.2);
    assert_eq!(round4(2.5, Round::Down), 2.5);
    assert_eq!(round4(0.0, Round::Up), 0.0);
}

#[test]
fn logistic_constants_put_p_half_at_the_half_point_and_the_quantile_below_the_target() {
    for (x_b, x_q, t) in [(1.5, 1.2, 0.05), (1.259, 1.13, 0.05), (0.3, 0.0, 0.01), (5.0, 4.99, 0.2)] {
        let c = constants(vitals::by_id("laser_noise").unwrap(), &husky(), x_b, x_q, t);
        assert!((p_with("laser_noise", &c, x_b) - 0.5).abs() < 1e-3, "{x_b} {x_q} {c:?}");
        let a = c.iter().find(|(k, _)| *k == "a").unwrap().1;
        // Within the allowed steepness the target is met exactly, rounding included.
        if a < 100.0 {
            assert!(p_with("laser_noise", &c, x_q) <= t + 1e-12, "{x_b} {x_q} {c:?}");
        }
        // Never gentler than the base's curve.
        assert!(a >= 5.0, "{c:?}");
    }
    // Goal progress: the event is oriented (−e), a stays negative and b is −x_b.
    let c = constants(vitals::by_id("goal_progress").unwrap(), &husky(), -0.2, -0.5, 0.05);
    assert!(c.iter().any(|(k, v)| *k == "a" && *v < 0.0) && c.contains(&("b", 0.2)), "{c:?}");
    assert!((p_with("goal_progress", &c, 0.2) - 0.5).abs() < 1e-9);
    assert!(p_with("goal_progress", &c, 0.5) <= 0.05 + 1e-12);
}

#[test]
fn jerk_constants_put_p_half_at_the_half_point_and_the_quantile_below_the_target() {
    let v = vitals::by_id("jerk").unwrap();
    // The first keeps σ₁ (σ₂ alone meets the target), the others need both.
    assert_eq!(constants(v, &husky(), 3.0, 1.0, 0.05).len(), 2);
    for (x_b, x_q) in [(3.0, 0.5), (3.0, 1.0), (0.5, 0.05), (0.5, 0.4), (7.355, 3.009)] {
        let c = constants(v, &husky(), x_b, x_q, 0.05);
        for e in [x_b, -x_b] {
            assert!((p_with("jerk", &c, e) - 0.5).abs() < 2e-3, "{x_b} {x_q} {c:?}");
        }
        assert!(p_with("jerk", &c, x_q) <= 0.05 + 1e-12, "{x_b} {x_q} {c:?}");
        assert!(p_with("jerk", &c, -x_q) <= 0.05 + 1e-12, "{x_b} {x_q} {c:?}");
    }
    let kept = constants(v, &husky(), 3.0, 0.5, 0.05);
    assert!(kept.iter().all(|(k, _)| *k == "sigma2"), "{kept:?}");
    // The sign of σ₂ (which has no effect) stays the base's.
    assert!(kept[0].1 < 0.0);
}

#[test]
fn localisation_gain_puts_p_half_at_the_half_point_unless_the_quantile_forbids() {
    let v = vitals::by_id("localisation").unwrap();
    assert_eq!(constants(v, &husky(), 2.5, 0.0, 0.05), vec![("gain_per_s", 0.2)]);
    // Drift of 1 s at the quantile: the gain falls to t / x_q, P = 0.5 only later.
    let c = constants(v, &husky(), 2.5, 1.0, 0.05);
    assert_eq!(c, vec![("gain_per_s", 0.05)]);
    assert!(p_with("localisation", &c, 1.0) <= 0.05 + 1e-12);
}

#[test]
fn the_nominal_rule_sets_the_half_point_a_margin_beyond_a_high_quantile_of_the_events() {
    let options = FitOptions::default();
    // A noisier laser: σ between 0.8 and 1.2 in normal operation.
    let events = spread(0.8, 1.2, 101);
    let v = vitals::by_id("laser_noise").unwrap();
    let f = fit_events(v, &husky(), &events, &[], &options).unwrap();
    assert!((f.x_q - 1.18).abs() < 1e-9 && (f.x_med - 1.0).abs() < 1e-9 && f.x_hi == 1.2, "{f:?}");
    // The 99th percentile of 101 evenly spread events: 0.8 + 0.4 · 0.99.
    assert!((f.x_top - 1.196).abs() < 1e-9, "{f:?}");
    // The min gap of 0.1 is above margin · (x_top − x_med) = 0.098.
    assert!((f.x_b - 1.296).abs() < 1e-9, "{f:?}");
    assert!(!f.by_separation);
    assert!((p_with("laser_noise", &f.constants, 1.296) - 0.5).abs() < 1e-3);
    assert!(p_with("laser_noise", &f.constants, f.x_q) <= 0.05 + 1e-12);
    let profile = with_constants(&husky(), v, &f.constants);
    assert!((v.curve().half_point(&profile.context(v, 1.0)).unwrap() - 1.296).abs() < 1e-3);

    // A tight distribution: the min gap sets the distance, from 0.95 + 0.05 · 0.99.
    let events = spread(0.95, 1.0, 50);
    let f = fit_events(v, &husky(), &events, &[], &options).unwrap();
    assert!((f.x_b - 1.0995).abs() < 1e-9, "{f:?}");

    // A slower robot approaching at 0.6 of the husky's speed: P = 0.5 at an approach of 0.5.
    let g = vitals::by_id("goal_progress").unwrap();
    let events = spread(0.6, 0.7, 60);
    let f = fit_events(g, &husky(), &events, &[], &options).unwrap();
    // Oriented: −0.7 … −0.6; the 99th percentile −0.601, then the min gap of 0.1.
    assert!((f.x_hi + 0.6).abs() < 1e-9 && (f.x_b + 0.501).abs() < 1e-9, "{f:?}");
    assert!(f.constants.contains(&("b", 0.501)), "{f:?}");
    assert!(p_with("goal_progress", &f.constants, 0.0) > 0.99, "a stop is now suffering");
    let above = events.iter().filter(|e| p_with("goal_progress", &f.constants, **e) > 0.05 + 1e-12).count();
    assert!(above <= 3, "{above} of 60 nominal events above the target");

    // Jerk: |e| is what counts, whichever the sign of the jolt.
    let j = vitals::by_id("jerk").unwrap();
    let events: Vec<f64> = spread(-2.0, 2.0, 81);
    let f = fit_events(j, &husky(), &events, &[], &options).unwrap();
    assert!(f.x_hi == 2.0 && (f.x_b - 2.5).abs() < 1e-9, "{f:?}");
    for e in [-2.5, 2.5] {
        assert!((p_with("jerk", &f.constants, e) - 0.5).abs() < 2e-3, "{f:?}");
    }
    assert!(p_with("jerk", &f.constants, f.x_q) <= 0.05 + 1e-12);
}

#[test]
fn one_outlier_tick_does_not_carry_the_half_point_with_it() {
    let options = FitOptions::default();
    let v = vitals::by_id("laser_noise").unwrap();
    let clean = spread(0.8, 1.0, 100);
    let mut with_outlier = clean.clone();
    with_outlier.push(5.0);
    let a = fit_events(v, &husky(), &clean, &[], &options).unwrap();
    let b = fit_events(v, &husky(), &with_outlier, &[], &options).unwrap();
    assert_eq!(b.x_hi, 5.0);
    // The largest event moved by 4; the half point by less than a hundredth.
    assert!((a.x_b - b.x_b).abs() < 0.01, "{a:?}\n{b:?}");
    assert!(b.x_b < 1.2, "{b:?}");
    // The outlier itself alarms, as a single odd tick should.
    assert!(p_with("laser_noise", &b.constants, 5.0) > 0.5);
}

#[test]
fn leave_one_run_out_false_alarms_score_each_run_on_a_fit_made_without_it() {
    let options = FitOptions::default();
    let v = vitals::by_id("laser_noise").unwrap();
    // Three quiet runs and one noisier one: fitted without the noisy run, its events are
    // above the half point the quiet runs give; fitted without a quiet run, the noisy run
    // keeps the half point high, so the quiet runs do not alarm.
    let quiet = spread(0.8, 1.0, 50);
    let noisy = spread(1.3, 1.5, 50);
    let runs = vec![quiet.clone(), quiet.clone(), quiet, noisy.clone()];
    let fold = |_: usize| Fold { profile: husky(), per_run: runs.clone(), degraded: Vec::new() };
    let loo = leave_one_run_out_false_alarms(v, runs.len(), &fold, &options).unwrap();
    // Independently: the half point from the three quiet runs, and the noisy run's P under it.
    let others: Vec<f64> = runs[..3].concat();
    let f = fit_events(v, &husky(), &others, &[], &options).unwrap();
    let noisy_alarms = noisy.iter().filter(|e| p_with("laser_noise", &f.constants, **e) >= 0.5).count();
    assert_eq!(noisy_alarms, 50);
    assert!((loo - 50.0 / 200.0).abs() < 1e-12, "{loo}");
    // In sample, the fit on all four runs raises no alarm at all.
    let all = runs.concat();
    let f = fit_events(v, &husky(), &all, &[], &options).unwrap();
    assert_eq!(all.iter().filter(|e| p_with("laser_noise", &f.constants, **e) >= 0.5).count(), 0);
    let one = |_: usize| Fold { profile: husky(), per_run: runs[..1].to_vec(), degraded: Vec::new() };
    assert!(leave_one_run_out_false_alarms(v, 1, &one, &options).is_none());
}

#[test]
fn a_robot_that_never_stalls_or_drifts_keeps_the_papers_velocity_and_localisation_curves() {
    let options = FitOptions::default();
    let zeros = vec![0.0; 100];
    let f = fit_events(vitals::by_id("velocity").unwrap(), &husky(), &zeros, &[], &options).unwrap();
    assert_eq!(f.constants, vec![("a", 1.5), ("b", 2.5)]);
    let f = fit_events(vitals::by_id("localisation").unwrap(), &husky(), &zeros, &[], &options).unwrap();
    assert_eq!(f.constants, vec![("gain_per_s", 0.2)]);
    assert!(fit_events(vitals::by_id("velocity").unwrap(), &husky(), &[], &[], &options).is_none());
}

#[test]
fn degraded_events_move_the_half_point_only_where_that_separates_better() {
    let options = FitOptions::default();
    let v = vitals::by_id("laser_noise").unwrap();
    let nominal = spread(0.8, 1.0, 100);
    // Faults at 1.05–1.25: the nominal rule's 1.098 misses a quarter of them.
    let degraded = spread(1.05, 1.25, 40);
    let f = fit_events(v, &husky(), &nominal, &degraded, &options).unwrap();
    assert!(f.by_separation, "{f:?}");
    assert!(f.x_b > f.x_q && f.x_b <= 1.05 + 1e-9, "{f:?}");
    assert!(degraded.iter().all(|e| p_with("laser_noise", &f.constants, *e) >= 0.5 - 1e-3));
    // Normal operation still sits low: the nominal condition is a constraint of the search.
    assert!(p_with("laser_noise", &f.constants, f.x_q) <= 0.05 + 1e-12, "{f:?}");

    // Faults the rule already separates perfectly: nothing to gain, the rule's point stays.
    let degraded = spread(1.5, 2.0, 40);
    let f = fit_events(v, &husky(), &nominal, &degraded, &options).unwrap();
    // (The rule's point: the 99th percentile 0.998 plus the min gap.)
    assert!(!f.by_separation && (f.x_b - 1.098).abs() < 1e-9, "{f:?}");

    // Faults a hair above the nominal quantile: reaching them would need a curve steeper
    // than allowed, which would lift P on every normal tick, so they are not chased.
    let degraded = vec![0.9905; 40];
    let f = fit_events(v, &husky(), &nominal, &degraded, &options).unwrap();
    assert!(!f.by_separation, "{f:?}");
}

#[test]
fn options_out_of_range_are_refused_with_their_name() {
    let bad = |o: FitOptions| o.validate().unwrap_err().to_string();
    assert!(bad(FitOptions { quantile: 1.0, ..Default::default() }).contains("quantile"));
    assert!(bad(FitOptions { quantile: 0.3, ..Default::default() }).contains("quantile"));
    assert!(bad(FitOptions { target_p: 0.5, ..Default::default() }).contains("target P"));
    assert!(bad(FitOptions { margin: f64::NAN, ..Default::default() }).contains("margin"));
    assert!(bad(FitOptions { half_quantile: 0.9, ..Default::default() }).contains("half quantile"));
    assert!(bad(FitOptions { vitals: vec!["pulse".into()], ..Default::default() }).contains("pulse"));
    assert!(FitOptions::default().validate().is_ok());
}
