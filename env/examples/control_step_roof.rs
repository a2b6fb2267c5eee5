//! The design paper's step-roof demonstration with the model-based roof planner: the robot
//! crawls the paper's step roof (1.4 cm over [0.55, 0.95] m, then 0.9 cm to 1.6 m, safety
//! line 1 mm below), the planner choosing each cycle's arch from the roof over the body.
//! Writes the speed against position (`control_step_roof.csv` in the output directory,
//! default `target/`; `baselines/compare.py` draws the same run through the environment)
//! and prints the arches, speeds, closest distances and the planning cost per decision,
//! with the Bayesian-optimisation planner's cost at a sample of the same positions.
//!
//! `cargo run --release -p inchworm --example control_step_roof [roof.toml] [out_dir]`

use inchworm::control::roof_shifted;
use inchworm::control::{BayesOptions, Plan, PlannerMethod, RoofPlanner, RoofPlannerOptions};
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use inchworm::sim::{Roof, RoofLoss};
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[path = "control_common/cpu.rs"]
mod cpu;

/// Cycles at most (the low part needs about 1 000).
const MAX_CYCLES: usize = 6000;
/// The BO planners are timed at every this many cycles.
const BAYES_EVERY: usize = 100;
/// Evaluation budgets of the BO planners compared.
const BAYES_BUDGETS: [usize; 2] = [12, 30];

/// A comparison at one position: cycle, gradient plan and its cost (s), BO costs and plans.
type Comparison = (usize, Plan, f64, Vec<(f64, Plan)>);

/// One cycle of the run.
struct Row {
    back_x: f64,
    front_x: f64,
    plan: Plan,
    plan_seconds: f64,
    displacement: f64,
    worst_delta: Option<f64>,
    collided: bool,
}

fn main() -> inchworm::Result<()> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let roof_path =
        std::env::args().nth(1).map(PathBuf::from).unwrap_or(manifest.join("../scenarios/roofs/paper_step.toml"));
    let out_dir = std::env::args().nth(2).map(PathBuf::from).unwrap_or(manifest.join("../target"));
    let roof = Roof::from_file(&roof_path)?;
    let finish = roof.extent().map_or(1.0, |e| e.1);
    let robot = Robot::default_robot();
    let loss = RoofLoss::default();
    let mut plant = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0)?;
    let mut planner = RoofPlanner::new(&robot, RoofPlannerOptions::default())?;
    let mut bayes = BAYES_BUDGETS
        .iter()
        .map(|&evaluations| {
            let method = PlannerMethod::Bayes(BayesOptions { evaluations, initial: 4, candidates: 500, seed: 0 });
            RoofPlanner::new(&robot, RoofPlannerOptions { method, ..RoofPlannerOptions::default() })
        })
        .collect::<inchworm::Result<Vec<_>>>()?;
    let mut rows = Vec::new();
    let mut bayes_costs = Vec::new();
    while plant.back_x() < finish && rows.len() < MAX_CYCLES {
        let seen = roof_shifted(&roof, -plant.back_x())?;
        let started = Instant::now();
        let plan = planner.plan(&seen)?;
        let plan_seconds = started.elapsed().as_secs_f64();
        if rows.len() % BAYES_EVERY == 0 {
            let mut sample = Vec::new();
            for b in bayes.iter_mut() {
                let started = Instant::now();
                let p = b.plan(&seen)?;
                sample.push((started.elapsed().as_secs_f64(), p));
            }
            bayes_costs.push((rows.len(), plan.clone(), plan_seconds, sample));
        }
        let (back_x, front_x) = (plant.back_x(), plant.front_x());
        let report = plant.run_cycle(&Gait::forward(&plan.volts)?, Some((&roof, &loss)), |_, _| {})?;
        rows.push(Row {
            back_x,
            front_x,
            plan,
            plan_seconds,
            displacement: report.displacement,
            worst_delta: report.worst_delta,
            collided: report.collided,
        });
    }
    write_outputs(&rows, &out_dir)?;
    summarise(&rows, &bayes_costs, plant.back_x(), finish);
    let xs: Vec<f64> = rows.iter().map(|r| r.back_x).collect();
    replay_cost(&robot, &roof, &xs, RoofPlannerOptions::default(), 5, "gradient planner")?;
    let sampled: Vec<f64> = xs.iter().step_by(BAYES_EVERY).copied().collect();
    for evaluations in BAYES_BUDGETS {
        let method = PlannerMethod::Bayes(BayesOptions { evaluations, initial: 4, candidates: 500, seed: 0 });
        let options = RoofPlannerOptions { method, ..RoofPlannerOptions::default() };
        replay_cost(&robot, &roof, &sampled, options, 1, &format!("BO planner, {evaluations} evaluations"))?;
    }
    Ok(())
}

