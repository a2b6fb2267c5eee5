//! `inchworm replay`: the model-based controller on a robot (the in-process twin, or a
//! recorded session), behind the safety interlocks, every command and frame logged to MCAP.

use crate::robot_of;
use clap::Args;
use inchworm::control::{Plan, Policy, RoofPlannerOptions, RoofPolicy};
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::hardware::{
    open_robot, replay_until, roof_crawl_on_robot, EStop, EStopRelay, InterlockSettings, SessionSafety, SimulatedRobot,
    StepSummary, TwinConfig,
};
use inchworm::plant::Plant;
use inchworm::rl::{ActionMode, EnvConfig, Task};
use inchworm::Error;
use std::path::PathBuf;

/// Arguments of `inchworm replay`.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The controller: `model` (the roof planner of the model-based controller)
    #[arg(long, default_value = "model")]
    pub controller: String,
    /// The robot: `sim` (the in-process twin), `file:LOG.mcap` (a recorded session), or
    /// `zenoh:<id>[@ENDPOINT]` (a rig over Zenoh, through the `inchworm-robot-zenoh` helper;
    /// the endpoint defaults to INCHWORM_CONNECT, else tcp/127.0.0.1:7448)
    #[arg(long, default_value = "sim")]
    pub robot: String,
    /// The course: `paper_step`, `open`, or a roof file (TOML)
    #[arg(long, default_value = "paper_step")]
    pub course: String,
    /// Gait cycles to run at most
    #[arg(long, default_value_t = 20)]
    pub cycles: usize,
    /// The session log to write (MCAP)
    #[arg(long, value_name = "FILE.mcap")]
    pub log: PathBuf,
    /// A hidden effect of the twin, `NAME:param=value[,param=value]` (repeatable), e.g.
    /// `hysteresis:width_v=250,weight=0.15`
    #[arg(long = "twin-effect", value_name = "NAME:PARAM=VALUE")]
    pub twin_effects: Vec<String>,
    /// An effect the controller's model includes (e.g. the one `inchworm diagnose` named),
    /// `NAME:param=value[,param=value]` (repeatable), e.g. `precurvature:kappa0_per_m=-0.3`
    #[arg(long = "model-effect", value_name = "NAME:PARAM=VALUE")]
    pub model_effects: Vec<String>,
    /// Seed of the twin's camera noise and of the episode
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The twin camera's noise per point (mm, standard deviation)
    #[arg(long, default_value_t = 0.0, value_name = "MM")]
    pub camera_noise_mm: f64,
    /// The twin camera's latency (ms)
    #[arg(long, default_value_t = 0.0, value_name = "MS")]
    pub latency_ms: f64,
    /// The share of the twin camera's frames that never arrive
    #[arg(long, default_value_t = 0.0)]
    pub drop_frames: f64,
    /// The twin converters' slew limit (V/s); none by default
    #[arg(long, value_name = "V_PER_S")]
    pub converter_slew: Option<f64>,
    /// The interlocks' slew limit (V/s)
    #[arg(long, default_value_t = 5000.0, value_name = "V_PER_S")]
    pub slew_limit: f64,
    /// Robot file (TOML); default: the embedded robot of MODEL.md
    #[arg(long, value_name = "FILE")]
    pub robot_file: Option<PathBuf>,
    /// Print only the final summary, not a line per cycle
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `inchworm replay`.
pub fn run(a: ReplayArgs) -> inchworm::Result<()> {
    if a.controller != "model" {
        return Err(Error::invalid("--controller", format!("'{}' is not one of: model", a.controller)));
    }
    let robot = robot_of(a.robot_file.as_deref())?;
    let (plant, relay): (Box<dyn Plant>, EStopRelay) = match a.robot.as_str() {
        "sim" => (Box::new(twin(&a, &robot)?), EStopRelay::default()),
        other => open_robot(other, "--robot")?,
    };
    replay_on(plant, &a, &robot, relay)
}

