//! Per-phase displacements of the worst random-voltage cycles against sub-steps (diagnosis aid).
use inchworm::math::Rng;
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Gait, PhaseSteps};

fn main() {
    let robot = Robot::default_robot();
    let lim = robot.limits;
    let mut rng = Rng::seed_from_u64(3);
    let actions: Vec<Vec<f64>> =
        (0..200).map(|_| (0..5).map(|_| lim.from_unit(rng.range(-1.0, 1.0))).collect()).collect();
    let run = |o: CrawlOptions, a: &[f64]| {
        let mut c = Crawler::new(robot.clone(), o, 0.0).unwrap();
        let r = c.run_cycle(&Gait::forward(a).unwrap(), None, |_, _| {}).unwrap();
        (
            r.displacement,
            r.phases.iter().map(|p| (p.back * 1e6, p.ambiguity * 1e6, p.anchors.len())).collect::<Vec<_>>(),
        )
    };
    let fixed = |n| CrawlOptions { substeps: n, ..CrawlOptions::default() };
    let mut worst: Vec<(f64, usize)> =
        actions.iter().enumerate().map(|(i, a)| ((run(fixed(8), a).0 - run(fixed(64), a).0).abs(), i)).collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    for &(e, i) in worst.iter().take(3) {
        println!("cycle {i}: error {:.1} µm, voltages {:?}", e * 1e6, actions[i]);
        for (label, o) in [
            ("64", fixed(64)),
            ("128", fixed(128)),
            ("256", fixed(256)),
            ("8", fixed(8)),
            ("adaptive", CrawlOptions { phase_steps: PhaseSteps::ADAPTIVE, ..CrawlOptions::default() }),
        ] {
            let (d, phases) = run(o, &actions[i]);
            println!("  {label:>8}: {:.2} µm; phases (back µm, ambiguity µm, anchors) {:.2?}", d * 1e6, phases);
        }
    }
}
