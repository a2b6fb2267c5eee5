//! The receding-horizon roof planner: it never plans a collision (checked by an independent
//! simulator run of its first cycle under the true roof), over its horizon it predicts at
//! least the distance of the one-step plans chained over the same cycles (that chain is one
//! of its branches), one cycle ahead it is the one-step planner, and bad settings are named.

use inchworm::control::roof_shifted;
use inchworm::control::{RoofPlanner, RoofPlannerOptions, MAX_HORIZON_CYCLES};
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use inchworm::sim::{Roof, RoofLoss};
use std::path::PathBuf;

fn scenario_roof(name: &str) -> Roof {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/roofs").join(name);
    Roof::from_file(&path).unwrap()
}

fn horizon(cycles: usize) -> RoofPlannerOptions {
    RoofPlannerOptions { horizon_cycles: cycles, ..RoofPlannerOptions::default() }
}

/// The displacement (m) of `cycles` one-step plans chained from back-end position `x`.
fn one_step_chain(planner: &mut RoofPlanner, roof: &Roof, x: f64, cycles: usize) -> f64 {
    let mut at = x;
    for _ in 0..cycles {
        let plan = planner.plan(&roof_shifted(roof, -at).unwrap()).unwrap();
        assert!(plan.safe);
        at += plan.displacement;
    }
    at - x
}

#[test]
fn the_horizon_plan_is_safe_and_crawls_at_least_as_far_as_chained_one_step_plans() {
    let robot = Robot::default_robot();
    let mut plant = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    let cycles = 3;
    for name in ["paper_step.toml", "sinusoidal.toml", "slanted.toml"] {
        let roof = scenario_roof(name);
        let mut ahead = RoofPlanner::new(&robot, horizon(cycles)).unwrap();
        let mut one_step = RoofPlanner::new(&robot, horizon(1)).unwrap();
        // Before, on and after the paper's step (its low part starts at 0.95 m).
        for x in [0.0, 0.2, 0.44, 0.45, 0.46, 0.6, 0.9] {
            let seen = roof_shifted(&roof, -x).unwrap();
            let plan = ahead.plan(&seen).unwrap();
            assert!(plan.safe, "{name} at x = {x}: {plan:?}");
            plant.reset(x, None).unwrap();
            let report = plant
                .run_cycle(&Gait::forward(&plan.volts).unwrap(), Some((&roof, &RoofLoss::default())), |_, _| {})
                .unwrap();
            assert!(!report.collided, "{name} at x = {x}: the planned cycle collides ({:?})", report.worst_delta);
            let chained = one_step_chain(&mut one_step, &roof, x, cycles);
            assert!(
                plan.horizon_displacement >= chained - 1e-6,
                "{name} at x = {x}: horizon {} m < chained one-step plans {chained} m",
                plan.horizon_displacement
            );
            assert!(plan.horizon_displacement > plan.displacement, "{name} at x = {x}: {plan:?}");
        }
    }
}

#[test]
fn one_cycle_ahead_is_the_one_step_planner() {
    let robot = Robot::default_robot();
    let roof = scenario_roof("paper_step.toml");
    let mut planner = RoofPlanner::new(&robot, horizon(1)).unwrap();
    for x in [0.3, 0.5] {
        let plan = planner.plan(&roof_shifted(&roof, -x).unwrap()).unwrap();
        assert_eq!(plan.horizon_displacement, plan.displacement);
    }
}

#[test]
fn bad_horizon_settings_are_named() {
    let robot = Robot::default_robot();
    for (options, field) in [
        (horizon(0), "horizon_cycles"),
        (horizon(MAX_HORIZON_CYCLES + 1), "horizon_cycles"),
        (RoofPlannerOptions { horizon_branches: 1, ..horizon(3) }, "horizon_branches"),
    ] {
        let err = RoofPlanner::new(&robot, options).unwrap_err().to_string();
        assert!(err.contains(field), "{err}");
    }
}
