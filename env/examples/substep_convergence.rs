//! Displacement per cycle against the phase stepping (accuracy aid):
//! `substep_convergence [gait|voltage] [cycles]`. Runs forward-gait cycles (1 000 by
//! default) from flat with random arch voltages — `gait`: fractions of the tallest forward
//! arch (as `action_mode = "gait_fraction"`), `voltage`: any command voltages (as random
//! RoofCrawl actions) — at 64 fixed sub-steps (with their bisection) as the reference, at
//! fewer fixed sub-steps and with adaptive steps, and prints per stepping the cost per cycle
//! (µs, solves, factorisations), the error quantiles of the displacement and, under a
//! sinusoidal roof, how far the worst clearance of a cycle is over-estimated (its `Δy_max`
//! below the reference's), and how many cycles the near-tie flag marks ambiguous, of all and
//! of those off by more than 20 µm.
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Gait, PhaseSteps, Roof, RoofLoss};
use std::time::Instant;

/// A cycle this far (m) from the reference counts as off, for the ambiguity flag's check.
const FAR_OFF: f64 = 20e-6;

/// One stepping's results over all cycles.
struct Run {
    displacement: Vec<f64>,
    worst_delta: Vec<f64>,
    us: f64,
    solves: f64,
    factorizations: f64,
    /// Per cycle: whether an anchor was ambiguous, and the summed near-tie spread (m).
    ambiguous: Vec<(bool, f64)>,
}

fn run(robot: &Robot, options: CrawlOptions, actions: &[Vec<f64>], roof: &Roof) -> Run {
    let mut c = Crawler::new(robot.clone(), options, 0.0).unwrap();
    let before = c.counters();
    let t = Instant::now();
    let mut ambiguous = Vec::with_capacity(actions.len());
    let displacement: Vec<f64> = actions
        .iter()
        .map(|a| {
            c.reset(0.0, None).unwrap();
            let r = c.run_cycle(&Gait::forward(a).unwrap(), None, |_, _| {}).unwrap();
            ambiguous.push((r.ambiguous, r.ambiguity));
            r.displacement
        })
        .collect();
    let us = t.elapsed().as_secs_f64() * 1e6 / actions.len() as f64;
    let after = c.counters();
    let per = |a: u64, b: u64| (a - b) as f64 / actions.len() as f64;
    let loss = RoofLoss::default();
    let worst_delta = actions
        .iter()
        .map(|a| {
            c.reset(0.0, None).unwrap();
            let r = c.run_cycle(&Gait::forward(a).unwrap(), Some((roof, &loss)), |_, _| {}).unwrap();
            r.worst_delta.unwrap_or(f64::NEG_INFINITY)
        })
        .collect();
    Run {
        displacement,
        worst_delta,
        us,
        solves: per(after.solves, before.solves),
        factorizations: per(after.factorizations, before.factorizations),
        ambiguous,
    }
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "gait".into());
    let cycles: usize = std::env::args().nth(2).map(|a| a.parse().expect("cycles: a number")).unwrap_or(1000);
    let robot = Robot::default_robot();
    let lim = robot.limits;
    let mut rng = Rng::seed_from_u64(3);
    let mut arch = |k: usize| match mode.as_str() {
        "gait" => rng.range(0.0, 1.0) * if k == 2 { lim.min } else { lim.max },
        "voltage" => lim.from_unit(rng.range(-1.0, 1.0)),
        other => panic!("unknown mode '{other}': gait or voltage"),
    };
    let actions: Vec<Vec<f64>> = (0..cycles).map(|_| (0..5).map(&mut arch).collect()).collect();
    let roof = Roof::sinusoidal(0.1, 1.3, 0.0145, 0.002, 0.23, 0.4).unwrap();
    let fixed = |n: usize| CrawlOptions { phase_steps: PhaseSteps::Fixed, substeps: n, ..CrawlOptions::default() };
    let adaptive =
        |tolerance: f64| CrawlOptions { phase_steps: PhaseSteps::Adaptive { tolerance }, ..CrawlOptions::default() };
    let reference = run(&robot, fixed(64), &actions, &roof);
    let mean = reference.displacement.iter().map(|x| x.abs()).sum::<f64>() / cycles as f64;
    println!("{mode}, {cycles} cycles: mean |displacement| {:.4} mm per cycle (64 fixed sub-steps)", mean * 1e3);
    let steppings: Vec<(String, CrawlOptions)> = [128, 64, 16, 8, 4]
        .into_iter()
        .map(|n| (format!("fixed {n:2}"), fixed(n)))
        .chain([2e-6, 0.5e-6, 0.1e-6].into_iter().map(|t| (format!("adaptive {:.1} µm", t * 1e6), adaptive(t))))
        .collect();
    for (label, options) in steppings {
        let r = if options == fixed(64) { None } else { Some(run(&robot, options, &actions, &roof)) };
        let r = r.as_ref().unwrap_or(&reference);
        let mut e: Vec<f64> = r.displacement.iter().zip(&reference.displacement).map(|(a, b)| (a - b).abs()).collect();
        e.sort_by(f64::total_cmp);
        let q = |p: f64| e[((e.len() - 1) as f64 * p) as usize] * 1e6;
        let optimistic = r
            .worst_delta
            .iter()
            .zip(&reference.worst_delta)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .fold(0.0f64, |m, (a, b)| m.max(b - a));
        let marker = if options == CrawlOptions::default() { " (default)" } else { "" };
        let flagged = r.ambiguous.iter().filter(|a| a.0).count();
        let off: Vec<bool> =
            r.displacement.iter().zip(&reference.displacement).map(|(a, b)| (a - b).abs() > FAR_OFF).collect();
        let off_flagged = off.iter().zip(&r.ambiguous).filter(|(o, a)| **o && a.0).count();
        let off_count = off.iter().filter(|o| **o).count();
        println!(
            "{label}{marker}: {:6.0} µs/cycle, {:5.1} solves, {:6.1} factorisations; |d − d_ref| µm: median {:.3} \
             p90 {:.3} p99 {:.2} max {:.1}; clearance over-estimated by ≤ {:.2} µm; {} ambiguous, of the {} off by > 20 µm {} flagged",
            r.us,
            r.solves,
            r.factorizations,
            q(0.5),
            q(0.9),
            q(0.99),
            q(1.0),
            optimistic * 1e6,
            flagged,
            off_count,
            off_flagged
        );
    }
}
