//! `inchworm crawl`: run a gait and report the crawl.

use crate::{parse_voltages, warn_limits, write_file, Common};
use inchworm::beam::Shape;
use inchworm::render::robot_scene;
use inchworm::render::scene::{Curve, Scene};
use inchworm::render::svg::{render_svg, SvgOptions};
use inchworm::report::CycleSummary;
use inchworm::sim::crawl::{CrawlOptions, Crawler};
use inchworm::sim::gait::Gait;
use inchworm::sim::roof::{Roof, RoofLoss};
use inchworm::{Error, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

/// The most arched sub-step of a cycle, for the picture.
struct Arched {
    peak: f64,
    points: Vec<(f64, f64)>,
    shape: Shape,
    back_x: f64,
}
use std::path::PathBuf;

/// Arguments of `inchworm crawl`.
#[derive(clap::Args)]
pub struct CrawlArgs {
    /// Peak voltages V1,…,V5 of the built-in gaits (volts; negative arches).
    #[arg(long, value_name = "V1,..,V5", value_parser = parse_voltages, allow_hyphen_values = true)]
    voltages: Option<crate::VoltageList>,
    /// `forward`, `backward`, or a gait file (TOML with `name` and `states_v`).
    #[arg(long, default_value = "forward", value_name = "forward|backward|FILE")]
    gait: String,
    /// Number of gait cycles.
    #[arg(long, default_value_t = 5)]
    cycles: usize,
    /// Roof file (TOML); none by default.
    #[arg(long, value_name = "FILE")]
    roof: Option<PathBuf>,
    /// Safety margin below the roof (mm).
    #[arg(long, default_value_t = 1.0, value_name = "MM")]
    margin_mm: f64,
    /// Sub-steps per phase.
    #[arg(long, default_value_t = 8)]
    substeps: usize,
    /// World x of the back end at the start (cm).
    #[arg(long, default_value_t = 0.0, value_name = "CM", allow_hyphen_values = true)]
    start_x_cm: f64,
    /// Cycles whose most arched profile goes into the SVG (default: the first and the last).
    #[arg(long, value_delimiter = ',', value_name = "N,..")]
    svg_cycles: Vec<usize>,
    #[command(flatten)]
    common: Common,
}

#[derive(Serialize)]
struct CrawlJson {
    robot: String,
    gait: String,
    states_v: Vec<Vec<f64>>,
    substeps: usize,
    roof: Option<String>,
    displacement_per_cycle_cm: Vec<f64>,
    total_displacement_cm: f64,
    back_x_cm: f64,
    front_x_cm: f64,
    min_clearance_cm: Option<f64>,
    collided: bool,
    ambiguous: bool,
    cycle_details: Vec<CycleSummary>,
}

/// Runs the subcommand.
pub fn run(a: CrawlArgs) -> Result<()> {
    let robot = a.common.robot()?;
    let voltages = a.voltages.as_ref().map(|v| v.0.clone());
    let gait = match (a.gait.as_str(), &voltages) {
        ("forward", Some(v)) => Gait::forward(v)?,
        ("backward", Some(v)) => Gait::backward(v)?,
        ("forward" | "backward", None) => {
            return Err(Error::invalid("--voltages", "the built-in gaits need the five peak voltages"))
        }
        (file, _) => Gait::from_file(std::path::Path::new(file))?,
    };
    for state in &gait.states {
        robot.check_voltages(state)?;
    }
    if let Some(v) = &voltages {
        warn_limits(&robot, v);
    }
    if a.cycles == 0 {
        return Err(Error::invalid("--cycles", "must be at least 1"));
    }
    crate::warn_if_nonfinite(a.start_x_cm, "--start-x-cm")?;
    let roof = match &a.roof {
        Some(p) => Some(Roof::from_file(p)?),
        None => None,
    };
    let loss = RoofLoss::new(a.margin_mm * 1e-3, RoofLoss::default().collision_constant)?;
    let options = CrawlOptions { substeps: a.substeps, ..CrawlOptions::default() };
    let mut crawler = Crawler::new(robot.clone(), options, a.start_x_cm / 100.0)?;
    let picked: Vec<usize> = if a.svg_cycles.is_empty() { vec![1, a.cycles] } else { a.svg_cycles.clone() };
    let mut profiles: Vec<(usize, Arched)> = Vec::new();
    let mut csv = String::from("cycle,phase,substep,fraction");
    for i in 0..robot.actuator_count() {
        csv.push_str(&format!(",v{}", i + 1));
    }
    csv.push_str(",back_x_cm,front_x_cm,shift_cm,anchored,ambiguous,delta_max_cm\n");
    let bar = if a.cycles >= 20 { ProgressBar::new(a.cycles as u64) } else { ProgressBar::hidden() };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} cycles {eta}").expect("valid template"));
    let mut details = Vec::new();
    for cycle in 1..=a.cycles {
        let mut best: Option<Arched> = None;
        let want = picked.contains(&cycle);
        let report = crawler.run_cycle(&gait, roof.as_ref().map(|r| (r, &loss)), |rec, shape| {
            csv.push_str(&format!("{cycle},{},{},{}", rec.phase + 1, rec.substep, rec.fraction));
            for v in &rec.voltages {
                csv.push_str(&format!(",{v}"));
            }
            let dy = rec.clearance.map(|c| c.delta_max).filter(|d| d.is_finite());
            csv.push_str(&format!(
                ",{:.6},{:.6},{:.6},{},{},{}\n",
                rec.back_x * 100.0,
                rec.front_x * 100.0,
                rec.shift * 100.0,
                rec.anchored.name(),
                rec.ambiguous,
                dy.map(|d| format!("{:.6}", d * 100.0)).unwrap_or_default()
            ));
            if want {
                let peak = shape.peak().0;
                if best.as_ref().is_none_or(|b| peak > b.peak) {
                    let points = robot_scene::profile(shape, rec.back_x);
                    best = Some(Arched { peak, points, shape: shape.clone(), back_x: rec.back_x });
                }
            }
        })?;
        if let Some(arched) = best {
            profiles.push((cycle, arched));
        }
        details.push(CycleSummary::of(cycle, &report));
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some(path) = &a.common.csv {
        write_file(path, &csv)?;
    }
    let total: f64 = details.iter().map(|d| d.displacement_cm).sum();
    let min_clearance = details.iter().filter_map(|d| d.min_clearance_cm).reduce(f64::min);
    let summary = CrawlJson {
        robot: robot.name.clone(),
        gait: gait.name.clone(),
        states_v: gait.states.clone(),
        substeps: a.substeps,
        roof: roof.as_ref().map(|r| r.name().to_string()),
        displacement_per_cycle_cm: details.iter().map(|d| d.displacement_cm).collect(),
        total_displacement_cm: total,
        back_x_cm: crawler.back_x() * 100.0,
        front_x_cm: crawler.front_x() * 100.0,
        min_clearance_cm: min_clearance,
        collided: details.iter().any(|d| d.collided),
        ambiguous: details.iter().any(|d| d.ambiguous),
        cycle_details: details,
    };
    if let Some(path) = &a.common.svg {
        let mut scene =
            Scene::new(format!("{} gait, {} cycle(s), most arched profile of the chosen cycles", gait.name, a.cycles))
                .with_note(format!(
                    "displacement {:.4} cm/cycle (last), total {:.3} cm; robot '{}'",
                    summary.displacement_per_cycle_cm.last().copied().unwrap_or(0.0),
                    total,
                    robot.name
                ));
        if let Some(r) = &roof {
            scene = robot_scene::with_roof(scene, r, loss.margin);
        }
        for (cycle, p) in &profiles {
            let label = format!("cycle {cycle} (peak {:.2} mm)", p.peak * 1000.0);
            scene = scene.with_styled_curve(Curve::new(label, p.points.clone()));
            scene = robot_scene::with_contacts(scene, &p.shape, p.back_x);
        }
        write_file(path, &render_svg(&scene, &SvgOptions::default()))?;
    }
    if a.common.json {
        outln!("{}", serde_json::to_string_pretty(&summary).expect("summary serialises"));
        return Ok(());
    }
    outln!(
        "robot {} · gait {} · {} sub-steps per phase{}",
        summary.robot,
        summary.gait,
        a.substeps,
        summary.roof.as_ref().map(|r| format!(" · roof {r}")).unwrap_or_default()
    );
    for d in &summary.cycle_details {
        let anchors: Vec<String> = d.anchors.iter().map(|p| p.join("→")).collect();
        let clearance = match (d.min_clearance_cm, &summary.roof) {
            (Some(c), _) => format!(", min clearance {c:+.4} cm"),
            (None, Some(_)) => ", no roof over the body".to_string(),
            (None, None) => String::new(),
        };
        outln!(
            "cycle {:3}: {:+.4} cm{}{}{}  anchors {}",
            d.cycle,
            d.displacement_cm,
            clearance,
            if d.collided { " COLLIDED" } else { "" },
            if d.ambiguity_cm > 1e-4 { format!(" (near-tie ±{:.4} cm)", d.ambiguity_cm) } else { String::new() },
            anchors.join(" | ")
        );
    }
    outln!(
        "total {:+.4} cm; back end at {:.4} cm, front end at {:.4} cm",
        total,
        summary.back_x_cm,
        summary.front_x_cm
    );
    Ok(())
}
