//! From a robot's first bag to its own profile: `--topic ROLE=NAME` on every command that takes
//! a profile gives what an edited profile gives; `inspect --write-profile` maps each role as the
//! suggestion rules say (one odometry topic never fills both odometry roles) with the choice and
//! the alternatives as comments; and in the tuning window a role's topic is picked from the
//! recording's topics, after which the vitals that need it are observed.

use std::path::{Path, PathBuf};
use std::process::Command;

use robot_vitals::profile::Profile;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
}

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(name)
}

fn jackal() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/jackal_imu_odom.bag");
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("skipping: {} is absent (the shared data folder)", p.display());
        None
    }
}

fn run(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let out = bin().args(args).output().expect("run the binary");
    if !out.status.success() {
        eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    }
    out
}

/// The husky profile with no scan mapped, saved as a file: what `--topic scan=none` must equal.
fn husky_without_scan(dir: &Path) -> PathBuf {
    let mut p = Profile::built_in("husky").expect("husky");
    p.topics.scan = None;
    let path = dir.join("husky_no_scan.yaml");
    p.save(&path, &[]).expect("save");
    path
}

/// Runs `args` twice: with `--topic scan=none` over the built-in husky (writing `a`), and with
/// the edited profile after `profile_flag` (writing `b`); both must succeed.
fn twice(args: &[&std::ffi::OsStr], profile_flag: &str, edited: &Path, a: &Path, b: &Path) {
    let with = |extra: Vec<&std::ffi::OsStr>, out: &Path| {
        let mut all = args.to_vec();
        all.extend(extra);
        all.extend(["--out".as_ref(), out.as_os_str()]);
        assert!(run(&all).status.success(), "{all:?}");
    };
    let husky: Vec<&std::ffi::OsStr> =
        if profile_flag == "--base" { vec!["--base".as_ref(), "husky".as_ref()] } else { vec![] };
    with([husky, vec!["--topic".as_ref(), "scan=none".as_ref()]].concat(), a);
    with(vec![profile_flag.as_ref(), edited.as_os_str()], b);
}

#[test]
fn topic_overrides_give_what_an_edited_profile_gives_on_analyze_batch_fit_and_replay() {
    let dir = tempfile::tempdir().expect("tempdir");
    let edited = husky_without_scan(dir.path());
    let rec = sample("laser_noise.mcap");
    let (a, b) = (dir.path().join("override.csv"), dir.path().join("edited.csv"));
    twice(&["analyze".as_ref(), rec.as_os_str()], "-p", &edited, &a, &b);
    let (ta, tb) = (std::fs::read_to_string(&a).expect("csv"), std::fs::read_to_string(&b).expect("csv"));
    assert_eq!(ta, tb, "analyze --topic scan=none differs from a profile without the scan");
    // And it did something: with the scan the laser noise column is filled.
    let c = dir.path().join("husky.csv");
    assert!(run(&["analyze".as_ref(), rec.as_os_str(), "--out".as_ref(), c.as_os_str()]).status.success());
    assert_ne!(std::fs::read_to_string(&c).expect("csv"), ta);

    // batch over the sample folder.
    let samples = sample("");
    let (a, b) = (dir.path().join("batch_override.csv"), dir.path().join("batch_edited.csv"));
    twice(&["batch".as_ref(), samples.as_os_str()], "-p", &edited, &a, &b);
    assert_eq!(std::fs::read_to_string(&a).expect("csv"), std::fs::read_to_string(&b).expect("csv"));

    // fit from the nominal sample: the same constants (the header names its sources).
    let nominal = sample("nominal.mcap");
    let (a, b) = (dir.path().join("fit_override.yaml"), dir.path().join("fit_edited.yaml"));
    twice(&["fit".as_ref(), nominal.as_os_str()], "--base", &edited, &a, &b);
    let body = |p: &Path| -> String {
        std::fs::read_to_string(p)
            .expect("yaml")
            .lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let (pa, pb) =
        (Profile::from_yaml(&body(&a), &a).expect("a"), Profile::from_yaml(&body(&b), &b).expect("b"));
    assert_eq!(pa, pb);

    // replay to a file: the same entities, so laser noise is unobserved in both.
    let (a, b) = (dir.path().join("override.rrd"), dir.path().join("edited.rrd"));
    let replay = |extra: &[&std::ffi::OsStr], out: &Path| {
        let mut args: Vec<&std::ffi::OsStr> = vec!["replay".as_ref(), rec.as_os_str()];
        args.extend_from_slice(extra);
        args.extend(["--save".as_ref(), out.as_os_str()]);
        run(&args)
    };
    if replay(&["--topic".as_ref(), "scan=none".as_ref()], &a).status.code() == Some(2)
        && String::from_utf8_lossy(&replay(&[], &a).stderr).contains("unrecognized subcommand")
    {
        eprintln!("skipping replay: built without the viz feature");
        return;
    }
    assert!(replay(&["--topic".as_ref(), "scan=none".as_ref()], &a).status.success());
    assert!(replay(&["-p".as_ref(), edited.as_os_str()], &b).status.success());
    let Ok(rerun) = which_rerun() else {
        robot_vitals::testkit::missing_tool("the rrd comparison: no rerun CLI");
        return;
    };
    let entities = |p: &Path| -> Vec<String> {
        let out = Command::new(&rerun).args(["rrd", "print"]).arg(p).output().expect("rerun rrd print");
        let mut e: Vec<String> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split(" - ").nth(1).map(str::to_owned))
            .filter(|p| p.starts_with("/vitals") || p.starts_with("/health") || p.starts_with("/world"))
            .collect();
        e.sort();
        e.dedup();
        e
    };
    let (ea, eb) = (entities(&a), entities(&b));
    assert!(ea.iter().any(|e| e == "/vitals/laser_noise/unobserved"), "{ea:?}");
    assert_eq!(ea, eb);
}

