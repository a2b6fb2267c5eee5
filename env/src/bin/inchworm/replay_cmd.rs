//! `inchworm replay`: the model-based controller on a robot (the in-process twin, or a
//! recorded session), behind the safety interlocks, every command and frame logged to MCAP.

use crate::robot_of;
use clap::Args;
use inchworm::control::{Plan, Policy, RoofPlannerOptions, RoofPolicy};
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::hardware::{
    find_helper, replay_until, EStop, EStopRelay, FileRobot, InterlockSettings, Interlocked, Logged, ModelShield,
    PipeRobot, PipeTimeouts, SessionLog, SimulatedRobot, StepSummary, TwinConfig,
};
use inchworm::plant::Plant;
use inchworm::rl::{tallest_arch, ActionMode, EnvConfig, RoofCrawl, Task};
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
    match a.robot.as_str() {
        "sim" => replay_on(twin(&a, &robot)?, &a, &robot, EStopRelay::default()),
        other if other.starts_with("file:") => {
            replay_on(FileRobot::open(std::path::Path::new(&other[5..]))?, &a, &robot, EStopRelay::default())
        }
        other if other.starts_with("zenoh:") => {
            let rig = zenoh_rig(&other[6..])?;
            let relay = rig.estop_relay();
            replay_on(rig, &a, &robot, relay)
        }
        other => Err(Error::invalid("--robot", format!("'{other}' is not sim, file:LOG.mcap or zenoh:<id>"))),
    }
}

/// The rig `ID[@ENDPOINT]` through the `inchworm-robot-zenoh` helper (the core links no
/// transport).
fn zenoh_rig(spec: &str) -> inchworm::Result<PipeRobot> {
    let (id, endpoint) = spec.split_once('@').map_or((spec, None), |(i, e)| (i, Some(e)));
    if id.is_empty() || endpoint == Some("") {
        return Err(Error::invalid("--robot", format!("'zenoh:{spec}' must be zenoh:<id> or zenoh:<id>@<endpoint>")));
    }
    let helper = find_helper("inchworm-robot-zenoh")?;
    let mut args = vec![id.to_string()];
    if let Some(e) = endpoint {
        args.extend(["--connect".to_string(), e.to_string()]);
    }
    PipeRobot::spawn(&helper, &args, PipeTimeouts::default())
}

/// The replay on `plant`, behind the interlocks and the log; `estop` gets the interlocks'
/// e-stop (a rig's e-stop topic presses it).
fn replay_on<P: Plant>(
    plant: P,
    a: &ReplayArgs,
    robot: &inchworm::robot::Robot,
    estop: EStopRelay,
) -> inchworm::Result<()> {
    let log = SessionLog::create(&a.log)?;
    let logged = Logged::new(plant, log.clone())?;
    let settings = InterlockSettings { slew_v_per_s: a.slew_limit, ..InterlockSettings::default() };
    let safe =
        Interlocked::new(logged, settings)?.with_observer(log.observer()).with_shield(ModelShield::new(robot.clone())?);
    // The rig's e-stop topic (when the robot is a Zenoh rig) and the keyboard both press it.
    estop.connect(safe.estop());
    let estop = safe.estop();
    watch_estop_keys(&estop)?;
    let config = EnvConfig::from_json(&serde_json::json!({ "course": a.course }).to_string())?;
    let mut task = RoofCrawl::with_plant(&config, safe, tallest_arch(robot)?)?;
    let mut policy =
        RoofPolicy::new(robot, RoofPlannerOptions::default(), task.observation_layout(), ActionMode::Voltage)?;
    let model_effects =
        a.model_effects.iter().map(|s| AppliedEffect::parse(s)).collect::<inchworm::Result<Vec<_>>>()?;
    policy.set_model_effects(EffectStack::new(model_effects))?;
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
    let stop = || estop.is_pressed();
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
