//! The loop of the hardware adapter, end to end through the CLI (issue 12, item 6): the
//! model-based controller replayed on a twin with a hidden precurvature collides with the
//! step roof's safety line; a short session's log, converted by `inchworm log2csv`, is
//! diagnosed by `inchworm diagnose`, which names the effect and fits it; with the fitted
//! effect in the controller's model (`--model-effect`) the replay crosses the course's low
//! part without a violation and the model's clearance predictions come close to what the
//! robot does.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The twin's hidden effect (the robot curls more than the model says).
const HIDDEN: &str = "precurvature:kappa0_per_m=-0.3";

fn inchworm(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_inchworm")).args(args).output().expect("runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "inchworm {args:?} failed:\n{text}\n{}", String::from_utf8_lossy(&out.stderr));
    text
}

/// What a replay printed: collisions, safety-line violations, the model's mean `Δy_max`
/// prediction error (mm) and the cycles run.
#[derive(Debug)]
struct Replayed {
    cycles: usize,
    collisions: usize,
    violations: usize,
    delta_error_mm: f64,
}

/// The number right after `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let at = text.find(key).unwrap_or_else(|| panic!("'{key}' not in:\n{text}")) + key.len();
    let rest = text[at..].trim_start();
    let end = rest.find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+')).unwrap_or(rest.len());
    rest[..end].parse().unwrap_or_else(|_| panic!("no number after '{key}' in:\n{text}"))
}

fn replay(dir: &Path, name: &str, cycles: usize, model_effect: Option<&str>) -> Replayed {
    let log = dir.join(format!("{name}.mcap"));
    let cycles = cycles.to_string();
    let mut args = vec![
        "replay",
        "--controller",
        "model",
        "--robot",
        "sim",
        "--course",
        "paper_step",
        "--cycles",
        &cycles,
        "--log",
    ];
    let log_s = log.to_str().unwrap().to_string();
    args.push(&log_s);
    args.extend(["--twin-effect", HIDDEN, "--camera-noise-mm", "0.05", "--seed", "1", "--quiet"]);
    if let Some(effect) = model_effect {
        args.extend(["--model-effect", effect]);
    }
    let text = inchworm(&args);
    Replayed {
        cycles: number_after(&text, "replayed") as usize,
        collisions: number_after(&text, "mm,") as usize,
        violations: number_after(&text, "safety-line violations") as usize,
        delta_error_mm: number_after(&text, "Δy_max error"),
    }
}

/// A fresh directory for this test's files.
fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("inchworm-loop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn diagnosing_a_session_and_adding_the_effect_to_the_model_removes_the_collisions() {
    let dir = scratch();
    let before = replay(&dir, "before", 400, None);
    assert!(before.collisions >= 1 && before.violations >= 1, "the hidden effect makes the model collide: {before:?}");
    assert!(before.cycles < 400, "the collision ends the episode: {before:?}");

    // A short session in the course's open part, diagnosed.
    replay(&dir, "session", 40, None);
    let csv = dir.join("csv");
    inchworm(&["log2csv", dir.join("session.mcap").to_str().unwrap(), "--out", csv.to_str().unwrap()]);
    let json = dir.join("diagnosis.json");
    inchworm(&[
        "diagnose",
        csv.join("train.csv").to_str().unwrap(),
        "--test",
        csv.join("test.csv").to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let diagnosis: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let selected: Vec<&str> = diagnosis["selected"].as_array().unwrap().iter().filter_map(|v| v.as_str()).collect();
    assert!(selected.contains(&"precurvature"), "diagnose names the hidden effect: {selected:?}");
    let fitted = diagnosis["fitted"].as_array().unwrap().iter().find(|f| f["effect"] == "precurvature").unwrap();
    let kappa0 = fitted["params"]["kappa0_per_m"].as_f64().unwrap();
    assert!((kappa0 + 0.3).abs() < 0.02, "the fitted κ₀ {kappa0} is the hidden one");

    let effect = format!("precurvature:kappa0_per_m={kappa0}");
    let after = replay(&dir, "after", 400, Some(&effect));
    assert_eq!((after.collisions, after.violations), (0, 0), "{after:?}");
    assert_eq!(after.cycles, 400, "{after:?}");
    assert!(
        after.delta_error_mm < 0.5 * before.delta_error_mm,
        "the model's clearance predictions improve: {before:?} → {after:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
