//! Displacement per cycle against sub-steps per phase (accuracy aid):
//! `substep_convergence [gait|voltage]`. Runs 300 forward-gait cycles from flat with random
//! arch voltages — `gait`: fractions of the tallest forward arch (as `action_mode =
//! "gait_fraction"`), `voltage`: any command voltages (as random RoofCrawl actions) — at 64
//! sub-steps as the reference and at fewer, and prints the cost per cycle and the error
//! quantiles of the displacement.
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use std::time::Instant;

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "gait".into());
    let robot = Robot::default_robot();
    let lim = robot.limits;
    let mut rng = Rng::seed_from_u64(3);
    let mut arch = |k: usize| match mode.as_str() {
        "gait" => rng.range(0.0, 1.0) * if k == 2 { lim.min } else { lim.max },
        "voltage" => lim.from_unit(rng.range(-1.0, 1.0)),
        other => panic!("unknown mode '{other}': gait or voltage"),
    };
    let actions: Vec<Vec<f64>> = (0..300).map(|_| (0..5).map(&mut arch).collect()).collect();
    let mut reference = Vec::new();
    for n in [64usize, 16, 8, 4, 2, 1] {
        let mut c = Crawler::new(robot.clone(), CrawlOptions { substeps: n, ..CrawlOptions::default() }, 0.0).unwrap();
        let t = Instant::now();
        let d: Vec<f64> = actions
            .iter()
            .map(|a| {
                c.reset(0.0, None).unwrap();
                c.run_cycle(&Gait::forward(a).unwrap(), None, |_, _| {}).unwrap().displacement
            })
            .collect();
        let us = t.elapsed().as_secs_f64() * 1e6 / actions.len() as f64;
        if n == 64 {
            reference = d.clone();
            let mean = d.iter().map(|x| x.abs()).sum::<f64>() / d.len() as f64;
            println!("{mode}: mean |displacement| {:.4} mm per cycle", mean * 1e3);
        }
        let mut e: Vec<f64> = d.iter().zip(&reference).map(|(a, b)| (a - b).abs()).collect();
        e.sort_by(f64::total_cmp);
        let q = |p: f64| e[((e.len() - 1) as f64 * p) as usize] * 1e6;
        println!(
            "{n:2} sub-steps: {us:6.0} µs/cycle; |d − d64| µm: median {:.3} p90 {:.3} p99 {:.2} max {:.1}",
            q(0.5),
            q(0.9),
            q(0.99),
            q(1.0)
        );
    }
}
