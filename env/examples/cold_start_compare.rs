//! Crawls with and without `SolverOptions::cold_from_current` (accuracy and cost aid):
//! `cold_start_compare [count]` runs `count` random-voltage gait cycles (as random RoofCrawl
//! actions, each from the last) both ways and prints how far the displacements per cycle
//! differ and the factorisations and time each way needed.
use inchworm::beam::SolverOptions;
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Gait};
use std::time::Instant;

fn main() {
    let count: usize = std::env::args().nth(1).map(|a| a.parse().expect("count: a number")).unwrap_or(300);
    let robot = Robot::default_robot();
    let mut rng = Rng::seed_from_u64(5);
    let gaits: Vec<Gait> = (0..count)
        .map(|_| {
            let v: Vec<f64> = (0..5).map(|_| robot.limits.from_unit(rng.range(-1.0, 1.0))).collect();
            Gait::forward(&v).expect("a forward gait")
        })
        .collect();
    let mut runs = Vec::new();
    for cold_from_current in [false, true] {
        let solver = SolverOptions { cold_from_current, ..SolverOptions::default() };
        let mut crawler = Crawler::new(robot.clone(), CrawlOptions { solver, ..CrawlOptions::default() }, 0.0).unwrap();
        let t = Instant::now();
        let d: Vec<f64> = gaits.iter().map(|g| crawler.run_cycle(g, None, |_, _| {}).unwrap().displacement).collect();
        let us = t.elapsed().as_secs_f64() * 1e6 / count as f64;
        println!(
            "cold_from_current {cold_from_current}: {us:.0} µs and {:.1} factorisations per cycle",
            crawler.counters().factorizations as f64 / count as f64
        );
        runs.push(d);
    }
    let mut errors: Vec<f64> = runs[0].iter().zip(&runs[1]).map(|(a, b)| (a - b).abs() * 1e6).collect();
    errors.sort_by(f64::total_cmp);
    let q = |p: f64| errors[((errors.len() - 1) as f64 * p) as usize];
    println!("|Δ displacement| per cycle, µm: median {:.2e} p99 {:.2e} max {:.2e}", q(0.5), q(0.99), q(1.0));
}
