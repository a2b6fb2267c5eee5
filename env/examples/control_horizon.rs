//! Does looking further ahead pay? The one-step roof planner against the receding-horizon
//! planner (2 and 3 cycles ahead, 4 first arches each) on the scenario roofs: each crawls
//! the roof's course in the simulator (under the true roof), the planner seeing the roof
//! from where the robot is. Prints, per roof and planner: cycles to the finish (the back end
//! past the roof's end), collisions, the closest distance to the safety line, the decisions
//! where the horizon took a lower arch than the one-step planner would have at the same place,
//! and the planning cost per decision.
//!
//! `cargo run --release -p inchworm --example control_horizon [max_cycles]`

use inchworm::control::roof_shifted;
use inchworm::control::{RoofPlanner, RoofPlannerOptions};
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use inchworm::sim::{Roof, RoofLoss};
use std::path::PathBuf;
use std::time::Instant;

#[path = "control_common/cpu.rs"]
mod cpu;

/// What one planner did on one course.
struct Run {
    cycles: usize,
    finished: bool,
    back_x: f64,
    collisions: usize,
    closest_m: f64,
    lower_arches: usize,
    ms_per_decision: f64,
    cycles_per_decision: f64,
}

fn crawl(robot: &Robot, roof: &Roof, options: RoofPlannerOptions, max_cycles: usize) -> inchworm::Result<Run> {
    let finish = roof.extent().map_or(1.0, |e| e.1);
    let loss = RoofLoss::default();
    let mut plant = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0)?;
    let looks_ahead = options.horizon_cycles > 1;
    let mut planner = RoofPlanner::new(robot, options)?;
    // What the one-step planner would choose at the same places (not timed).
    let mut one_step = RoofPlanner::new(robot, RoofPlannerOptions::default())?;
    let mut shadow_seconds = 0.0;
    let mut run = Run {
        cycles: 0,
        finished: false,
        back_x: 0.0,
        collisions: 0,
        closest_m: f64::INFINITY,
        lower_arches: 0,
        ms_per_decision: 0.0,
        cycles_per_decision: 0.0,
    };
    let cpu0 = cpu::thread_cpu_seconds();
    let wall0 = Instant::now();
    while plant.back_x() < finish && run.cycles < max_cycles {
        let seen = roof_shifted(roof, -plant.back_x())?;
        let plan = planner.plan(&seen)?;
        if looks_ahead {
            let cpu = cpu::thread_cpu_seconds();
            let greedy = one_step.plan(&seen)?;
            shadow_seconds += cpu.zip(cpu::thread_cpu_seconds()).map_or(0.0, |(a, b)| b - a);
            // Branches lie (θ + 1)/4 apart; the two planners' own Newton answers differ by far less.
            run.lower_arches += usize::from(plan.theta < greedy.theta - 0.01);
        }
        let report = plant.run_cycle(&Gait::forward(&plan.volts)?, Some((roof, &loss)), |_, _| {})?;
        run.cycles += 1;
        run.collisions += usize::from(report.collided);
        if let Some(d) = report.worst_delta {
            run.closest_m = run.closest_m.min(-d);
        }
    }
    let n = run.cycles.max(1) as f64;
    let seconds =
        cpu0.zip(cpu::thread_cpu_seconds()).map_or(wall0.elapsed().as_secs_f64(), |(a, b)| b - a - shadow_seconds);
    run.ms_per_decision = 1e3 * seconds / n;
    run.cycles_per_decision = planner.evaluations() as f64 / n;
    run.finished = plant.back_x() >= finish;
    run.back_x = plant.back_x();
    Ok(run)
}

fn main() -> inchworm::Result<()> {
    let max_cycles: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(8000);
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/roofs");
    let robot = Robot::default_robot();
    println!("| roof | planner | cycles to the finish | collisions | closest (mm) | lower arch than one-step | ms per decision (CPU) | simulated cycles per decision |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|");
    for name in ["paper_step", "slanted", "sinusoidal"] {
        let roof = Roof::from_file(&dir.join(format!("{name}.toml")))?;
        for horizon_cycles in [1, 2, 3] {
            let options = RoofPlannerOptions { horizon_cycles, ..RoofPlannerOptions::default() };
            let run = crawl(&robot, &roof, options, max_cycles)?;
            let label =
                if horizon_cycles == 1 { "one-step".to_string() } else { format!("{horizon_cycles} cycles ahead") };
            let cycles = if run.finished {
                run.cycles.to_string()
            } else {
                format!("> {} (at {:.3} m)", run.cycles, run.back_x)
            };
            println!(
                "| {name} | {label} | {cycles} | {} | {:.3} | {} | {:.2} | {:.1} |",
                run.collisions,
                1e3 * run.closest_m,
                run.lower_arches,
                run.ms_per_decision,
                run.cycles_per_decision
            );
        }
    }
    Ok(())
}
