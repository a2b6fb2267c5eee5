//! The tasks above the plant boundary, driven by a plant that is not the simulator: the
//! kinematic double `ScriptedPlant`, whose every number can be worked out by hand. What the
//! task computes (rewards, termination, observations, snapshots) must follow from what the
//! plant reports, whatever the plant is.

use inchworm::math::Rng;
use inchworm::plant::{Plant, ScriptedPlant};
use inchworm::rl::GaitTask;
use inchworm::rl::RoofCrawl;
use inchworm::rl::{EnvConfig, Positions, Task};

fn config(json: &str) -> EnvConfig {
    EnvConfig::from_json(json).unwrap()
}

/// The double's arch of the paper's first state: 1.4 cm at (300, 258, −1292, 258, 300) V.
const PAPER_ARCH: [f64; 5] = [300.0, 258.0, -1292.0, 258.0, 300.0];

#[test]
fn roof_crawl_over_the_double_rewards_the_doubles_stride() {
    let plant = ScriptedPlant::default_robot();
    let mut task = RoofCrawl::with_plant(&config(r#"{"course": "open"}"#), plant, 0.014).unwrap();
    let mut obs = vec![0.0; task.observation_space().len()];
    task.reset(&mut Rng::seed_from_u64(1), &mut obs).unwrap();
    let before = task.plant().back_x();
    let outcome = task.step(&PAPER_ARCH, &mut obs).unwrap();
    // The double moves the back end by the contraction of the arch with the back curled.
    let mut probe = ScriptedPlant::default_robot();
    probe.command(&[300.0, 258.0, -1292.0, 258.0, 0.0]).unwrap();
    let stride = 0.5 - probe.profile().span();
    assert!((outcome.displacement - stride).abs() < 1e-12, "{} vs {stride}", outcome.displacement);
    assert!((task.plant().back_x() - before - stride).abs() < 1e-12);
    // In the open: reward = d / 0.25 cm, nothing wasted, no roof over the body.
    assert!((outcome.reward - stride / 0.0025).abs() < 1e-9, "{}", outcome.reward);
    assert!(!outcome.terminated && outcome.delta_max.is_nan());
    let layout = task.observation_layout();
    let d = layout.field("last_displacement_cm").unwrap();
    assert!((obs[d.start] as f64 - 100.0 * stride).abs() < 1e-5);
    let a = layout.field("previous_action").unwrap();
    assert!((obs[a.start + 2] as f64 + 1292.0 / 1500.0).abs() < 1e-6);
}

#[test]
fn a_low_roof_ends_the_episode_with_the_collision_penalty() {
    let plant = ScriptedPlant::default_robot();
    let roof = std::env::temp_dir().join(format!("inchworm-plant-test-{}.toml", std::process::id()));
    std::fs::write(&roof, "name = \"low\"\nkind = \"step\"\nx_start_m = -1.0\nx_step_m = 0.0\nx_end_m = 2.0\nhigh_m = 0.009\nlow_m = 0.009\n")
        .unwrap();
    let json = format!(r#"{{"course": "{}"}}"#, roof.display());
    let mut task = RoofCrawl::with_plant(&config(&json), plant, 0.014).unwrap();
    let mut obs = vec![0.0; task.observation_space().len()];
    task.reset(&mut Rng::seed_from_u64(1), &mut obs).unwrap();
    let outcome = task.step(&PAPER_ARCH, &mut obs).unwrap();
    std::fs::remove_file(&roof).ok();
    // The forward gait's tallest state holds four actuators, (300, 258, −1292, 258, 0) V: a
    // mean of 421.6 V, so the double's arch is 1.4 cm × 421.6 / 481.6 = 1.2256 cm; with 0.4 mm
    // of strip against a safety line at 0.8 cm that is 4.656 mm over it.
    assert!(outcome.collided && outcome.terminated && !outcome.success);
    let expected = 0.014 * 421.6 / 481.6 + 0.0004 - 0.008;
    assert!((outcome.delta_max - expected).abs() < 2e-5, "{} vs {expected}", outcome.delta_max);
    assert!((outcome.reward - (-10.0 - outcome.delta_max / 0.001)).abs() < 1e-9);
    let safety = task.observation_layout().field("safety_line_cm").unwrap();
    assert!((obs[safety.start] - 0.8).abs() < 1e-5, "the observation sees the safety line at 0.8 cm");
}

#[test]
fn the_layout_places_the_roof_samples_along_the_plant() {
    let plant = ScriptedPlant::default_robot();
    let task = RoofCrawl::with_plant(&config(r#"{"roof_samples": 5, "lookahead": 1.0}"#), plant, 0.014).unwrap();
    let safety = task.observation_layout().field("safety_line_cm").unwrap();
    assert_eq!((safety.start, safety.len), (0, 5));
    assert_eq!(safety.positions, Positions::FloorX(vec![0.0, 0.25, 0.5, 0.75, 1.0]));
    assert_eq!(task.observation_space().len(), 5 + 5 + 3);
}

#[test]
fn gait_task_snapshots_restore_the_double() {
    let mut task = GaitTask::with_plant(&config("{}"), ScriptedPlant::default_robot(), 0.014).unwrap();
    let mut obs = vec![0.0; task.observation_space().len()];
    task.reset(&mut Rng::seed_from_u64(2), &mut obs).unwrap();
    task.step(&[300.0, 0.0, 0.0, 0.0, 0.0], &mut obs).unwrap();
    let saved = task.state().unwrap();
    let first = task.step(&[300.0, 258.0, -1292.0, 258.0, 0.0], &mut obs).unwrap();
    let obs_first = obs.clone();
    task.restore(&saved).unwrap();
    let again = task.step(&[300.0, 258.0, -1292.0, 258.0, 0.0], &mut obs).unwrap();
    // Bit for bit (the outcome's NaN fields included, which `==` would call unequal).
    assert_eq!(format!("{first:?}"), format!("{again:?}"));
    assert_eq!(obs, obs_first);
    // The double measures the profile: heights are the arch's.
    let h = task.observation_layout().field("height_cm").unwrap();
    let middle = obs[h.start + h.len / 2] as f64;
    assert!((middle - 100.0 * task.plant().profile().peak().0).abs() < 1e-4, "{middle}");
}

#[test]
fn a_plant_without_effects_refuses_domain_randomisation_by_name() {
    let e = RoofCrawl::with_plant(
        &config(r#"{"effects": ["actuator_gain:gain_3=-0.2..0.2"]}"#),
        ScriptedPlant::default_robot(),
        0.014,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("scripted") && e.contains("effects"), "{e}");
}
