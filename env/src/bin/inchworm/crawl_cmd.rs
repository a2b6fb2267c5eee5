//! `inchworm crawl`: run a gait and report the crawl.

use crate::{parse_voltages, warn_limits, write_file, Common};
use inchworm::beam::Shape;
use inchworm::render::robot_scene::{self, PROFILE_POINTS};
use inchworm::render::scene::{Curve, Scene};
use inchworm::render::svg::{render_svg, SvgOptions};
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler, Fidelity, PhaseSteps, StepRecord};
use inchworm::sim::{Roof, RoofLoss};
use inchworm::summary::CycleSummary;
use inchworm::{Error, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

/// The most arched sub-step of a cycle, for the picture.
struct Arched {
    peak: f64,
    points: Vec<(f64, f64)>,
    /// The small-slope shape, for the contact markers (none on an exact profile).
    shape: Option<Shape>,
    back_x: f64,
}
use std::path::PathBuf;

/// Arguments of `inchworm crawl`.
#[derive(clap::Args)]
pub struct CrawlArgs {
    /// Peak voltages V1,…,V5 of the built-in gaits (volts; negative arches).
    #[arg(long, value_name = "V1,..,V5", value_parser = parse_voltages, allow_hyphen_values = true)]
    voltages: Option<crate::VoltageList>,
    /// `forward`, `backward`, or a gait file (TOML with `name` and `states_v`: docs/files.md,
    /// e.g. scenarios/gaits/forward_at_limits.toml).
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
    /// Sub-steps per phase (fixed steps).
    #[arg(long, default_value_t = 8)]
    substeps: usize,
    /// Adaptive phase steps instead of `--substeps`: each step's shift checked against its
    /// two halves' to this tolerance (µm).
    #[arg(long, value_name = "UM", conflicts_with = "substeps")]
    phase_tolerance_um: Option<f64>,
    /// The shape model: `small_slope` (fast; off by millimetres on steep arches), `exact`
    /// (the geometrically exact elastica everywhere) or `auto` (exact where the slope
    /// reaches the threshold of README "Fidelity at large slopes").
    #[arg(long, default_value = "small_slope", value_name = "small_slope|exact|auto")]
    fidelity: String,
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
    fidelity: &'static str,
    roof: Option<String>,
    displacement_per_cycle_cm: Vec<f64>,
    /// The largest slope of each cycle's shapes (rad).
    max_slope_per_cycle_rad: Vec<f64>,
    /// Cycles whose steepest shape came from the exact model.
    exact_cycles: usize,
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
    // Every check before the first warning: a command that fails says only why.
    if a.cycles == 0 {
        return Err(Error::invalid("--cycles", "must be at least 1"));
    }
    crate::warn_if_nonfinite(a.start_x_cm, "--start-x-cm")?;
    let robot = a.common.robot()?;
    let gait = gait_of(&a)?;
    for state in &gait.states {
        robot.check_voltages(state)?;
    }
    let roof = match &a.roof {
        Some(p) => Some(Roof::from_file(p)?),
        None => None,
    };
    let loss = RoofLoss::new(a.margin_mm * 1e-3, RoofLoss::default().collision_constant)?;
    let fidelity = Fidelity::parse(&a.fidelity)
        .map_err(|_| Error::invalid("--fidelity", format!("'{}' is not small_slope, exact or auto", a.fidelity)))?;
    let phase_steps = match a.phase_tolerance_um {
        Some(t) => PhaseSteps::Adaptive { tolerance: t * 1e-6 },
        None => PhaseSteps::Fixed,
    };
    let options = CrawlOptions {
        phase_steps,
        substeps: a.substeps,
        solver: crate::solver_options(),
        fidelity,
        ..Default::default()
    };
    let mut crawler = Crawler::new(robot.clone(), options, a.start_x_cm / 100.0)?;
    if let Some(v) = &a.voltages {
        warn_limits(&robot, &v.0);
    }
    let rollout = roll(&a, &mut crawler, &gait, roof.as_ref().map(|r| (r, &loss)))?;
    if let Some(path) = &a.common.csv {
        write_file(path, &rollout.csv)?;
    }
    let details = rollout.details;
    let total: f64 = details.iter().map(|d| d.displacement_cm).sum();
    let min_clearance = details.iter().filter_map(|d| d.min_clearance_cm).reduce(f64::min);
    let summary = CrawlJson {
        robot: robot.name.clone(),
        gait: gait.name.clone(),
        states_v: gait.states.clone(),
        substeps: a.substeps,
        fidelity: fidelity.name(),
        roof: roof.as_ref().map(|r| r.name().to_string()),
        displacement_per_cycle_cm: details.iter().map(|d| d.displacement_cm).collect(),
        max_slope_per_cycle_rad: rollout.slopes.iter().map(|s| s.0).collect(),
        exact_cycles: rollout.slopes.iter().filter(|s| s.1 == Fidelity::Exact).count(),
        total_displacement_cm: total,
        back_x_cm: crawler.back_x() * 100.0,
        front_x_cm: crawler.front_x() * 100.0,
        min_clearance_cm: min_clearance,
        collided: details.iter().any(|d| d.collided),
        ambiguous: details.iter().any(|d| d.ambiguous),
        cycle_details: details,
    };
    if let Some(path) = &a.common.svg {
        let picture =
            Picture { gait: &gait, cycles: a.cycles, robot: &robot.name, roof: roof.as_ref(), margin: loss.margin };
        write_file(path, &picture.svg(&summary, &rollout.profiles))?;
    }
    if a.common.json {
        outln!("{}", serde_json::to_string_pretty(&summary).expect("summary serialises"));
        return Ok(());
    }
    print_report(&summary);
    Ok(())
}

/// The gait of `--gait`: a built-in one at `--voltages`, or a gait file.
fn gait_of(a: &CrawlArgs) -> Result<Gait> {
    match (a.gait.as_str(), &a.voltages) {
        ("forward", Some(v)) => Gait::forward(&v.0),
        ("backward", Some(v)) => Gait::backward(&v.0),
        ("forward" | "backward", None) => {
            Err(Error::invalid("--voltages", "the built-in gaits need the five peak voltages"))
        }
        (file, _) => Gait::from_file(std::path::Path::new(file)).map_err(|e| match e {
            Error::Io { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => Error::invalid(
                "--gait",
                format!(
                    "'{file}' is not `forward`, `backward` or a gait file ({e}); gait files are described in \
                     docs/files.md, e.g. scenarios/gaits/forward_at_limits.toml"
                ),
            ),
            e => e,
        }),
    }
}

/// What the cycles of a crawl recorded.
struct Rollout {
    /// The CSV table of every sub-step.
    csv: String,
    /// The most arched profile of each cycle picked for the picture.
    profiles: Vec<(usize, Arched)>,
    /// The summary of every cycle.
    details: Vec<CycleSummary>,
    /// The largest slope of every cycle and the model that produced it.
    slopes: Vec<(f64, Fidelity)>,
}

/// Runs the `--cycles` cycles of `gait` (under `roof`), recording every sub-step.
fn roll(a: &CrawlArgs, crawler: &mut Crawler, gait: &Gait, roof: Option<(&Roof, &RoofLoss)>) -> Result<Rollout> {
    let picked: Vec<usize> = if a.svg_cycles.is_empty() { vec![1, a.cycles] } else { a.svg_cycles.clone() };
    let mut out = Rollout {
        csv: csv_header(crawler.robot().actuator_count()),
        profiles: Vec::new(),
        details: Vec::new(),
        slopes: Vec::new(),
    };
    let bar = if a.cycles >= 20 { ProgressBar::new(a.cycles as u64) } else { ProgressBar::hidden() };
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} cycles {eta}").expect("valid template"));
    for cycle in 1..=a.cycles {
        let mut best: Option<Arched> = None;
        let want = picked.contains(&cycle);
        let report = crawler.run_cycle_shapes(gait, roof, |rec, shape| {
            push_csv_row(&mut out.csv, cycle, rec);
            if want {
                let profile = shape.profile();
                let peak = profile.peak().0;
                if best.as_ref().is_none_or(|b| peak > b.peak) {
                    let points = profile.polyline(rec.back_x, PROFILE_POINTS);
                    let small = shape.exact.is_none().then(|| shape.small.clone());
                    best = Some(Arched { peak, points, shape: small, back_x: rec.back_x });
                }
            }
        })?;
        if let Some(arched) = best {
            out.profiles.push((cycle, arched));
        }
        out.details.push(CycleSummary::of(cycle, &report));
        out.slopes.push((report.max_slope, report.fidelity));
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(out)
}

/// The CSV header for a robot of `actuators` actuators.
fn csv_header(actuators: usize) -> String {
    let mut csv = String::from("cycle,phase,substep,fraction");
    for i in 0..actuators {
        csv.push_str(&format!(",v{}", i + 1));
    }
    csv.push_str(",back_x_cm,front_x_cm,shift_cm,anchored,ambiguous,delta_max_cm\n");
    csv
}

/// Appends the CSV row of sub-step `rec` of `cycle`.
fn push_csv_row(csv: &mut String, cycle: usize, rec: &StepRecord) {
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
}

/// What the SVG picture shows besides the profiles.
struct Picture<'a> {
    gait: &'a Gait,
    cycles: usize,
    robot: &'a str,
    roof: Option<&'a Roof>,
    /// The roof's safety margin (m).
    margin: f64,
}

impl Picture<'_> {
    /// The picture of the most arched `profiles` under the roof, as SVG.
    fn svg(&self, summary: &CrawlJson, profiles: &[(usize, Arched)]) -> String {
        let mut scene = Scene::new(format!(
            "{} gait, {} cycle(s), most arched profile of the chosen cycles",
            self.gait.name, self.cycles
        ))
        .with_note(format!(
            "displacement {:.4} cm/cycle (last), total {:.3} cm; robot '{}'",
            summary.displacement_per_cycle_cm.last().copied().unwrap_or(0.0),
            summary.total_displacement_cm,
            self.robot
        ));
        if let Some(r) = self.roof {
            scene = robot_scene::with_roof(scene, r, self.margin);
        }
        for (cycle, p) in profiles {
            let label = format!("cycle {cycle} (peak {:.2} mm)", p.peak * 1000.0);
            scene = scene.with_styled_curve(Curve::new(label, p.points.clone()));
            if let Some(shape) = &p.shape {
                scene = robot_scene::with_contacts(scene, shape, p.back_x);
            }
        }
        render_svg(&scene, &SvgOptions::default())
    }
}

/// The text report: one line per cycle and the total.
fn print_report(summary: &CrawlJson) {
    outln!(
        "robot {} · gait {} · {} sub-steps per phase · fidelity {}{}",
        summary.robot,
        summary.gait,
        summary.substeps,
        summary.fidelity,
        summary.roof.as_ref().map(|r| format!(" · roof {r}")).unwrap_or_default()
    );
    for (d, slope) in summary.cycle_details.iter().zip(&summary.max_slope_per_cycle_rad) {
        let anchors: Vec<String> = d.anchors.iter().map(|p| p.join("→")).collect();
        let clearance = match (d.min_clearance_cm, &summary.roof) {
            (Some(c), _) => format!(", min clearance {c:+.4} cm"),
            (None, Some(_)) => ", no roof over the body".to_string(),
            (None, None) => String::new(),
        };
        outln!(
            "cycle {:3}: {:+.4} cm, max slope {slope:.3} rad{}{}{}  anchors {}",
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
        summary.total_displacement_cm,
        summary.back_x_cm,
        summary.front_x_cm
    );
}
