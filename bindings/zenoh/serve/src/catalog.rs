//! What the server hosts, as its `spec` reports it: the tasks with their default spaces, every
//! environment option with the tasks it applies to (asked of the core, not written down
//! twice), the autoreset modes, the limits and the build.

use crate::config::Limits;
use crate::errors::wire_error;
use inchworm::rl::{EnvConfig, TaskKind};
use inchworm_wire::{BoxSpec, BuildSpec, OptionSpec, ServerSpec, TaskSpec, WireResult, PROTOCOL_VERSION};
use serde_json::{json, Value};

/// The hosted tasks.
pub const TASKS: [TaskKind; 3] = [TaskKind::RoofCrawl, TaskKind::Gait, TaskKind::TargetShape];

/// gymnasium's `render_fps` of the environments (as `inchworm.envs.InchwormEnv.metadata`).
pub const RENDER_FPS: u32 = 10;

/// The environment options: name, JSON type, a valid sample value, meaning. Which tasks take
/// each is asked of `EnvConfig::check_applies_to` with the sample.
const OPTIONS: [(&str, &str, &str, &str); 18] = [
    ("robot", "string", "\"default\"", "robot file (TOML); default: the embedded robot"),
    (
        "effects",
        "string or list of strings",
        "\"precurvature:kappa0_per_m=0.3\"",
        "physical effects, name:param=value or lo..hi (drawn per reset)",
    ),
    ("substeps", "integer", "4", "sub-steps per quasi-static phase (1-64)"),
    ("tie", "number", "0.05", "friction near-tie threshold of the anchoring (0-0.5)"),
    ("action_mode", "string", "\"voltage\"", "\"voltage\" or \"gait_fraction\""),
    ("margin_mm", "number", "1.0", "safety margin of the roof loss (mm)"),
    (
        "course",
        "string or object",
        "\"open\"",
        "\"procedural\", \"open\", \"paper_step\", a roof file, or generator settings",
    ),
    ("displacement_scale_cm", "number", "0.25", "displacement that earns a reward of 1 (cm)"),
    ("loss_weight", "number", "0.5", "weight of the roof-loss term"),
    ("loss_scale_cm", "number", "0.1", "roof loss that costs loss_weight (cm)"),
    ("loss_cap_cm", "number", "0.5", "cap of the clear-pose roof loss (cm)"),
    ("collision_penalty", "number", "10.0", "penalty of a collision (terminates)"),
    ("roof_samples", "integer", "24", "safety-line samples in the observation"),
    ("lookahead", "number", "0.5", "how far ahead of the front end the roof is observed (robot lengths)"),
    ("profile_samples", "integer", "11", "profile samples along the robot in the observation"),
    ("targets", "string", "\"paper\"", "\"paper\", \"random\" or \"mixed\" target profiles"),
    ("success_error_cm2", "number", "0.001", "mean squared height error that counts as success (cm²)"),
    ("error_scale_cm2", "number", "0.1", "shape error that costs a reward of 1 (cm²)"),
];

/// The option table, with the tasks each option applies to.
pub fn option_specs() -> Vec<OptionSpec> {
    OPTIONS
        .iter()
        .map(|(name, kind, sample, doc)| {
            let config = EnvConfig::from_json(&format!("{{\"{name}\": {sample}}}"))
                .unwrap_or_else(|e| panic!("the catalog's sample of option {name} is refused by the core: {e}"));
            let tasks = TASKS.iter().filter(|t| config.check_applies_to(**t).is_ok()).map(|t| t.name().to_string());
            OptionSpec { name: name.to_string(), kind: kind.to_string(), doc: doc.to_string(), tasks: tasks.collect() }
        })
        .collect()
}

/// One task's default spaces.
pub fn task_spec(kind: TaskKind) -> WireResult<TaskSpec> {
    let env = inchworm::rl::Env::new(kind, &EnvConfig::default()).map_err(|e| wire_error(&e))?;
    let space = env.observation_space();
    let a = env.action_len();
    Ok(TaskSpec {
        name: kind.name().to_string(),
        observation_space: BoxSpec { low: space.low.clone(), high: space.high.clone(), labels: space.labels.clone() },
        action_space: action_box(a),
    })
}

/// The action box of `len` actuators: `[-1, 1]` each.
pub fn action_box(len: usize) -> BoxSpec {
    BoxSpec { low: vec![-1.0; len], high: vec![1.0; len], labels: (0..len).map(|i| format!("V{}", i + 1)).collect() }
}

/// The whole spec.
pub fn server_spec(server_id: &str, limits: &Limits) -> WireResult<ServerSpec> {
    Ok(ServerSpec {
        protocol_version: PROTOCOL_VERSION,
        server_version: env!("CARGO_PKG_VERSION").to_string(),
        server_id: server_id.to_string(),
        build: BuildSpec {
            profile: if cfg!(debug_assertions) { "debug" } else { "release" }.to_string(),
            target: format!("{}-{}", std::env::consts::OS, std::env::consts::ARCH),
            zenoh_version: zenoh::GIT_VERSION.to_string(),
        },
        tasks: TASKS.iter().map(|&t| task_spec(t)).collect::<WireResult<_>>()?,
        options: option_specs(),
        autoreset_modes: ["NextStep", "SameStep", "Disabled"].map(String::from).to_vec(),
        render_fps: RENDER_FPS,
        limits: limits.clone(),
    })
}

/// The JSON text of an options object for `EnvConfig::from_json`: an object, or an error.
pub fn options_text(options: &Value) -> Result<String, &'static str> {
    match options {
        Value::Object(_) => Ok(options.to_string()),
        Value::Null => Ok(json!({}).to_string()),
        _ => Err("must be a JSON object of keyword options"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_option_is_known_to_the_core_with_the_tasks_it_applies_to() {
        let specs = option_specs();
        assert_eq!(specs.len(), OPTIONS.len());
        let tasks = |name: &str| specs.iter().find(|o| o.name == name).unwrap().tasks.clone();
        assert_eq!(tasks("substeps"), ["RoofCrawl", "Gait", "TargetShape"]);
        assert_eq!(tasks("targets"), ["TargetShape"]);
        assert_eq!(tasks("action_mode"), ["RoofCrawl"]);
        assert_eq!(tasks("course"), ["RoofCrawl", "Gait"]);
        // A key the core does not know is refused, so the table cannot name one.
        assert!(EnvConfig::from_json("{\"no_such_option\": 1}").is_err());
    }

    #[test]
    fn the_spec_lists_the_tasks_with_their_spaces() {
        let spec = server_spec("test", &Limits::default()).unwrap();
        assert_eq!(
            spec.tasks.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(),
            ["RoofCrawl", "Gait", "TargetShape"]
        );
        for t in &spec.tasks {
            assert_eq!(t.action_space.low.len(), 5);
            assert_eq!(t.observation_space.low.len(), t.observation_space.labels.len());
        }
        assert_eq!(spec.protocol_version, PROTOCOL_VERSION);
    }
}
