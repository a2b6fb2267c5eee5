//! What the exact crawl costs, by elastica resolution: `fidelity_cost [cycles]`. For 300,
//! 150, 100 and 60 elements, the wall time of a cold and of a warm elastica solve of the large
//! arch, and of exact forward-gait cycles with random arches (from a seeded stream), with the
//! largest height difference of the arch from the 300-element solution.
use inchworm::elastica::{solve_elastica, ElasticaOptions};
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Fidelity, Gait};
use std::time::Instant;

fn main() {
    let cycles: usize = std::env::args().nth(1).map(|a| a.parse().expect("cycles: a number")).unwrap_or(20);
    let robot = Robot::default_robot();
    let arch = [-950.0, -1500.0, -1430.0, -1290.0, -1380.0];
    let near: Vec<f64> = arch.iter().map(|v| v * 0.98).collect();
    let problem = robot.problem(&arch).unwrap();
    let reference = solve_elastica(&problem, &ElasticaOptions::default(), None).unwrap();
    for segments in [300, 150, 100, 60] {
        let options = ElasticaOptions { segments, ..ElasticaOptions::default() };
        let t = Instant::now();
        let cold = solve_elastica(&problem, &options, None).unwrap();
        let cold_ms = t.elapsed().as_secs_f64() * 1e3;
        let warm_from = solve_elastica(&robot.problem(&near).unwrap(), &options, None).unwrap();
        let t = Instant::now();
        let warm = solve_elastica(&problem, &options, Some(&warm_from)).unwrap();
        let warm_ms = t.elapsed().as_secs_f64() * 1e3;
        let off = (0..=400)
            .map(|k| reference.length() * k as f64 / 400.0)
            .fold(0.0f64, |m, s| m.max((cold.height(s) - reference.height(s)).abs()));
        let mut c = Crawler::new(
            robot.clone(),
            CrawlOptions { fidelity: Fidelity::Exact, elastica: options, ..CrawlOptions::default() },
            0.0,
        )
        .unwrap();
        let mut rng = Rng::seed_from_u64(7);
        let t = Instant::now();
        for _ in 0..cycles {
            let v: Vec<f64> = (0..5).map(|_| robot.limits.from_unit(rng.range(-1.0, 1.0))).collect();
            c.run_cycle(&Gait::forward(&v).unwrap(), None, |_, _| {}).unwrap();
        }
        let cycle_ms = t.elapsed().as_secs_f64() * 1e3 / cycles as f64;
        let counters = c.counters();
        println!(
            "{segments} elements: cold {cold_ms:.2} ms ({} Newton), warm {warm_ms:.2} ms ({} Newton), \
             {cycle_ms:.1} ms per random exact cycle ({:.1} exact solves), arch off by {:.3} µm",
            cold.iterations(),
            warm.iterations(),
            counters.exact_solves as f64 / cycles as f64,
            off * 1e6
        );
    }
}
