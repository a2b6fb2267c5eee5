//! The roof planner: on every scenario roof it never plans a collision under its own model
//! (checked by an independent simulator run of the planned cycle under the true roof) and,
//! where the roof is too low for the tallest arch, its arch touches the safety line within
//! the tolerance; the observation policy drives the `RoofCrawl` environment without a
//! collision; bad observations are named.

use inchworm::control::roof_shifted;
use inchworm::control::{
    run_episode, ArchFamily, PlannerMethod, Policy, RoofPlanner, RoofPlannerOptions, RoofPolicy, Shielded,
};
use inchworm::rl::{ActionMode, CourseOption, Env, EnvConfig, RoofCrawl, Task, TaskKind};
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use inchworm::sim::{Roof, RoofLoss};
use std::path::PathBuf;

fn scenario_roofs() -> Vec<Roof> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/roofs");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths.iter().map(|p| Roof::from_file(p).unwrap()).collect()
}

/// The plant's worst Δy (m) over one cycle of `volts` with the back end at `x`.
fn plant_cycle(plant: &mut Crawler, roof: &Roof, x: f64, volts: &[f64; 5]) -> (Option<f64>, bool) {
    plant.reset(x, None).unwrap();
    let report =
        plant.run_cycle(&Gait::forward(volts).unwrap(), Some((roof, &RoofLoss::default())), |_, _| {}).unwrap();
    (report.worst_delta, report.collided)
}

#[test]
fn the_planner_never_plans_a_collision_and_touches_where_the_roof_is_low() {
    let robot = Robot::default_robot();
    let options = RoofPlannerOptions::default();
    let tallest = ArchFamily::default().voltages(1.0);
    let mut plant = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    let mut binding = 0;
    for roof in scenario_roofs() {
        let mut planner = RoofPlanner::new(&robot, options.clone()).unwrap();
        let end = roof.extent().map_or(0.5, |e| e.1);
        for i in 0..=(end / 0.04) as usize {
            let x = 0.04 * i as f64;
            let plan = planner.plan(&roof_shifted(&roof, -x).unwrap()).unwrap();
            let (delta, collided) = plant_cycle(&mut plant, &roof, x, &plan.volts);
            assert!(plan.safe && !collided, "{} at x = {x}: {plan:?} collides ({delta:?})", roof.name());
            let (_, tallest_collides) = plant_cycle(&mut plant, &roof, x, &tallest);
            if tallest_collides {
                binding += 1;
                let gap = -delta.unwrap();
                assert!(gap <= options.tolerance + 1e-6, "{} at x = {x}: {gap} m below the safety line", roof.name());
            } else {
                assert_eq!(plan.theta, 1.0, "{} at x = {x}: the tallest arch fits", roof.name());
            }
        }
    }
    assert!(binding > 40, "only {binding} positions where the roof binds");
}

#[test]
fn the_newton_plan_is_the_tallest_safe_arch_of_a_dense_scan() {
    let robot = Robot::default_robot();
    let roof = Roof::step(0.55, 0.95, 1.6, 0.014, 0.009).unwrap();
    let mut planner = RoofPlanner::new(&robot, RoofPlannerOptions::default()).unwrap();
    let mut plant = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    let family = ArchFamily::default();
    for x in [0.3, 0.5, 1.0] {
        let plan = planner.plan(&roof_shifted(&roof, -x).unwrap()).unwrap();
        let grid: Vec<(f64, bool)> = (0..=400)
            .map(|k| k as f64 / 400.0)
            .map(|t| (t, plant_cycle(&mut plant, &roof, x, &family.voltages(t)).1))
            .collect();
        let tallest_safe = grid.iter().filter(|g| !g.1).map(|g| g.0).fold(f64::NEG_INFINITY, f64::max);
        let lowest_colliding = grid.iter().filter(|g| g.1).map(|g| g.0).fold(f64::INFINITY, f64::min);
        assert!(plan.theta < lowest_colliding, "x = {x}: {} collides on the scan from {lowest_colliding}", plan.theta);
        assert!(plan.theta > tallest_safe - 0.01, "x = {x}: {} well below the scan's {tallest_safe}", plan.theta);
        // The paper's arch family: θ = 0.861 is (300, 258, −1292, 258, 300) V.
        let v = family.voltages(0.861);
        assert!((v[1] - 258.3).abs() < 0.1 && (v[2] + 1291.5).abs() < 0.1 && v[0] == 300.0 && v[4] == 300.0);
    }
}

