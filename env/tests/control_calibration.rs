//! Background calibration `ŷ = ỹ + α(x)ᵀV` on synthetic measurements of a robot with effects
//! from the library (`diagnose::predict` renders them, as `inchworm synth` does): batch least
//! squares equals the closed form (and the diagnostics' fit), normalised LMS converges on a
//! stationary robot and tracks a drifting one, and prior calibration from two reference
//! shapes lowers the error of held-out target-shape control.

use inchworm::control::GaussNewtonOptions;
use inchworm::control::{
    command_target_shape, heights_at_x, Calibration, CalibrationShot, Method, NlmsOptions, ShapeModel, Target,
    TargetShapeController,
};
use inchworm::diagnose::predict_measurements;
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::math::Rng;
use inchworm::measure::{Measurements, Point, Session, Shot};
use inchworm::plant::Plant;
use inchworm::rl::paper_targets;
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler};
use nalgebra::{DMatrix, DVector};

const BINS: usize = 25;

fn effects(specs: &[&str]) -> EffectStack {
    EffectStack::new(specs.iter().map(|s| AppliedEffect::parse(s).unwrap()).collect())
}

/// Camera measurements of the robot under `effects`: one shot per `(time s, volts)`, 60
/// points at jittered x over the shape's span, Gaussian noise `noise` (m).
fn measure(robot: &Robot, effects: &EffectStack, plan: &[(f64, Vec<f64>)], noise: f64, seed: u64) -> Measurements {
    let mut rng = Rng::seed_from_u64(seed);
    let shots: Vec<(f64, Vec<f64>, Vec<f64>)> = plan
        .iter()
        .map(|(t, v)| {
            let span = robot.solve_shape(v).unwrap().span();
            let xs = (0..60).map(|k| (span * (k as f64 + rng.uniform()) / 60.0).min(span)).collect();
            (*t, v.clone(), xs)
        })
        .collect();
    measure_at(robot, effects, &shots, noise, &mut rng)
}

/// Measurements of the robot under `effects` at given `(time s, volts, x positions)`.
fn measure_at(
    robot: &Robot,
    effects: &EffectStack,
    plan: &[(f64, Vec<f64>, Vec<f64>)],
    noise: f64,
    rng: &mut Rng,
) -> Measurements {
    let shots = plan
        .iter()
        .enumerate()
        .map(|(i, (t, v, xs))| Shot {
            shot: i as i64 + 1,
            time_s: *t,
            volts: v.clone(),
            temperature_c: None,
            points: xs.iter().map(|&x| Point { x, y: 0.0, sigma: None }).collect(),
        })
        .collect();
    let mut m = Measurements { sessions: vec![Session { name: "test".into(), shots }], warnings: Vec::new() };
    let y = predict_measurements(robot, &m, effects).unwrap().model;
    let mut i = 0;
    for shot in &mut m.sessions[0].shots {
        for p in &mut shot.points {
            p.y = y[i] + noise * rng.normal();
            i += 1;
        }
    }
    m
}

/// The residuals of the nominal model, shot by shot.
fn residual_shots(robot: &Robot, m: &Measurements) -> Vec<CalibrationShot> {
    let mut model = ShapeModel::new(robot).unwrap();
    m.sessions[0]
        .shots
        .iter()
        .map(|s| {
            let (x, y): (Vec<f64>, Vec<f64>) = s.points.iter().map(|p| (p.x, p.y)).unzip();
            model.residuals_of(&s.volts, &x, &y).unwrap()
        })
        .collect()
}

fn random_plan(robot: &Robot, shots: usize, seed: u64) -> Vec<(f64, Vec<f64>)> {
    let mut rng = Rng::seed_from_u64(seed);
    let (lo, hi) = (robot.limits.min, robot.limits.max);
    (0..shots).map(|i| (10.0 * i as f64, (0..5).map(|_| rng.range(lo, hi)).collect())).collect()
}

/// Mean squared residual (m²) left after the calibration's correction.
fn left_over(c: &Calibration, shots: &[CalibrationShot]) -> f64 {
    let (mut sum, mut n) = (0.0, 0);
    for s in shots {
        for (&x, &r) in s.x.iter().zip(&s.residual) {
            sum += (r - c.correction(x, &s.volts)).powi(2);
            n += 1;
        }
    }
    sum / n as f64
}

const GAINS: &str = "actuator_gain:gain_1=0.12,gain_2=-0.1,gain_3=0.15,gain_4=-0.08,gain_5=0.1";