/// A planner's CPU and wall time per decision over `replays` replays of the decisions at
/// back-end positions `xs`, by a fresh planner (the plant not simulated in between).
fn replay_cost(
    robot: &Robot,
    roof: &Roof,
    xs: &[f64],
    options: RoofPlannerOptions,
    replays: usize,
    label: &str,
) -> inchworm::Result<()> {
    let seen: Vec<Roof> = xs.iter().map(|&x| roof_shifted(roof, -x)).collect::<inchworm::Result<_>>()?;
    let mut planner = RoofPlanner::new(robot, options)?;
    let (cpu0, wall0) = (cpu::thread_cpu_seconds(), Instant::now());
    for _ in 0..replays {
        planner.reset();
        for r in &seen {
            black_box(planner.plan(r)?);
        }
    }
    let n = (replays * seen.len()) as f64;
    let wall = wall0.elapsed().as_secs_f64() / n;
    let cpu = cpu0.zip(cpu::thread_cpu_seconds()).map(|(a, b)| (b - a) / n);
    println!(
        "{label}: replayed {replays}× {} decisions: {} ms of thread CPU time and {:.3} ms of wall time per decision",
        seen.len(),
        cpu.map_or("(n/a)".into(), |c| format!("{:.3}", 1e3 * c)),
        1e3 * wall
    );
    Ok(())
}

fn write_outputs(rows: &[Row], dir: &std::path::Path) -> inchworm::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| inchworm::Error::io(dir.display(), "create", e))?;
    let mut csv = String::from(
        "cycle,back_x_m,front_x_m,theta,v1,v2,v3,v4,v5,displacement_cm,clearance_cm,plan_ms,evaluations\n",
    );
    for (i, r) in rows.iter().enumerate() {
        let v = r.plan.volts;
        let _ = writeln!(
            csv,
            "{i},{:.6},{:.6},{:.5},{:.1},{:.1},{:.1},{:.1},{:.1},{:.5},{},{:.4},{}",
            r.back_x,
            r.front_x,
            r.plan.theta,
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            100.0 * r.displacement,
            r.worst_delta.map_or(String::new(), |d| format!("{:.5}", -100.0 * d)),
            1e3 * r.plan_seconds,
            r.plan.evaluations
        );
    }
    let path = dir.join("control_step_roof.csv");
    std::fs::write(&path, csv).map_err(|e| inchworm::Error::io(path.display(), "write", e))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Cycles of one arch in a row that make a plateau of the speed.
const PLATEAU_CYCLES: usize = 20;

/// The plateaus of the run: stretches of at least [`PLATEAU_CYCLES`] cycles with one arch,
/// with where the front end was, the arch, the speed and the closest distance.
fn print_plateaus(rows: &[Row]) {
    println!("| front end x (m) | cycles | arch (V) | speed (cm/cycle) | closest distance (mm) |");
    println!("|---|---|---|---|---|");
    let mut start = 0;
    for end in 1..=rows.len() {
        if end < rows.len() && rows[end].plan.theta == rows[start].plan.theta {
            continue;
        }
        let run = &rows[start..end];
        start = end;
        if run.len() < PLATEAU_CYCLES {
            continue;
        }
        let (first, last) = (&run[0], &run[run.len() - 1]);
        let v = first.plan.volts;
        let speed = run.iter().map(|r| r.displacement).sum::<f64>() / run.len() as f64;
        let gap = run.iter().filter_map(|r| r.worst_delta).map(|d| -1e3 * d).fold(f64::INFINITY, f64::min);
        let gap = if gap.is_finite() { format!("{gap:.3}") } else { "no roof".into() };
        println!(
            "| {:.3}–{:.3} | {} | ({:.0}, {:.1}, {:.1}, {:.1}, {:.0}) | {:.4} | {gap} |",
            first.front_x,
            last.front_x,
            run.len(),
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            100.0 * speed
        );
    }
}

fn summarise(rows: &[Row], bayes: &[Comparison], end_x: f64, finish: f64) {
    println!(
        "{} cycles, back end at {end_x:.3} m (finish {finish} m), {} collisions",
        rows.len(),
        rows.iter().filter(|r| r.collided).count()
    );
    print_plateaus(rows);
    let costs: Vec<f64> = rows.iter().map(|r| 1e3 * r.plan_seconds).collect();
    let mut sorted = costs.clone();
    sorted.sort_by(f64::total_cmp);
    let mean = costs.iter().sum::<f64>() / costs.len() as f64;
    let evals = rows.iter().map(|r| r.plan.evaluations as f64).sum::<f64>() / rows.len() as f64;
    println!(
        "gradient planner: {mean:.3} ms per decision on average (median {:.3}, 99 % {:.3}, max {:.3} ms), {evals:.2} simulated cycles per decision",
        sorted[sorted.len() / 2],
        sorted[sorted.len() * 99 / 100],
        sorted[sorted.len() - 1]
    );
    let gap = |p: &Plan| if p.delta_max.is_finite() { format!("{:.3}", -1e3 * p.delta_max) } else { "-".into() };
    for (j, budget) in BAYES_BUDGETS.iter().enumerate() {
        let mean = bayes.iter().map(|b| b.3[j].0).sum::<f64>() / bayes.len() as f64;
        println!(
            "BO planner ({budget} evaluations) at {} of the positions: {:.3} ms per decision on average",
            bayes.len(),
            1e3 * mean
        );
    }
    println!("| cycle | gradient θ / gap (mm) / ms | BO-12 θ / gap (mm) / ms | BO-30 θ / gap (mm) / ms |");
    println!("|---|---|---|---|");
    for (cycle, g, g_s, b) in bayes {
        let cell = |p: &Plan, s: f64| format!("{:.4} / {} / {:.2}", p.theta, gap(p), 1e3 * s);
        println!("| {cycle} | {} | {} | {} |", cell(g, *g_s), cell(&b[0].1, b[0].0), cell(&b[1].1, b[1].0));
    }
}