#[test]
fn where_the_roof_ends_the_tallest_arch_comes_back_at_once() {
    let robot = Robot::default_robot();
    let roof = Roof::step(0.55, 0.95, 1.6, 0.014, 0.009).unwrap();
    let mut planner = RoofPlanner::new(&robot, RoofPlannerOptions::default()).unwrap();
    let low = planner.plan(&roof_shifted(&roof, -1.0).unwrap()).unwrap();
    assert!(low.theta < 0.7, "{low:?}");
    for ahead in [Roof::open(), roof_shifted(&roof, 0.8).unwrap()] {
        planner.plan(&roof_shifted(&roof, -1.0).unwrap()).unwrap();
        let plan = planner.plan(&ahead).unwrap();
        assert!(plan.theta == 1.0 && plan.evaluations <= 2 && plan.delta_max == f64::NEG_INFINITY, "{plan:?}");
    }
}

#[test]
fn the_bayes_planner_is_also_safe() {
    let robot = Robot::default_robot();
    let roof = Roof::step(0.55, 0.95, 1.6, 0.014, 0.009).unwrap();
    let method =
        PlannerMethod::Bayes(inchworm::control::BayesOptions { evaluations: 10, initial: 4, candidates: 200, seed: 1 });
    let mut planner = RoofPlanner::new(&robot, RoofPlannerOptions { method, ..RoofPlannerOptions::default() }).unwrap();
    let mut plant = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    for x in [0.2, 0.6, 1.2] {
        let plan = planner.plan(&roof_shifted(&roof, -x).unwrap()).unwrap();
        assert_eq!(plan.evaluations, 10);
        assert!(plan.safe && !plant_cycle(&mut plant, &roof, x, &plan.volts).1, "x = {x}: {plan:?}");
    }
}

#[test]
fn the_policy_drives_roofcrawl_without_collisions() {
    let config = EnvConfig { course: Some(CourseOption::Name("paper_step".into())), ..EnvConfig::default() };
    let mut env = Env::new(TaskKind::RoofCrawl, &config).unwrap();
    let mut policy = RoofPolicy::for_env(&config, RoofPlannerOptions::default()).unwrap();
    let mut obs = vec![0.0f32; env.observation_space().len()];
    env.reset(Some(0), &mut obs).unwrap();
    policy.reset();
    let mut action = [0.0f32; 5];
    let mut travelled = 0.0;
    let mut closest = f64::INFINITY;
    for _ in 0..400 {
        policy.act(&obs, &mut action).unwrap();
        let out = env.step(&action, &mut obs).unwrap();
        assert!(!out.collided, "collided: {out:?} after {travelled} m");
        travelled += out.displacement;
        if out.delta_max.is_finite() {
            closest = closest.min(-out.delta_max);
        }
    }
    // 400 cycles get the robot under the low part, creeping at the arch that fits.
    assert!(travelled > 0.4, "{travelled} m");
    // The observed safety line is a conservative staircase: close, but not as close as the
    // planner gets on the true roof.
    assert!(closest < 2e-3, "closest approach {closest} m");
}

/// The default RoofCrawl task's layout and a policy reading it.
fn default_policy() -> (RoofPolicy, usize) {
    let task = RoofCrawl::new(&EnvConfig::default()).unwrap();
    let robot = Robot::default_robot();
    let layout = task.observation_layout();
    let policy = RoofPolicy::new(&robot, RoofPlannerOptions::default(), layout, ActionMode::Voltage).unwrap();
    (policy, layout.space().len())
}