#[test]
fn batch_least_squares_is_the_closed_form() {
    let robot = Robot::default_robot();
    let m = measure(&robot, &effects(&[GAINS]), &random_plan(&robot, 40, 1), 1e-4, 2);
    let shots = residual_shots(&robot, &m);
    let fit = Calibration::fit_batch(robot.length(), BINS, 5, &shots).unwrap();
    // Closed form per bin: the minimum-norm solution of the stacked design matrix, by SVD.
    for k in 0..BINS {
        let rows: Vec<(&Vec<f64>, f64)> = shots
            .iter()
            .flat_map(|s| {
                s.x.iter().zip(&s.residual).filter(|(x, _)| fit.bin(**x) == k).map(move |(_, r)| (&s.volts, *r))
            })
            .collect();
        let a = DMatrix::from_fn(rows.len(), 5, |i, j| rows[i].0[j]);
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        let want = a.svd(true, true).solve(&b, 1e-9).unwrap();
        let scale = want.norm();
        let got = DVector::from_column_slice(fit.alpha(k));
        assert!((got - &want).norm() <= 1e-8 * scale, "bin {k}: {:?} vs {want}", fit.alpha(k));
    }
    // It explains much of the gain error, not all: over the whole voltage range the contact
    // changes make the residual nonlinear in V.
    let zero = Calibration::zero(robot.length(), BINS, 5).unwrap();
    assert!(left_over(&fit, &shots) < 0.5 * left_over(&zero, &shots));
}

#[test]
fn nlms_converges_on_a_stationary_robot() {
    let robot = Robot::default_robot();
    let m = measure(&robot, &effects(&[GAINS]), &random_plan(&robot, 40, 3), 1e-4, 4);
    let shots = residual_shots(&robot, &m);
    let batch = Calibration::fit_batch(robot.length(), BINS, 5, &shots).unwrap();
    let mut online = Calibration::zero(robot.length(), BINS, 5).unwrap();
    let start = left_over(&online, &shots);
    // A small step for a small misadjustment; NLMS weights each shot by 1/‖V‖², so it
    // converges to a weighted least-squares fit, close to the unweighted batch one.
    let options = NlmsOptions { step: 0.02, ..NlmsOptions::default() };
    let mut rng = Rng::seed_from_u64(9);
    for _ in 0..500 {
        for _ in 0..shots.len() {
            online.nlms_update(&shots[rng.below(shots.len() as u64) as usize], &options).unwrap();
        }
    }
    let (lms, ls) = (left_over(&online, &shots), left_over(&batch, &shots));
    eprintln!("NLMS {lms:e}, batch {ls:e}, start {start:e}");
    assert!(lms < 1.1 * ls && lms < 0.5 * start, "NLMS {lms:e}, batch {ls:e}, start {start:e}");
}

#[test]
fn nlms_tracks_a_drifting_robot_through_a_gait() {
    // The gain drifts by 30 % an hour; the robot repeats the paper's gait states, a shot a
    // minute for two hours. A prior fitted on the first 20 minutes and then frozen falls
    // behind; NLMS, updated after each shot, keeps the one-step-ahead error low.
    let robot = Robot::default_robot();
    let states = paper_targets(&[300.0, 258.0, -1292.0, 258.0, 300.0]);
    let plan: Vec<(f64, Vec<f64>)> = (0..120).map(|i| (60.0 * i as f64, states[i % 5].to_vec())).collect();
    let m = measure(&robot, &effects(&[GAINS, "drift:gain_per_hour=0.3"]), &plan, 1e-4, 5);
    let shots = residual_shots(&robot, &m);
    let prior = Calibration::fit_batch(robot.length(), BINS, 5, &shots[..20]).unwrap();
    let mut online = prior.clone();
    let options = NlmsOptions::default();
    let (mut frozen_err, mut online_err) = (0.0, 0.0);
    for (i, shot) in shots.iter().enumerate().skip(20) {
        if i >= 60 {
            frozen_err += left_over(&prior, std::slice::from_ref(shot));
            online_err += left_over(&online, std::slice::from_ref(shot));
        }
        online.nlms_update(shot, &options).unwrap();
    }
    eprintln!(
        "drift: one-step-ahead error frozen {:.3e}, NLMS {:.3e} cm² (sum over 60 shots)",
        1e4 * frozen_err,
        1e4 * online_err
    );
    assert!(online_err < 0.25 * frozen_err, "online {online_err:e} vs frozen {frozen_err:e}");
    // The drift is real: the frozen prior's error grows over the session.
    let early = left_over(&prior, &shots[20..40]);
    let late = left_over(&prior, &shots[100..]);
    eprintln!("frozen prior: {:.3e} → {:.3e} cm²", 1e4 * early, 1e4 * late);
    assert!(late > 4.0 * early, "{early:e} → {late:e}");
}

