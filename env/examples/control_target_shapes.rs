//! The target-shape controller's report: for the paper's five inchworm-phase shapes and
//! random reachable ones, the model evaluations, wall time and final MSE of the gradient
//! (bounded Gauss–Newton) and the Bayesian-optimisation solvers, and a dense check of the
//! model's own optimum (20 000 uniform draws in the command box, the best three polished by
//! Gauss–Newton).
//!
//! Times are wall-clock and, in brackets, this thread's CPU time (the gradient solve repeated
//! 200 times for the resolution): on a shared machine the wall time includes waiting for a core.
//!
//! `cargo run --release -p inchworm --example control_target_shapes [random_targets] [bo_budget]`

use inchworm::control::GaussNewtonOptions;
use inchworm::control::TargetResiduals;
use inchworm::control::{BayesOptions, Bounds, Method, ShapeModel, Target, TargetShapeController};
use inchworm::math::Rng;
use inchworm::rl::{paper_targets, PAPER_VOLTAGES};
use inchworm::robot::Robot;

/// Camera samples per target, evenly spaced over the target's span.
const SAMPLES: usize = 41;
/// Uniform draws of the dense check.
const DENSE_DRAWS: usize = 20_000;
/// Repeats of the gradient solve for its CPU time.
const REPEATS: usize = 200;

#[path = "control_common/cpu.rs"]
mod cpu;

/// `f` run `times` times: its last result, wall and CPU seconds per run.
fn timed<T>(times: usize, mut f: impl FnMut() -> inchworm::Result<T>) -> inchworm::Result<(T, f64, f64)> {
    let (cpu0, wall0) = (cpu::thread_cpu_seconds(), std::time::Instant::now());
    let mut out = f()?;
    for _ in 1..times {
        out = f()?;
    }
    let wall = wall0.elapsed().as_secs_f64() / times as f64;
    let cpu = cpu0.zip(cpu::thread_cpu_seconds()).map_or(f64::NAN, |(a, b)| (b - a) / times as f64);
    Ok((out, wall, cpu))
}

fn main() -> inchworm::Result<()> {
    let random: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(5);
    let budget: usize = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(100);
    let robot = Robot::default_robot();
    let mut model = ShapeModel::new(&robot)?;
    let mut rng = Rng::seed_from_u64(11);
    let mut cases: Vec<(String, Vec<f64>)> = paper_targets(&PAPER_VOLTAGES)
        .iter()
        .enumerate()
        .map(|(i, v)| (format!("paper {}", i + 1), v.to_vec()))
        .collect();
    for i in 0..random {
        let (lo, hi) = (robot.limits.min, robot.limits.max);
        cases.push((format!("random {}", i + 1), (0..5).map(|_| rng.range(lo, hi)).collect()));
    }
    let mut gradient = TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None)?;
    let bo = BayesOptions { evaluations: budget, ..BayesOptions::default() };
    let mut bayes = TargetShapeController::new(&robot, Method::Bayes(bo), None)?;
    println!("| target | V* (V) | GN evals | GN wall (CPU) | GN MSE (cm²) | BO evals | BO wall (CPU) | BO MSE (cm²) | dense-check MSE (cm²) | CPU ratio |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let (mut gn_total, mut bo_total) = (0.0, 0.0);
    for (name, v) in &cases {
        let solved = robot.solve_shape(v)?;
        let xs: Vec<f64> = (0..SAMPLES).map(|i| solved.span() * i as f64 / (SAMPLES - 1) as f64).collect();
        let target = Target::of_voltages(&mut model, v, &xs)?;
        let (g, g_wall, g_cpu) = timed(REPEATS, || gradient.solve(&target))?;
        let (b, b_wall, b_cpu) = timed(1, || bayes.solve(&target))?;
        let dense = dense_check(&robot, &target, &mut rng)?;
        gn_total += g_cpu;
        bo_total += b_cpu;
        println!(
            "| {name} | {} | {} | {:.2} ms ({:.2}) | {:.1e} | {} | {:.2} s ({:.2}) | {:.1e} | {:.1e} | {:.0}× |",
            fmt_v(v),
            g.evaluations,
            1e3 * g_wall,
            1e3 * g_cpu,
            1e4 * g.mse,
            b.evaluations,
            b_wall,
            b_cpu,
            1e4 * b.mse,
            1e4 * dense,
            b_cpu / g_cpu
        );
    }
    println!("\ntotal CPU time: gradient {:.1} ms, BO {:.1} s ({:.0}×)", 1e3 * gn_total, bo_total, bo_total / gn_total);
    Ok(())
}

fn fmt_v(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.0}")).collect();
    format!("({})", parts.join(", "))
}

/// The best MSE (m²) of a dense uniform sampling of the box, its three best draws polished
/// by Gauss–Newton.
fn dense_check(robot: &Robot, target: &Target, rng: &mut Rng) -> inchworm::Result<f64> {
    let mut model = ShapeModel::new(robot)?;
    let mut heights = Vec::new();
    let mut draws: Vec<(f64, Vec<f64>)> = Vec::with_capacity(DENSE_DRAWS);
    for _ in 0..DENSE_DRAWS {
        let v: Vec<f64> = (0..5).map(|_| rng.range(robot.limits.min, robot.limits.max)).collect();
        model.heights(&v, target.x(), &mut heights)?;
        draws.push((target.mse(&heights), v));
    }
    draws.sort_by(|a, b| a.0.total_cmp(&b.0));
    let starts: Vec<Vec<f64>> = draws.iter().take(3).map(|d| d.1.clone()).collect();
    let options = GaussNewtonOptions { max_starts: 3, accept_mse: 0.0, ..GaussNewtonOptions::default() };
    let mut polish = inchworm::control::gauss_newton(
        &mut TargetResiduals::new(&mut model, target),
        &Bounds::of_robot(robot),
        &starts,
        &options,
    )?;
    polish.mse = polish.mse.min(draws[0].0);
    Ok(polish.mse)
}
