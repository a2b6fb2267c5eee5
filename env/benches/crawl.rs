//! Crawl benchmarks, one core: `cargo bench -p inchworm --bench crawl`.

use criterion::{criterion_group, criterion_main, Criterion};
use inchworm::beam::{Shape, ShapeSolver, SolverOptions};
use inchworm::math::Rng;
use inchworm::rl::{EnvConfig, RoofCrawl, Task};
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler, Roof, RoofLoss};
use std::hint::black_box;

fn crawl_benches(c: &mut Criterion) {
    let robot = Robot::default_robot();
    let gait = Gait::forward(&[520.0, 520.0, -1500.0, 520.0, 520.0]).unwrap();
    for substeps in [8, 4] {
        let mut crawler =
            Crawler::new(robot.clone(), CrawlOptions { substeps, ..CrawlOptions::default() }, 0.0).unwrap();
        crawler.run_cycle(&gait, None, |_, _| {}).unwrap();
        c.bench_function(&format!("gait cycle, {substeps} sub-steps/phase, repeated voltages"), |b| {
            b.iter(|| black_box(crawler.run_cycle(&gait, None, |_, _| {}).unwrap().displacement))
        });
    }
    // A policy changing the arch every cycle (two alternating arches).
    let gaits = [
        Gait::forward(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap(),
        Gait::forward(&[300.0, 232.0, -1160.0, 232.0, 300.0]).unwrap(),
    ];
    let mut crawler = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    let mut k = 0;
    c.bench_function("gait cycle, 8 sub-steps/phase, arch changing every cycle", |b| {
        b.iter(|| {
            k += 1;
            black_box(crawler.run_cycle(&gaits[k % 2], None, |_, _| {}).unwrap().displacement)
        })
    });
    c.bench_function("gait cycle, 8 sub-steps/phase, from a fresh simulator", |b| {
        b.iter(|| {
            let mut fresh = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
            black_box(fresh.run_cycle(&gait, None, |_, _| {}).unwrap().displacement)
        })
    });
}

/// The simulation cost of changing actions (issue 15): a warm solve at a small voltage
/// change, RoofCrawl steps with random and with repeated actions, the roof clearance of a
/// shape. Prints each step workload's solves and factorisations per step (the counters, not
/// only the time).
fn step_cost_benches(c: &mut Criterion) {
    let robot = Robot::default_robot();
    // Two states 1/64 of the gait ramp apart, with the same contact structure.
    let at = |a: f64| robot.problem(&[520.0, 520.0 * a, -1500.0 * a, 520.0 * a, 0.0]).unwrap();
    let problems = [at(0.75), at(0.75 + 1.0 / 64.0)];
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    let mut shape = Shape::default();
    solver.solve_into(&problems[0], &mut shape).unwrap();
    let (mut k, before) = (0, solver.factorizations());
    c.bench_function("warm solve, 1/64 of the gait ramp", |b| {
        b.iter(|| {
            k += 1;
            solver.solve_into(&problems[k % 2], &mut shape).unwrap();
            black_box(shape.peak())
        })
    });
    println!("warm solve: {:.2} factorisations per solve", (solver.factorizations() - before) as f64 / k as f64);
    for workload in ["random", "repeated"] {
        let mut task = RoofCrawl::new(&EnvConfig::default()).unwrap();
        let mut rng = Rng::seed_from_u64(11);
        let mut obs = vec![0.0f32; task.observation_space().len()];
        task.reset(&mut rng, &mut obs).unwrap();
        let limits = task.voltage_limits();
        let tallest = [limits.max, limits.max, limits.min, limits.max, limits.max];
        let (before, mut steps) = (task.crawler().counters(), 0u64);
        c.bench_function(&format!("RoofCrawl step, {workload} actions"), |b| {
            b.iter(|| {
                let v: Vec<f64> = match workload {
                    "random" => (0..5).map(|_| limits.from_unit(rng.range(-1.0, 1.0))).collect(),
                    _ => tallest.to_vec(),
                };
                let out = task.step(&v, &mut obs).unwrap();
                steps += 1;
                if out.terminated {
                    task.reset(&mut rng, &mut obs).unwrap();
                }
                black_box(out.reward)
            })
        });
        let after = task.crawler().counters();
        println!(
            "RoofCrawl step, {workload} actions: {:.1} solves, {:.1} factorisations per step",
            (after.solves - before.solves) as f64 / steps as f64,
            (after.factorizations - before.factorizations) as f64 / steps as f64
        );
    }
    cycle_benches(c, &robot);
    // The observation of a RoofCrawl step (the roof's cells under and ahead of the robot).
    let mut task = RoofCrawl::new(&EnvConfig::default()).unwrap();
    let mut obs = vec![0.0f32; task.observation_space().len()];
    task.reset(&mut Rng::seed_from_u64(3), &mut obs).unwrap();
    c.bench_function("RoofCrawl observation", |b| {
        b.iter(|| {
            task.observe(&mut obs).unwrap();
            black_box(obs[0])
        })
    });
    // The clearance of an arched shape under a low sloping roof (every element examined).
    let mut crawler = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    crawler.move_to(&[520.0, 520.0, -1500.0, 520.0, 0.0], None, None, 0, |_, _| {}).unwrap();
    let roof = Roof::new("slope", vec![(-0.1, 0.03), (0.3, 0.02), (0.7, 0.025)]).unwrap();
    let loss = RoofLoss::default();
    c.bench_function("roof clearance of one shape (sloping roof)", |b| {
        b.iter(|| black_box(crawler.clearance(&roof, &loss).delta_max))
    });
}

/// Gait cycles under a long wavy roof (with the clearance of every sample): the same
/// arch every cycle (taken from the cycle memory), and a random arch every cycle; prints the
/// factorisations per cycle of each (a counter, not only a time).
fn cycle_benches(c: &mut Criterion, robot: &Robot) {
    // 100 m of roof, so that the crawl stays under it for every iteration criterion runs.
    let roof = Roof::sinusoidal(-0.5, 99.0, 0.016, 0.003, 0.3, 0.0).unwrap();
    let loss = RoofLoss::default();
    let limits = robot.limits;
    let mut rng = Rng::seed_from_u64(7);
    for workload in ["a repeated cycle", "a random-action cycle"] {
        let mut crawler = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
        let repeated = Gait::forward(&[limits.max, limits.max, limits.min, limits.max, limits.max]).unwrap();
        crawler.run_cycle(&repeated, Some((&roof, &loss)), |_, _| {}).unwrap();
        let (before, mut cycles) = (crawler.counters(), 0u64);
        c.bench_function(&format!("{workload}, 8 sub-steps/phase, under a wavy roof"), |b| {
            b.iter(|| {
                let gait = if workload == "a repeated cycle" {
                    repeated.clone()
                } else {
                    let v: Vec<f64> = (0..5).map(|_| limits.from_unit(rng.range(-1.0, 1.0))).collect();
                    Gait::forward(&v).unwrap()
                };
                cycles += 1;
                black_box(crawler.run_cycle(&gait, Some((&roof, &loss)), |_, _| {}).unwrap().displacement)
            })
        });
        let after = crawler.counters();
        println!(
            "{workload}: {:.1} solves, {:.1} factorisations per cycle",
            (after.solves - before.solves) as f64 / cycles as f64,
            (after.factorizations - before.factorizations) as f64 / cycles as f64
        );
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_millis(500));
    targets = crawl_benches, step_cost_benches
}
criterion_main!(benches);
