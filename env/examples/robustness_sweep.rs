//! Robustness sweep of the shape solver: 3000 cold solves at random voltages in the default limits and
//! 3000 warm-started solves along random voltage ramps. Prints errors, approximate (fine-mesh fallback)
//! solves and the mean time per solve.
//!
//! `cargo run --release --example robustness_sweep`
use inchworm::beam::*;
use inchworm::math::Rng;
use inchworm::robot::Robot;
use std::time::Instant;
fn main() {
    let r = Robot::default_robot();
    let mut rng = Rng::seed_from_u64(1);
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    let n = 3000;
    let (mut fails, mut approx) = (0, 0);
    let t = Instant::now();
    for _ in 0..n {
        let v: Vec<f64> = (0..5).map(|_| rng.range(-1500.0, 500.0)).collect();
        match solver.solve(&r.problem(&v).unwrap()) {
            Ok(s) => {
                if s.stats().approximate {
                    approx += 1;
                }
            }
            Err(e) => {
                fails += 1;
                println!("fail {:?}: {e}", v);
            }
        }
    }
    println!(
        "cold: {fails} errors, {approx} approximate of {n}; {:.1} µs/solve",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let mut shape = Shape::default();
    let (mut wf, mut wa, mut wn) = (0, 0, 0);
    let mut prev = vec![0.0; 5];
    let t = Instant::now();
    for _ in 0..300 {
        let next: Vec<f64> = (0..5).map(|_| rng.range(-1500.0, 500.0)).collect();
        for k in 1..=10 {
            let a = k as f64 / 10.0;
            let v: Vec<f64> = prev.iter().zip(&next).map(|(p, q)| p + a * (q - p)).collect();
            wn += 1;
            match solver.solve_into(&r.problem(&v).unwrap(), &mut shape) {
                Ok(()) => {
                    if shape.stats().approximate {
                        wa += 1;
                    }
                }
                Err(e) => {
                    wf += 1;
                    println!("warm fail {:?}: {e}", v);
                    shape = Shape::default();
                }
            }
        }
        prev = next;
    }
    println!(
        "warm ramps: {wf} errors, {wa} approximate of {wn}; {:.1} µs/solve",
        t.elapsed().as_secs_f64() * 1e6 / wn as f64
    );
}
