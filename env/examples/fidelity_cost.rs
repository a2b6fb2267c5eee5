//! What the exact crawl costs and how far it moves, by elastica resolution:
//! `fidelity_cost [cycles] [shapes]`. For 600, 300, 150, 100, 75 and 60 elements: the wall time of
//! a cold and of a warm elastica solve of the large arch; `shapes` random static shapes
//! (seeded voltage sets within the command limits, and the large arch) against the
//! 300-element solution (largest distance of a material point: median, 90th percentile and
//! maximum over the shapes; the largest RMS of the height difference); and `cycles` exact forward-gait cycles with random arches (a seeded stream:
//! both resolutions crawl the same voltages), their displacement per cycle against the
//! 300-element crawl's where neither has a near-tie ambiguity above 0.1 mm.
use inchworm::elastica::{solve_elastica, ElasticaOptions, ElasticaShape};
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Fidelity, Gait};
use std::time::Instant;

/// Points of the shape comparison.
const POINTS: usize = 400;
/// A near-tie ambiguity above this (m) leaves a cycle out of the displacement comparison.
const AMBIGUOUS: f64 = 1e-4;

/// Largest distance between the material points of two shapes (m) and RMS of their height
/// difference (m), over `POINTS` arc lengths.
fn shape_difference(a: &ElasticaShape, b: &ElasticaShape) -> (f64, f64) {
    let (mut max, mut sum) = (0.0f64, 0.0f64);
    for k in 0..POINTS {
        let s = a.length() * k as f64 / (POINTS - 1) as f64;
        let dy = a.height(s) - b.height(s);
        max = max.max(dy.hypot(a.x_of(s) - b.x_of(s)));
        sum += dy * dy;
    }
    (max, (sum / POINTS as f64).sqrt())
}

/// `(displacement, ambiguity)` of each of `cycles` exact cycles with random arches, and the
/// wall time and exact solves per cycle.
fn crawl(robot: &Robot, options: ElasticaOptions, cycles: usize) -> (Vec<(f64, f64)>, f64, f64) {
    let mut c = Crawler::new(
        robot.clone(),
        CrawlOptions { fidelity: Fidelity::Exact, elastica: options, ..CrawlOptions::default() },
        0.0,
    )
    .unwrap();
    let mut rng = Rng::seed_from_u64(7);
    let t = Instant::now();
    let moves = (0..cycles)
        .map(|_| {
            let v: Vec<f64> = (0..5).map(|_| robot.limits.from_unit(rng.range(-1.0, 1.0))).collect();
            let r = c.run_cycle(&Gait::forward(&v).unwrap(), None, |_, _| {}).unwrap();
            (r.displacement, r.ambiguity)
        })
        .collect();
    let ms = t.elapsed().as_secs_f64() * 1e3 / cycles.max(1) as f64;
    (moves, ms, c.counters().exact_solves as f64 / cycles.max(1) as f64)
}

fn main() {
    let arg = |i: usize, default: usize| -> usize {
        std::env::args().nth(i).map(|a| a.parse().expect("a number")).unwrap_or(default)
    };
    let (cycles, shapes) = (arg(1, 20), arg(2, 40));
    let robot = Robot::default_robot();
    let arch = [-950.0, -1500.0, -1430.0, -1290.0, -1380.0];
    let near: Vec<f64> = arch.iter().map(|v| v * 0.98).collect();
    let mut rng = Rng::seed_from_u64(16);
    let mut sets: Vec<Vec<f64>> = vec![arch.to_vec()];
    sets.extend((0..shapes).map(|_| (0..5).map(|_| robot.limits.from_unit(rng.range(-1.0, 1.0))).collect()));
    let solve_all = |options: &ElasticaOptions| -> Vec<Option<ElasticaShape>> {
        sets.iter().map(|v| solve_elastica(&robot.problem(v).unwrap(), options, None).ok()).collect()
    };
    let reference = solve_all(&ElasticaOptions::default());
    let (reference_moves, _, _) = crawl(&robot, ElasticaOptions::default(), cycles);
    for segments in [600, 300, 150, 100, 75, 60] {
        let options = ElasticaOptions { segments, ..ElasticaOptions::default() };
        let problem = robot.problem(&arch).unwrap();
        let t = Instant::now();
        let cold = solve_elastica(&problem, &options, None).unwrap();
        let cold_ms = t.elapsed().as_secs_f64() * 1e3;
        let warm_from = solve_elastica(&robot.problem(&near).unwrap(), &options, None).unwrap();
        let t = Instant::now();
        let warm = solve_elastica(&problem, &options, Some(&warm_from)).unwrap();
        let warm_ms = t.elapsed().as_secs_f64() * 1e3;
        let (mut distances, mut worst_rms, mut failed) = (Vec::new(), 0.0f64, 0);
        for (mine, theirs) in solve_all(&options).iter().zip(&reference) {
            match (mine, theirs) {
                (Some(a), Some(b)) => {
                    let (max, rms) = shape_difference(a, b);
                    distances.push(max);
                    worst_rms = worst_rms.max(rms);
                }
                _ => failed += 1,
            }
        }
        distances.sort_by(f64::total_cmp);
        let quantile = |q: f64| distances.get(((distances.len() as f64 - 1.0) * q) as usize).copied().unwrap_or(0.0);
        let (moves, cycle_ms, solves) = crawl(&robot, options, cycles);
        let compared: Vec<f64> = moves
            .iter()
            .zip(&reference_moves)
            .filter(|(a, b)| a.1.max(b.1) <= AMBIGUOUS)
            .map(|(a, b)| (a.0 - b.0).abs())
            .collect();
        let move_worst = compared.iter().fold(0.0f64, |m, &d| m.max(d));
        println!(
            "{segments} elements: cold {cold_ms:.2} ms ({} Newton), warm {warm_ms:.2} ms ({} Newton); {} shapes vs 300: \
             point distance median / 90 % / max {:.3} / {:.3} / {:.3} µm, max height RMS {:.3} µm ({failed} unsolved); \
             {cycles} random exact cycles: {cycle_ms:.1} ms and {solves:.1} exact solves per cycle, displacement per \
             cycle vs 300 at most {:.3} µm ({} cycles without near-tie)",
            cold.iterations(),
            warm.iterations(),
            sets.len(),
            quantile(0.5) * 1e6,
            quantile(0.9) * 1e6,
            quantile(1.0) * 1e6,
            worst_rms * 1e6,
            move_worst * 1e6,
            compared.len()
        );
    }
}
