//! The benchmark workloads of `benches/solver.rs` and `benches/crawl.rs` as a plain loop, for
//! profilers (callgrind, perf): `workloads <name> [repetitions]` with `name` one of `cold`,
//! `warm`, `ramp` (the 1/8 gait-ramp sub-steps), `cycle8` (repeated gait cycles), `arch`
//! (arch changing every cycle), `random5` (arch ± 5 % every cycle). Prints µs per repetition.
//!
//! `valgrind --tool=callgrind target/release/examples/workloads ramp 200`
use inchworm::beam::{Shape, ShapeSolver, SolverOptions};
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use std::hint::black_box;
use std::time::Instant;

const ARCH: [f64; 5] = [300.0, 258.0, -1292.0, 258.0, 300.0];

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "ramp".into());
    let reps: usize = std::env::args().nth(2).map(|a| a.parse().unwrap()).unwrap_or(1000);
    let robot = Robot::default_robot();
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    let problem = robot.problem(&ARCH).unwrap();
    let mut run: Box<dyn FnMut()> = match name.as_str() {
        "cold" => Box::new(move || {
            black_box(solver.solve(&problem).unwrap());
        }),
        "warm" => {
            let mut shape = solver.solve(&problem).unwrap();
            Box::new(move || solver.solve_into(&problem, &mut shape).unwrap())
        }
        "ramp" => {
            let states = [[520.0, 0.0, 0.0, 0.0, 0.0], [520.0, 520.0, -1500.0, 520.0, 0.0]];
            let ramp: Vec<_> = (0..16)
                .map(|k| {
                    let a = if k < 8 { k as f64 / 8.0 } else { (16 - k) as f64 / 8.0 };
                    let v: Vec<f64> = (0..5).map(|i| states[0][i] + a * (states[1][i] - states[0][i])).collect();
                    robot.problem(&v).unwrap()
                })
                .collect();
            let mut shape = Shape::default();
            let mut k = 0;
            Box::new(move || {
                solver.solve_into(&ramp[k % ramp.len()], &mut shape).unwrap();
                k += 1;
            })
        }
        "cycle8" | "arch" | "random5" => {
            let gait = Gait::forward(&[520.0, 520.0, -1500.0, 520.0, 520.0]).unwrap();
            let gaits = [Gait::forward(&ARCH).unwrap(), Gait::forward(&[300.0, 232.0, -1160.0, 232.0, 300.0]).unwrap()];
            let mut crawler = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
            crawler.run_cycle(&gait, None, |_, _| {}).unwrap();
            let mut rng = Rng::seed_from_u64(7);
            let mut k = 0;
            Box::new(move || {
                k += 1;
                let g = match name.as_str() {
                    "cycle8" => gait.clone(),
                    "arch" => gaits[k % 2].clone(),
                    _ => Gait::forward(&ARCH.map(|x| x * (1.0 + rng.range(-0.05, 0.05)))).unwrap(),
                };
                black_box(crawler.run_cycle(&g, None, |_, _| {}).unwrap().displacement);
            })
        }
        other => panic!("unknown workload {other}"),
    };
    let t = Instant::now();
    for _ in 0..reps {
        run();
    }
    println!("{:.2} µs per repetition", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
}