#[test]
fn prior_calibration_lowers_the_error_of_held_out_target_shape_control() {
    let robot = Robot::default_robot();
    let plant = effects(&[GAINS]);
    // Two reference shapes: the paper's arch and its curl-swapped gait state.
    let references =
        vec![(0.0, vec![300.0, 258.0, -1292.0, 258.0, 300.0]), (10.0, vec![0.0, 258.0, -1292.0, 258.0, 300.0])];
    let prior = Calibration::fit_batch(
        robot.length(),
        BINS,
        5,
        &residual_shots(&robot, &measure(&robot, &plant, &references, 1e-4, 6)),
    )
    .unwrap();
    // Held-out targets: the five gait states of a lower arch, as the nominal model draws them.
    let mut model = ShapeModel::new(&robot).unwrap();
    let gradient = Method::Gradient(GaussNewtonOptions::default());
    let mut plain = TargetShapeController::new(&robot, gradient.clone(), None).unwrap();
    let mut calibrated = TargetShapeController::new(&robot, gradient, None).unwrap();
    calibrated.set_calibration(Some(prior)).unwrap();
    let (mut before, mut after) = (0.0, 0.0);
    for v in paper_targets(&[250.0, 200.0, -1000.0, 200.0, 250.0]) {
        let span = robot.solve_shape(&v).unwrap().span();
        let xs: Vec<f64> = (0..41).map(|i| span * i as f64 / 40.0).collect();
        let target = Target::of_voltages(&mut model, &v, &xs).unwrap();
        for (controller, sum) in [(&mut plain, &mut before), (&mut calibrated, &mut after)] {
            let volts = controller.solve(&target).unwrap().volts;
            // The plant's shape at the commanded voltages, noise-free, at the target's x.
            let shot = measure_at(&robot, &plant, &[(0.0, volts, xs.clone())], 0.0, &mut Rng::seed_from_u64(0));
            let y: Vec<f64> = shot.sessions[0].shots[0].points.iter().map(|p| p.y).collect();
            *sum += target.mse(&y) / 5.0;
        }
    }
    eprintln!("held-out MSE {:.4} → {:.4} cm²", 1e4 * before, 1e4 * after);
    assert!(after < 0.5 * before, "held-out MSE {:.4} → {:.4} cm²", 1e4 * before, 1e4 * after);
}

#[test]
fn online_calibration_through_the_plant_boundary_lowers_the_plants_error() {
    // The plant: the crawl simulator with actuator gains the controller's model lacks. The
    // controller solves the paper's five gait states, commands them through `Plant`, reads the
    // plant's profile back and updates its calibration by NLMS after each command.
    let robot = Robot::default_robot();
    let mut plant = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    plant.set_effects(effects(&[GAINS]));
    let mut model = ShapeModel::new(&robot).unwrap();
    let targets: Vec<Target> = paper_targets(&[250.0, 200.0, -1000.0, 200.0, 250.0])
        .iter()
        .map(|v| {
            let span = robot.solve_shape(v).unwrap().span();
            let xs: Vec<f64> = (0..41).map(|i| span * i as f64 / 40.0).collect();
            Target::of_voltages(&mut model, v, &xs).unwrap()
        })
        .collect();
    let mut controller =
        TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None).unwrap();
    let options = NlmsOptions::default();
    let mut rounds = Vec::new();
    for _ in 0..8 {
        let mut sum = 0.0;
        for t in &targets {
            sum += command_target_shape(&mut plant, &mut controller, t, Some(&options)).unwrap().mse / 5.0;
        }
        rounds.push(sum);
    }
    eprintln!("plant MSE per round (cm²): {:?}", rounds.iter().map(|r| 1e4 * r).collect::<Vec<_>>());
    assert!(rounds[7] < 0.5 * rounds[0], "{rounds:?}");
    // Read back exactly: without effects the plant shows the model's shape.
    let mut exact = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    let mut plain = TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None).unwrap();
    let shot = command_target_shape(&mut exact, &mut plain, &targets[2], None).unwrap();
    assert!(shot.mse < 1e-10, "{shot:?}");
    let ends = heights_at_x(exact.profile(), &[-0.01, 0.3, 0.7]).unwrap();
    assert!(ends[0] == exact.profile().height(0.0) && ends[2] == exact.profile().height(robot.length()), "{ends:?}");
    assert!(heights_at_x(exact.profile(), &[0.1, f64::NAN]).unwrap_err().to_string().contains("x[1]"));
}
