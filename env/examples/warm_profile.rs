//! Warm solves at small voltage changes with an unchanged contact structure, for profilers:
//! `warm_profile [repetitions] [step]` walks the gait ramp (520,0,0,0,0) → (520,520,−1500,520,0)
//! between fractions 0.5 and 1 and back in steps of `step` (default 1/64), each solve warm
//! from the last. Prints µs and factorisations per solve.
//!
//! `valgrind --tool=callgrind target/release/examples/warm_profile 20`
use inchworm::beam::{Shape, ShapeSolver, SolverOptions};
use inchworm::robot::Robot;
use std::time::Instant;

fn main() {
    let reps: usize = std::env::args().nth(1).map(|a| a.parse().expect("repetitions")).unwrap_or(200);
    let step: f64 = std::env::args().nth(2).map(|a| a.parse().expect("step")).unwrap_or(1.0 / 64.0);
    let robot = Robot::default_robot();
    let states = [[520.0, 0.0, 0.0, 0.0, 0.0], [520.0, 520.0, -1500.0, 520.0, 0.0]];
    let n = (0.5 / step).round() as usize;
    let problems: Vec<_> = (0..2 * n)
        .map(|k| {
            let a = if k < n { 0.5 + k as f64 * step } else { 1.0 - (k - n) as f64 * step };
            let v: Vec<f64> = (0..5).map(|i| states[0][i] + a * (states[1][i] - states[0][i])).collect();
            robot.problem(&v).expect("a problem")
        })
        .collect();
    let mut solver = ShapeSolver::new(SolverOptions::default()).expect("a solver");
    let mut shape = Shape::default();
    solver.solve_into(&problems[0], &mut shape).expect("solve");
    let f0 = solver.factorizations();
    let t = Instant::now();
    for _ in 0..reps {
        for p in &problems {
            solver.solve_into(p, &mut shape).expect("solve");
        }
    }
    let solves = (reps * problems.len()) as f64;
    println!(
        "{:.2} µs and {:.2} factorisations per warm solve (step {step})",
        t.elapsed().as_secs_f64() * 1e6 / solves,
        (solver.factorizations() - f0) as f64 / solves
    );
}