#[test]
fn observations_decode_and_bad_ones_are_named() {
    let robot = Robot::default_robot();
    let (mut policy, len) = default_policy();
    assert_eq!(len, 32);
    let mut obs = vec![3.0f32; len];
    obs[3] = 1.3;
    let d = policy.observe(&obs).unwrap();
    assert_eq!(d.safety_line.len(), 24);
    let cell = 0.75 / 23.0;
    assert!((d.safety_line[3] - 0.013).abs() < 1e-9 && (d.sample_x[1] - cell).abs() < 1e-12);
    let staircase = d.safety_roof().unwrap();
    assert!((staircase.height_at(3.0 * cell) - 0.013).abs() < 1e-9);
    assert!(
        (staircase.height_at(2.4 * cell) - 0.013).abs() > 1e-3
            && (staircase.height_at(2.6 * cell) - 0.013).abs() < 1e-9
    );
    let e = policy.observe(&obs[1..]).unwrap_err().to_string();
    assert!(e.contains("expected 32"), "{e}");
    obs[7] = f32::NAN;
    let e = policy.observe(&obs).unwrap_err().to_string();
    assert!(e.contains("observation[7]"), "{e}");
    assert!(policy.act(&obs, &mut [0.0; 5]).is_err());
    assert!(policy.act(&[3.0; 32], &mut [0.0; 4]).unwrap_err().to_string().contains("action"));
    assert!(policy.shield(&[3.0; 32], &mut [f32::NAN; 5]).unwrap_err().to_string().contains("action[0]"));
    let mut no_roof = inchworm::rl::ObservationLayout::new();
    no_roof.scalar("progress", (0.0, 1.0), "1", "progress");
    let e = RoofPolicy::new(&robot, RoofPlannerOptions::default(), &no_roof, ActionMode::Voltage).unwrap_err();
    assert!(e.to_string().contains("safety_line_cm"), "{e}");
    let bad = RoofPlannerOptions { tolerance: -1.0, ..RoofPlannerOptions::default() };
    assert!(RoofPlanner::new(&robot, bad).unwrap_err().to_string().contains("tolerance"));
    let family = ArchFamily { outer_v: 900.0, ..ArchFamily::default() };
    let bad = RoofPlannerOptions { family, ..RoofPlannerOptions::default() };
    assert!(RoofPlanner::new(&robot, bad).unwrap_err().to_string().contains("outer_v"));
}

#[test]
fn the_observed_staircase_never_lies_above_the_true_safety_line() {
    let robot = Robot::default_robot();
    let (policy, len) = default_policy();
    let config = EnvConfig::default();
    let view = inchworm::rl::RoofView::from_config(&config).unwrap();
    for roof in scenario_roofs() {
        for i in 0..40 {
            let back = 0.045 * i as f64;
            let mut obs = vec![0.0f32; len];
            view.observe(&roof, back, robot.length(), &mut obs[..view.samples]).unwrap();
            let staircase = policy.observe(&obs).unwrap().safety_roof().unwrap();
            for j in 0..=300 {
                let x = 0.75 * j as f64 / 300.0;
                let truth = roof.height_at(back + x) - 1e-3;
                assert!(staircase.height_at(x) <= truth.min(0.03) + 1e-8, "{} at {back}+{x}", roof.name());
            }
        }
    }
}

/// A collision-seeking policy: the tallest arch every cycle, whatever the roof.
struct Tallest;

impl Policy for Tallest {
    fn act(&mut self, _obs: &[f32], action: &mut [f32]) -> inchworm::Result<()> {
        action.copy_from_slice(&[1.0, 1.0, -1.0, 1.0, 1.0]);
        Ok(())
    }
}

#[test]
fn the_shield_turns_a_collision_seeking_policys_collisions_to_zero() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/roofs");
    let (mut unshielded, mut shielded, mut interventions) = (0, 0, 0);
    for roof in ["paper_step", "slanted", "sinusoidal"] {
        let path = dir.join(format!("{roof}.toml"));
        let config = EnvConfig { course: Some(CourseOption::Name(path.display().to_string())), ..EnvConfig::default() };
        let mut task = RoofCrawl::new(&config).unwrap();
        let bare = run_episode(&mut task, &mut Tallest, 0, 300).unwrap();
        unshielded += bare.collided as usize;
        let shield = RoofPolicy::for_env(&config, RoofPlannerOptions::default()).unwrap();
        let mut guarded = Shielded::new(Tallest, shield);
        let r = run_episode(&mut task, &mut guarded, 0, 300).unwrap();
        assert!(!r.collided, "{roof}: the shielded policy collided: {r:?}");
        assert!(r.interventions > 0 && r.interventions < r.cycles, "{roof}: {r:?}");
        assert!(r.displacement > bare.displacement, "{roof}: {r:?} vs {bare:?}");
        shielded += r.collided as usize;
        interventions += r.interventions;
    }
    assert_eq!((unshielded, shielded), (3, 0), "{interventions} interventions");
}