/// The replay on `plant`, behind the interlocks (their shield's model the controller's)
/// and the log; `estop` gets the interlocks' e-stop (a rig's e-stop topic presses it).
fn replay_on(
    plant: Box<dyn Plant>,
    a: &ReplayArgs,
    robot: &inchworm::robot::Robot,
    estop: EStopRelay,
) -> inchworm::Result<()> {
    let model_effects = EffectStack::new(
        a.model_effects.iter().map(|s| AppliedEffect::parse(s)).collect::<inchworm::Result<Vec<_>>>()?,
    );
    let config = EnvConfig::from_json(&serde_json::json!({ "course": a.course }).to_string())?;
    let safety = SessionSafety {
        interlocks: InterlockSettings { slew_v_per_s: a.slew_limit, ..InterlockSettings::default() },
        model_effects: model_effects.clone(),
    };
    let (mut task, log) = roof_crawl_on_robot(&config, robot, plant, (a.log.as_path(), safety))?;
    // The rig's e-stop topic (when the robot is a Zenoh rig) and the keyboard both press it.
    let estop_button = task.plant().estop();
    estop.connect(estop_button.clone());
    watch_estop_keys(&estop_button)?;
    let mut policy =
        RoofPolicy::new(robot, RoofPlannerOptions::default(), task.observation_layout(), ActionMode::Voltage)?;
    policy.set_model_effects(model_effects)?;
    let mut policy = PlanRecorder { policy, plans: Vec::new() };
    let started = std::time::Instant::now();
    let quiet = a.quiet;
    let mut measured: Vec<StepSummary> = Vec::new();
    let mut print_step = |s: &StepSummary| {
        measured.push(s.clone());
        if !quiet {
            outln!(
                "cycle {:>4}  arch {:>6.0} {:>6.0} {:>6.0} V  step {:+.3} mm  Δy_max {:>7} mm{}  log {} records",
                s.step,
                s.voltages[0],
                s.voltages[1],
                s.voltages[2],
                1e3 * s.displacement,
                if s.delta_max.is_finite() { format!("{:+.3}", 1e3 * s.delta_max) } else { "-".into() },
                if s.collided { "  COLLISION" } else { "" },
                log.records()
            );
        }
    };
    let stop = || estop_button.is_pressed();
    let result = replay_until(&mut task, &mut policy, (a.cycles, a.seed), &stop, &mut print_step);
    let interlocks = task.plant();
    let closed = log.close();
    let summary = result?;
    closed?;
    let counts: Vec<String> = interlocks.counts().iter().map(|(k, n)| format!("{k:?} {n}")).collect();
    outln!(
        "replayed {} cycles in {:.1} s: {:+.2} mm, {} collisions, closest {} mm to the safety line; interventions: {}; {} records in {}",
        summary.steps,
        started.elapsed().as_secs_f64(),
        1e3 * summary.distance,
        summary.collisions,
        if summary.closest.is_finite() { format!("{:.3}", 1e3 * summary.closest) } else { "-".into() },
        if counts.is_empty() { "none".into() } else { counts.join(", ") },
        log.records(),
        a.log.display()
    );
    outln!("{}", prediction_error(&policy.plans, &measured));
    if let Some(why) = summary.ended {
        outln!("{why}");
    }
    Ok(())
}

/// Presses `estop` on Ctrl-C (SIGINT) and, when stdin is a terminal, on a line `q` (Enter):
/// the replay then ramps the robot to 0 V (logged as an `e_stop` intervention) and ends.
fn watch_estop_keys(estop: &EStop) -> inchworm::Result<()> {
    signal_hook::flag::register(signal_hook::consts::SIGINT, estop.flag())
        .map_err(|e| Error::invalid("the e-stop key (Ctrl-C)", format!("cannot be installed: {e}")))?;
    use std::io::IsTerminal;
    if std::io::stdin().is_terminal() {
        let button = estop.clone();
        std::thread::spawn(move || {
            for line in std::io::stdin().lines().map_while(|l| l.ok()) {
                if matches!(line.trim(), "q" | "Q" | "\u{1b}") {
                    button.press();
                    break;
                }
            }
        });
        outln!("e-stop: press Ctrl-C, or q and Enter: the robot ramps to 0 V");
    }
    Ok(())
}

/// The roof policy, keeping each decision's plan (what its model predicted).
struct PlanRecorder {
    policy: RoofPolicy,
    plans: Vec<Plan>,
}

impl Policy for PlanRecorder {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) -> inchworm::Result<()> {
        self.policy.act(obs, action)?;
        self.plans.extend(self.policy.last_plan().cloned());
        Ok(())
    }

    fn reset(&mut self) {
        self.policy.reset();
    }
}

/// The model's prediction error over the replay: mean |predicted − measured| of each
/// cycle's worst `Δy` (under a roof; the shape error that decides a collision) and of its
/// displacement, and the cycles whose measured `Δy_max` crossed the safety line.
fn prediction_error(plans: &[Plan], measured: &[StepSummary]) -> String {
    let pairs: Vec<(&Plan, &StepSummary)> = plans.iter().zip(measured).collect();
    let under: Vec<f64> = pairs
        .iter()
        .filter(|(p, s)| p.delta_max.is_finite() && s.delta_max.is_finite())
        .map(|(p, s)| (p.delta_max - s.delta_max).abs())
        .collect();
    let stride: Vec<f64> = pairs.iter().map(|(p, s)| (p.displacement - s.displacement).abs()).collect();
    let mean_mm = |v: &[f64]| if v.is_empty() { f64::NAN } else { 1e3 * v.iter().sum::<f64>() / v.len() as f64 };
    let violations = measured.iter().filter(|s| s.delta_max > 0.0).count();
    format!(
        "model vs robot: Δy_max error {:.3} mm (mean of {} cycles under the roof), step error {:.3} mm; safety-line violations {}",
        mean_mm(&under),
        under.len(),
        mean_mm(&stride),
        violations
    )
}

/// The in-process twin of `robot` with the arguments' effects and camera.
fn twin(a: &ReplayArgs, robot: &inchworm::robot::Robot) -> inchworm::Result<SimulatedRobot> {
    let config = TwinConfig {
        seed: a.seed,
        effects: a.twin_effects.clone(),
        camera_noise_mm: a.camera_noise_mm,
        position_noise_mm: a.camera_noise_mm,
        latency_ms: a.latency_ms,
        drop_frames: a.drop_frames,
        converter_slew_v_per_s: a.converter_slew,
        ..TwinConfig::default()
    };
    SimulatedRobot::new(robot.clone(), config.options()?, 0.0)
}
