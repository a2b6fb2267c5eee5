//! The model shield on the twin: a collision-seeking policy (the tallest arch, every cycle,
//! into the paper's step roof) collides without it; behind it the same policy crosses the
//! course's low part without touching the safety line, every intervention counted and logged.
//! On a twin with a hidden effect the shield of the plain model lets collisions through; with
//! the effect in its model (the controller's `--model-effect`) it does not.

use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::hardware::{
    read_log, InterlockSettings, Interlocked, InterventionKind, LogRecord, Logged, ModelShield, SessionLog,
    SimulatedRobot, TwinOptions,
};
use inchworm::math::Rng;
use inchworm::rl::{tallest_arch, tallest_arch_voltages, EnvConfig, RoofCrawl, Task};
use inchworm::robot::Robot;

/// The twin's hidden effect of the loop demonstration (the strip arches more than the model
/// says).
const HIDDEN: &str = "precurvature:kappa0_per_m=-0.3";

/// Cycles of the tallest arch on the twin with `hidden` effects, behind the shield whose
/// model has the effects `shield` (no shield if `None`): (collisions, distance (m), shield
/// interventions, shield records in the log).
fn tallest_arch_on_the_twin(
    shield: Option<EffectStack>,
    hidden: EffectStack,
    cycles: usize,
) -> (usize, f64, u64, usize) {
    let robot = Robot::default_robot();
    let config = EnvConfig::from_json(r#"{"course": "paper_step"}"#).unwrap();
    let tag = format!("{}-{}-{}", shield.as_ref().map_or(0, |s| 1 + s.effects.len()), hidden.effects.len(), cycles);
    let dir = std::env::temp_dir().join(format!("inchworm-shield-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.mcap");
    let log = SessionLog::create(&path).unwrap();
    let twin =
        SimulatedRobot::new(robot.clone(), TwinOptions { effects: hidden, ..TwinOptions::default() }, 0.0).unwrap();
    let mut stack = Interlocked::new(Logged::new(twin, log.clone()).unwrap(), InterlockSettings::default())
        .unwrap()
        .with_observer(log.observer());
    if let Some(effects) = shield {
        stack = stack.with_shield(ModelShield::new(robot.clone()).unwrap().with_effects(effects).unwrap());
    }
    let mut task = RoofCrawl::with_plant(&config, stack, tallest_arch(&robot).unwrap()).unwrap();
    let mut obs = vec![0.0; task.observation_layout().space().len()];
    task.reset(&mut Rng::seed_from_u64(0), &mut obs).unwrap();
    let tallest = tallest_arch_voltages(robot.actuator_count(), robot.limits);
    let (mut collisions, mut distance) = (0, 0.0);
    for _ in 0..cycles {
        let outcome = task.step(&tallest, &mut obs).unwrap();
        collisions += outcome.collided as usize;
        distance += outcome.displacement;
        if outcome.terminated {
            break;
        }
    }
    let shield = task.plant().counts().get(&InterventionKind::Shield).copied().unwrap_or(0);
    log.close().unwrap();
    let logged = read_log(&path)
        .unwrap()
        .records
        .iter()
        .filter(|r| matches!(r, LogRecord::Intervention(i) if i.kind == InterventionKind::Shield))
        .count();
    std::fs::remove_dir_all(&dir).ok();
    (collisions, distance, shield, logged)
}

#[test]
fn the_shield_keeps_a_collision_seeking_policy_off_the_safety_line() {
    let (collisions, _, shield, _) = tallest_arch_on_the_twin(None, EffectStack::default(), 300);
    assert!(collisions >= 1 && shield == 0, "unshielded: {collisions} collisions");
    let (collisions, distance, shield, logged) =
        tallest_arch_on_the_twin(Some(EffectStack::default()), EffectStack::default(), 300);
    assert_eq!(collisions, 0, "shielded");
    assert!(distance > 0.3, "the shielded robot crawls on under the roof: {distance} m");
    assert!(shield > 0 && logged as u64 == shield, "{shield} interventions, {logged} logged");
}

#[test]
fn the_shield_predicts_a_hidden_effect_once_its_model_has_it() {
    let hidden = || EffectStack::new(vec![AppliedEffect::parse(HIDDEN).unwrap()]);
    // The plain model underestimates the arch by ~1.8 mm: its shield lets the robot collide.
    let (collisions, _, blind, _) = tallest_arch_on_the_twin(Some(EffectStack::default()), hidden(), 300);
    assert!(collisions >= 1, "the plain model's shield does not see the effect: {blind} interventions");
    let (collisions, distance, shield, logged) = tallest_arch_on_the_twin(Some(hidden()), hidden(), 300);
    assert_eq!(collisions, 0, "the shield with the effect in its model");
    assert!(shield > 0 && logged as u64 == shield, "{shield} interventions ({blind} blind), {logged} logged");
    assert!(distance > 0.2, "the shielded robot crawls on under the roof: {distance} m");
    eprintln!(
        "hidden {HIDDEN}: blind shield {blind} interventions; with the effect {shield}, {:.1} mm",
        1e3 * distance
    );
}
