//! Adaptive phase steps (`PhaseSteps::Adaptive`) against fixed sub-steps: the displacement
//! per cycle agrees with a fine fixed-step reference, results are deterministic, a repeated
//! cycle is taken from the memory, a restored snapshot gives the very same records, and the
//! options reach the simulator from an env config.

use inchworm::math::Rng;
use inchworm::rl::{Env, EnvConfig, TaskKind};
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Gait, PhaseSteps, Roof, RoofLoss};

fn adaptive() -> CrawlOptions {
    CrawlOptions { phase_steps: PhaseSteps::ADAPTIVE, ..CrawlOptions::default() }
}

fn fixed(substeps: usize) -> CrawlOptions {
    CrawlOptions { phase_steps: PhaseSteps::Fixed, substeps, ..CrawlOptions::default() }
}

/// Arch voltages of `count` forward gaits: fractions of the tallest arch (`gait`) or any
/// command voltages.
fn arches(gait: bool, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let limits = Robot::default_robot().limits;
    let mut rng = Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            (0..5)
                .map(|k| match gait {
                    true => rng.range(0.0, 1.0) * if k == 2 { limits.min } else { limits.max },
                    false => limits.from_unit(rng.range(-1.0, 1.0)),
                })
                .collect()
        })
        .collect()
}

/// Displacement per cycle from flat of each gait, and the solves it took in all.
fn displacements(options: CrawlOptions, gaits: &[Vec<f64>]) -> (Vec<f64>, u64) {
    let mut c = Crawler::new(Robot::default_robot(), options, 0.0).unwrap();
    let d = gaits
        .iter()
        .map(|v| {
            c.reset(0.0, None).unwrap();
            c.run_cycle(&Gait::forward(v).unwrap(), None, |_, _| {}).unwrap().displacement
        })
        .collect();
    (d, c.counters().solves)
}

fn sorted_errors(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut e: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x - y).abs()).collect();
    e.sort_by(f64::total_cmp);
    e
}

#[test]
fn adaptive_steps_agree_with_fine_fixed_steps_on_random_gaits() {
    let gaits = arches(true, 40, 5);
    let ((reference, _), (coarse, solves)) = (displacements(fixed(64), &gaits), displacements(adaptive(), &gaits));
    let e = sorted_errors(&coarse, &reference);
    let (median, p90) = (e[20], e[36]);
    assert!(median <= 0.5e-6, "median |d_adaptive − d64| = {median:e} m");
    assert!(p90 <= 20e-6, "90th percentile |d_adaptive − d64| = {p90:e} m");
    let mean: f64 = reference.iter().map(|d| d.abs()).sum::<f64>() / reference.len() as f64;
    assert!(mean > 3e-4, "the gaits do move: {mean:e} m");
    // The cost follows the events: ~47 solves per such cycle in 1 000 (substep_convergence
    // gait), against the fine reference's ~320.
    assert!(solves < 40 * 80, "{solves} solves for 40 cycles");
}

#[test]
fn adaptive_steps_agree_with_fixed_steps_on_random_voltages() {
    // Random command voltages hold near-ties of the friction weights whose outcome even the
    // fine fixed step does not settle (64 and 128 sub-steps differ by up to 0.3 mm on a few
    // cycles in 1 000): the bulk must agree, the tail is reported by the benchmark.
    let gaits = arches(false, 30, 6);
    let ((reference, _), (coarse, _)) = (displacements(fixed(64), &gaits), displacements(adaptive(), &gaits));
    let e = sorted_errors(&coarse, &reference);
    assert!(e[15] <= 1e-6, "median |d_adaptive − d64| = {:e} m", e[15]);
}

/// Every record of one cycle, as bits.
fn records(c: &mut Crawler, gait: &Gait, roof: Option<(&Roof, &RoofLoss)>) -> Vec<[u64; 4]> {
    let mut out = Vec::new();
    c.run_cycle(gait, roof, |r, _| {
        let delta = r.clearance.map_or(0.0, |c| c.delta_max);
        out.push([r.fraction.to_bits(), r.back_x.to_bits(), r.shift.to_bits(), delta.to_bits()]);
    })
    .unwrap();
    out
}

#[test]
fn adaptive_cycles_are_deterministic_and_restore_bit_exactly() {
    let roof = Roof::sinusoidal(0.1, 1.3, 0.0145, 0.002, 0.23, 0.4).unwrap();
    let loss = RoofLoss::default();
    let gaits: Vec<Gait> = arches(false, 4, 7).iter().map(|v| Gait::forward(v).unwrap()).collect();
    let mut a = Crawler::new(Robot::default_robot(), adaptive(), 0.0).unwrap();
    let mut b = Crawler::new(Robot::default_robot(), adaptive(), 0.0).unwrap();
    for g in &gaits {
        assert_eq!(records(&mut a, g, Some((&roof, &loss))), records(&mut b, g, Some((&roof, &loss))));
    }
    // A simulator restored from a's state has its shapes but none of its moves: it anchors
    // again and must land on the very same records.
    let mut restored = Crawler::new(Robot::default_robot(), adaptive(), 0.0).unwrap();
    restored.restore(&a.state()).unwrap();
    let g = &gaits[0];
    let (ra, rr) = (records(&mut a, g, Some((&roof, &loss))), records(&mut restored, g, Some((&roof, &loss))));
    assert!(ra.len() > 20, "{} records", ra.len());
    assert_eq!(ra, rr);
}

#[test]
fn a_repeated_adaptive_cycle_costs_no_factorisation() {
    let g = Gait::forward(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
    let mut c = Crawler::new(Robot::default_robot(), adaptive(), 0.0).unwrap();
    for _ in 0..2 {
        c.run_cycle(&g, None, |_, _| {}).unwrap();
    }
    let before = c.counters().factorizations;
    let (second, third) = (records(&mut c, &g, None), records(&mut c, &g, None));
    assert_eq!(c.counters().factorizations, before, "the repeated cycles were solved again");
    // The same moves, shifted by one cycle's displacement: the same shifts.
    let shifts = |r: &[[u64; 4]]| r.iter().map(|x| (x[0], x[2])).collect::<Vec<_>>();
    assert_eq!(shifts(&second), shifts(&third));
}

#[test]
fn env_configs_choose_the_phase_steps() {
    let crawl = |json: &str| Env::new(TaskKind::RoofCrawl, &EnvConfig::from_json(json).unwrap());
    assert!(crawl(r#"{"phase_tolerance_um": 1.0}"#).is_ok());
    assert!(crawl(r#"{"substeps": 4}"#).is_ok());
    for (json, words) in [
        (r#"{"phase_tolerance_um": 1.0, "substeps": 4}"#, "exclude"),
        (r#"{"phase_tolerance_um": 0.0}"#, "positive"),
        (r#"{"phase_tolerance_um": -3.0}"#, "positive"),
    ] {
        let e = crawl(json).err().unwrap_or_else(|| panic!("{json} was accepted")).to_string();
        assert!(e.contains("phase_tolerance_um") && e.contains(words), "{json}: {e}");
    }
    let bad = CrawlOptions { phase_steps: PhaseSteps::Adaptive { tolerance: f64::NAN }, ..CrawlOptions::default() };
    let e = Crawler::new(Robot::default_robot(), bad, 0.0).err().unwrap().to_string();
    assert!(e.contains("phase tolerance"), "{e}");
}
