//! Warm solves along the gait ramp of `benches/solver.rs` ("warm, gait sub-step (1/8
//! ramp)"), twice round: per solve the time, factorisations, Newton passes, whether the warm
//! search restarted cold, and the contacts. `ramp_stats K` traces solve K (its steps go to
//! stderr as `tracing` debug events).
//!
//! `cargo run --release --example ramp_stats`
use inchworm::beam::*;
use inchworm::robot::Robot;
use std::time::Instant;
fn main() {
    tracing_subscriber::fmt().with_max_level(tracing::Level::DEBUG).with_writer(std::io::stderr).without_time().init();
    let robot = Robot::default_robot();
    let states = [[520.0, 0.0, 0.0, 0.0, 0.0], [520.0, 520.0, -1500.0, 520.0, 0.0]];
    let trace_k: i64 = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(-1);
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    let mut shape = Shape::default();
    for k in 0..32 {
        let a = if k % 16 < 8 { (k % 16) as f64 / 8.0 } else { (16 - k % 16) as f64 / 8.0 };
        let v: Vec<f64> = (0..5).map(|i| states[0][i] + a * (states[1][i] - states[0][i])).collect();
        let p = robot.problem(&v).unwrap();
        if k == trace_k {
            solver = ShapeSolver::new(SolverOptions { trace: true, ..Default::default() }).unwrap();
        }
        let t = Instant::now();
        solver.solve_into(&p, &mut shape).unwrap();
        let dt = t.elapsed().as_secs_f64() * 1e6;
        if k == trace_k {
            solver = ShapeSolver::new(SolverOptions::default()).unwrap();
        }
        let st = shape.stats();
        println!(
            "{k:2} a={a:.3} {dt:7.1} µs fact {:3} ref {:3} restarted {} contacts {:?}",
            st.factorizations,
            st.refinements,
            st.restarted,
            shape
                .contacts()
                .iter()
                .map(|c| format!("{:?}{:.2}-{:.2}", c.kind, c.start * 100.0, c.end * 100.0))
                .collect::<Vec<_>>()
        );
    }
}
