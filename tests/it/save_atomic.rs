//! Saving over a profile and killing the program mid-save never leaves a truncated or missing
//! profile: a child process saves two versions in turn as fast as it can, and is killed with
//! SIGKILL at a random moment, many times over; after each kill the file must load and be one of
//! the two versions whole.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use robot_vitals::profile::Profile;

const CHILD_ENV: &str = "ROBOT_VITALS_SAVE_LOOP_PATH";

/// The two versions the child alternates between: the alarm level tells them apart.
fn version(k: u32) -> Profile {
    let mut p = Profile::built_in("husky").expect("husky");
    p.health.alarm_below = if k.is_multiple_of(2) { -1.4 } else { -0.7 };
    p
}

/// In the child (the env var set): save forever. In a normal test run: nothing.
#[test]
fn child_saves_in_a_loop() {
    let Some(path) = std::env::var_os(CHILD_ENV) else { return };
    let path = Path::new(&path);
    let header = vec!["saved again and again until killed".to_owned(); 40];
    for k in 0.. {
        version(k).save(path, &header).expect("save");
    }
}

#[test]
fn killing_the_program_mid_save_never_leaves_a_truncated_or_missing_profile() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("robot.yaml");
    version(0).save(&path, &[]).expect("first save");
    let exe = std::env::current_exe().expect("test binary");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut seen = [0usize; 2];
    for round in 0..25 {
        let mut child = Command::new(&exe)
            .args(["--exact", "save_atomic::child_saves_in_a_loop", "--nocapture", "--test-threads=1"])
            .env(CHILD_ENV, &path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("spawn the saving child");
        std::thread::sleep(Duration::from_millis(rng.random_range(20..120)));
        child.kill().expect("SIGKILL");
        let _ = child.wait();
        let loaded = Profile::from_file(&path)
            .unwrap_or_else(|e| panic!("round {round}: after the kill the profile does not load: {e}"));
        let alarm = loaded.health.alarm_below;
        assert!(alarm == -1.4 || alarm == -0.7, "round {round}: a profile that is neither version: {alarm}");
        assert_eq!(loaded.complete(), version(u32::from(alarm == -0.7)).complete(), "round {round}");
        seen[usize::from(alarm == -0.7)] += 1;
    }
    // The kills landed at different points of the loop, so both versions were found.
    assert!(seen[0] > 0 && seen[1] > 0, "{seen:?}");
    // The backup, where there is one, is whole as well.
    let bak = dir.path().join("robot.yaml.bak");
    if bak.exists() {
        Profile::from_file(&bak).expect("the .bak loads");
    }
}
