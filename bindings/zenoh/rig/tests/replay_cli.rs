//! `inchworm replay --robot zenoh:<id>`: the core CLI (which links no Zenoh) starts the
//! `inchworm-robot-zenoh` helper beside it, which drives `inchworm-rig-sim`: three processes.
//! bindings/zenoh/ci.sh builds the `inchworm` binary into the same target directory first.

mod common;

use common::*;
use std::path::PathBuf;
use std::process::{Command, Output};

/// The core CLI, beside the helper in the target directory.
fn cli() -> PathBuf {
    let path = std::path::Path::new(HELPER).with_file_name("inchworm");
    assert!(
        path.is_file(),
        "{} is missing: build the core CLI into the same profile first (bindings/zenoh/ci.sh does)",
        path.display()
    );
    path
}

fn replay(cli: &std::path::Path, robot: &str, log: &str) -> Output {
    Command::new(cli)
        .args(["replay", "--robot", robot, "--course", "paper_step", "--cycles", "60", "--log"])
        .arg(log_path(log))
        .env_remove("INCHWORM_CONNECT")
        .output()
        .expect("inchworm runs")
}

/// The per-cycle lines of a replay's output.
fn cycles(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stdout).lines().filter(|l| l.starts_with("cycle")).map(String::from).collect()
}

#[test]
fn replay_with_robot_zenoh_equals_replay_on_the_in_process_twin() {
    let cli = cli();
    let rig = RigProcess::start("bench", &[]);
    let remote = replay(&cli, &format!("zenoh:bench@{}", rig.endpoint), "cli-remote");
    assert!(remote.status.success(), "{}", String::from_utf8_lossy(&remote.stderr));
    let local = replay(&cli, "sim", "cli-local");
    assert!(local.status.success(), "{}", String::from_utf8_lossy(&local.stderr));
    let (r, l) = (cycles(&remote), cycles(&local));
    assert_eq!(r.len(), 60, "{}", String::from_utf8_lossy(&remote.stdout));
    assert_eq!(r, l);
}

#[test]
fn a_missing_rig_and_a_missing_helper_are_clear_errors() {
    let cli = cli();
    let nobody = replay(&cli, &format!("zenoh:nobody@tcp/127.0.0.1:{}", free_port()), "cli-nobody");
    assert!(!nobody.status.success());
    let e = String::from_utf8_lossy(&nobody.stderr);
    assert!(e.contains("rig nobody"), "{e}");
    // The CLI alone, with no helper beside it nor on PATH.
    let dir = std::env::temp_dir().join(format!("inchworm-alone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let alone = dir.join("inchworm");
    std::fs::copy(&cli, &alone).unwrap();
    let out = Command::new(&alone)
        .args(["replay", "--robot", "zenoh:bench", "--cycles", "1", "--log"])
        .arg(log_path("cli-alone"))
        .env("PATH", "")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("inchworm-robot-zenoh") && e.contains("PATH"), "{e}");
    std::fs::remove_dir_all(dir).ok();
    let bad = replay(&cli, "zenoh:", "cli-bad");
    assert!(String::from_utf8_lossy(&bad.stderr).contains("zenoh:<id>"));
}