fn which_rerun() -> Result<PathBuf, ()> {
    let venv = std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/robot-vitals/venv/bin/rerun"));
    if let Some(v) = venv.filter(|v| v.is_file()) {
        return Ok(v);
    }
    let ok = Command::new("rerun").arg("--version").output().is_ok_and(|o| o.status.success());
    if ok { Ok(PathBuf::from("rerun")) } else { Err(()) }
}

#[test]
fn bad_topic_overrides_are_usage_errors_that_list_what_would_do() {
    let rec = sample("stuck.mcap");
    let out = bin().arg("analyze").arg(&rec).args(["--topic", "lidar=/scan"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no role `lidar`") && err.contains("ekf_odometry, raw_odometry, imu, scan, goal"),
        "{err}"
    );

    let out = bin().arg("analyze").arg(&rec).args(["--topic", "imu=/imu/nope"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/imu/nope") && err.contains("its topics that imu takes: /imu/data"), "{err}");

    let out = bin()
        .arg("analyze")
        .arg(&rec)
        .args(["--topic", "raw_odometry=/odometry/filtered"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fills both ekf_odometry and raw_odometry"), "{err}");

    let out = bin().args(["simulate", "--topic", "imu=/imu"]).arg("/tmp/never.mcap").output().expect("run");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn write_profile_on_the_jackal_bag_maps_one_odometry_topic_once_and_says_why() {
    let Some(bag) = jackal() else { return };
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("jackal.yaml");
    let o = run(&[
        "inspect".as_ref(),
        bag.as_os_str(),
        "-p".as_ref(),
        "turtlebot".as_ref(),
        "--write-profile".as_ref(),
        out.as_os_str(),
    ]);
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    println!("{stdout}");
    assert!(stdout.contains("try topics.imu: /imu/data"), "{stdout}");
    let text = std::fs::read_to_string(&out).expect("written");
    println!("{text}");
    let written = Profile::load(out.to_str().expect("utf-8")).expect("loads").0;
    assert_eq!(written.topics.ekf_odometry.as_deref(), Some("/jackal_velocity_controller/odom"));
    assert_eq!(written.topics.raw_odometry, None, "one topic must not fill both odometry roles");
    assert_eq!(written.topics.imu.as_deref(), Some("/imu/data"));
    assert_eq!((written.topics.scan.as_ref(), written.topics.goal.as_ref()), (None, None));
    let turtlebot = Profile::built_in("turtlebot").expect("turtlebot");
    assert_eq!(written.robot, turtlebot.robot, "robot name and speeds stay the profile's");
    // The header says where it came from; the comments say why and list the alternatives.
    assert!(
        text.lines().next().is_some_and(|l| l.starts_with('#') && l.contains("jackal_imu_odom.bag")),
        "{text}"
    );
    let raw_note =
        text.lines().take_while(|l| !l.trim_start().starts_with("raw_odometry:")).collect::<Vec<_>>();
    let raw_note = raw_note.iter().rev().take(2).copied().collect::<Vec<_>>().join("\n");
    assert!(raw_note.contains("identically zero"), "{raw_note}");
    assert!(raw_note.contains("alternatives: /jackal_velocity_controller/odom"), "{raw_note}");
    assert!(text.contains("# no sensor_msgs/LaserScan topic in the recording"), "{text}");

    // analyze with it: jerk and velocity observed, localisation not, for want of a second odometry.
    let o = run(&["analyze".as_ref(), bag.as_os_str(), "-p".as_ref(), out.as_os_str()]);
    assert!(o.status.success());
    let summary = String::from_utf8_lossy(&o.stdout);
    println!("{summary}");
    let line = |id: &str| summary.lines().find(|l| l.trim_start().starts_with(id)).unwrap_or("").to_owned();
    assert!(line("jerk").contains("mean P"), "{summary}");
    assert!(line("velocity").contains("mean P"), "{summary}");
    assert!(line("localisation").contains("unobserved (raw_odometry"), "{summary}");

    // It does not overwrite without --force.
    let o = bin()
        .arg("inspect")
        .arg(&bag)
        .args(["-p", "turtlebot", "--write-profile"])
        .arg(&out)
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    let o = run(&[
        "inspect".as_ref(),
        bag.as_os_str(),
        "-p".as_ref(),
        "turtlebot".as_ref(),
        "--write-profile".as_ref(),
        out.as_os_str(),
        "--force".as_ref(),
    ]);
    assert!(o.status.success());
}

#[cfg(feature = "gui")]
mod window {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable as _;
    use rerun::external::egui;
    use robot_vitals::analysis::Observability;
    use robot_vitals::app::panel::{self, PanelState};
    use robot_vitals::app::tuner::{Tuner, ViewerSink};

    struct Null;
    impl ViewerSink for Null {
        fn replace(&mut self, _: Vec<(String, rerun::log::Chunk)>) {}
        fn drop_entities(&mut self, _: &[String]) {}
        fn seek(&mut self, _: &'static str, _: i64) {}
    }

    struct State {
        tuner: Tuner,
        panel: PanelState,
    }

    fn run_panel(ui: &mut egui::Ui, s: &mut State) {
        for action in panel::show(ui, &mut s.tuner, &mut s.panel) {
            s.tuner.act(action, &mut Null).expect("act");
        }
    }

    fn wait_for_reread(harness: &mut Harness<'_, State>) {
        let started = std::time::Instant::now();
        while harness.state().tuner.resampling().is_some() {
            assert!(started.elapsed().as_secs() < 60, "the re-read never finished");
            harness.state_mut().tuner.poll(&mut Null).expect("poll");
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        harness.run();
    }

    fn observed(tuner: &Tuner, id: &str) -> bool {
        let i = robot_vitals::vitals::REGISTRY.iter().position(|v| v.id() == id).expect("vital");
        *tuner.analysis().observability(i) == Observability::Observed
    }

    #[test]
    fn picking_a_topic_in_the_panel_rereads_and_the_vitals_that_need_it_are_observed() {
        let Some(bag) = jackal() else { return };
        // The TurtleBot profile maps none of the Jackal's topics: the window still opens.
        let tuner = Tuner::load(&bag, "turtlebot", &mut |_| {}).expect("opens with nothing mapped");
        assert!(!observed(&tuner, "jerk") && !observed(&tuner, "velocity"));
        let mut harness = Harness::builder()
            .with_size(egui::vec2(460.0, 3200.0))
            .build_ui_state(run_panel, State { tuner, panel: PanelState::default() });
        harness.run();
        assert!(harness.query_by_label("use the suggested topics").is_some());

        // The imu role's drop-down lists the recording's IMU topic; picking it re-reads.
        harness.get_by_label("imu").click();
        harness.run();
        harness.get_by_label("/imu/data").click();
        harness.run();
        wait_for_reread(&mut harness);
        let s = harness.state();
        assert_eq!(s.tuner.profile.topics.imu.as_deref(), Some("/imu/data"));
        assert!(s.tuner.is_dirty(), "the mapping is part of the profile that Save writes");
        assert!(observed(&s.tuner, "jerk"), "jerk should be observed with the IMU mapped");
        assert!(!observed(&s.tuner, "velocity"));

        // One click maps the rest as inspect suggests: velocity observed, localisation not.
        harness.get_by_label("use the suggested topics").click();
        harness.run();
        wait_for_reread(&mut harness);
        let s = harness.state();
        assert_eq!(s.tuner.profile.topics.ekf_odometry.as_deref(), Some("/jackal_velocity_controller/odom"));
        assert_eq!(s.tuner.profile.topics.raw_odometry, None);
        assert!(observed(&s.tuner, "velocity") && observed(&s.tuner, "jerk"));
        assert!(!observed(&s.tuner, "localisation"));
    }

    #[test]
    fn tune_with_a_topic_override_analyses_as_an_edited_profile() {
        // What `tune --topic scan=none` does: the overrides applied to the loaded profile, then
        // the session loaded with it.
        let dir = tempfile::tempdir().expect("tempdir");
        let edited = husky_without_scan(dir.path());
        let rec = sample("laser_noise.mcap");
        let (mut profile, path) = Profile::load("husky").expect("husky");
        let info = robot_vitals::recording::open(&rec).expect("open").info().clone();
        let o = ["scan=none".parse().expect("override")];
        robot_vitals::mapping::apply_overrides(&mut profile, &o, &[&info]).expect("applies");
        let overridden = Tuner::load_with(&rec, profile, path, "husky", &mut |_| {}).expect("load");
        let from_file = Tuner::load(&rec, edited.to_str().expect("utf-8"), &mut |_| {}).expect("load");
        let (a, b) = (overridden.analysis(), from_file.analysis());
        assert_eq!(a.health(), b.health());
        for i in 0..robot_vitals::vitals::REGISTRY.len() {
            assert_eq!(a.vital(i).p, b.vital(i).p, "vital {i}");
            assert_eq!(a.observability(i), b.observability(i));
        }
    }
}
