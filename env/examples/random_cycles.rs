//! Cost of gait cycles whose arch voltages change every cycle, as under a learning policy:
//! uniformly random voltages in the command limits, and small noise around one arch.
//!
//! `cargo run --release --example random_cycles`
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use std::time::Instant;

fn main() {
    let robot = Robot::default_robot();
    for substeps in [8, 4, 2] {
        for (label, noise) in [("uniform in limits", None), ("arch ± 5 %", Some(0.05)), ("arch ± 20 %", Some(0.2))] {
            let mut rng = Rng::seed_from_u64(7);
            let opts = CrawlOptions { substeps, ..CrawlOptions::default() };
            let mut crawler = Crawler::new(robot.clone(), opts, 0.0).unwrap();
            let n = 2000;
            let (mut approx, mut errors) = (0usize, 0usize);
            let t = Instant::now();
            for _ in 0..n {
                let v: Vec<f64> = match noise {
                    None => (0..5).map(|_| rng.range(-1500.0, 500.0)).collect(),
                    Some(f) => [300.0, 258.0, -1292.0, 258.0, 300.0]
                        .iter()
                        .map(|x: &f64| x * (1.0 + rng.range(-f, f)))
                        .collect(),
                };
                let gait = Gait::forward(&v).unwrap();
                match crawler.run_cycle(&gait, None, |_, s| approx += s.stats().approximate as usize) {
                    Ok(_) => {}
                    Err(e) => {
                        errors += 1;
                        if errors < 3 {
                            println!("  error at {v:?}: {e}");
                        }
                        crawler.reset(crawler.back_x(), None).unwrap();
                    }
                }
            }
            println!(
                "{substeps} sub-steps, {label}: {:.1} µs/cycle, {approx} approximate sub-steps, {errors} errors",
                t.elapsed().as_secs_f64() * 1e6 / n as f64
            );
        }
    }
}
