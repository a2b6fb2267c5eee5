//! Environment options: one flat set of keyword options (what `gymnasium.make(id, **kwargs)`
//! passes), read from JSON, every key checked. Options that do not apply to a task are
//! errors that say so, not silently ignored.

use crate::error::{Error, Result};
use crate::robot::Robot;
use crate::sim::course::CourseSpec;
use crate::sim::Fidelity;
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use super::registry::TaskKind;

/// Where the roofs of the episodes come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CourseOption {
    /// `"procedural"` (the seeded generator with its training defaults), `"open"` (no roof),
    /// `"paper_step"` (the design paper's step roof), or the path of a roof file (TOML).
    Name(String),
    /// The generator with these settings (the keys of [`CourseSpec`]; missing keys keep
    /// their defaults).
    Spec(CourseSpec),
}

/// Which target profiles `TargetShape` draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetSet {
    /// The arched states of the paper's forward gait (its five phases).
    Paper,
    /// Shapes at random voltages within the limits (reachable by construction).
    Random,
    /// Either, with equal probability.
    Mixed,
}

/// Every option of every task. `None` means the task's default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// Robot file (TOML); default: the embedded robot of MODEL.md.
    pub robot: Option<String>,
    /// Physical effects acting in the simulator, `name:param=value` or `name:param=lo..hi`
    /// (drawn at every reset: domain randomisation); see [`super::effects_option`]
    /// (RoofCrawl, Gait).
    #[serde(default, deserialize_with = "one_or_many")]
    pub effects: Option<Vec<String>>,
    /// Sub-steps per quasi-static phase (1–64): fixed steps.
    pub substeps: Option<usize>,
    /// Adaptive phase steps instead, each step's shift checked against its two halves' to
    /// this tolerance (µm, > 0); see [`crate::sim::PhaseSteps`]. Not with `substeps`.
    pub phase_tolerance_um: Option<f64>,
    /// Friction near-tie threshold of the anchoring (0–0.5).
    pub tie: Option<f64>,
    /// The shape model of the crawl: `"small_slope"`, `"exact"` (the elastica) or `"auto"`
    /// (exact from the slope threshold on); see [`crate::sim::Fidelity`] (RoofCrawl, Gait).
    pub fidelity: Option<Fidelity>,
    /// What an action means: `"voltage"` (default) or `"gait_fraction"` (RoofCrawl).
    pub action_mode: Option<String>,
    /// Safety margin of the roof loss (mm).
    pub margin_mm: Option<f64>,
    /// Roofs of the episodes (RoofCrawl, Gait).
    pub course: Option<CourseOption>,
    /// Displacement that earns a reward of 1 (cm): per cycle for RoofCrawl, per phase for Gait.
    pub displacement_scale_cm: Option<f64>,
    /// Weight of the roof-loss term in the reward (RoofCrawl, Gait).
    pub loss_weight: Option<f64>,
    /// Roof loss that costs `loss_weight` (cm).
    pub loss_scale_cm: Option<f64>,
    /// The clear-pose roof loss is capped at this (cm), so a robot far below a high roof is
    /// not punished without end.
    pub loss_cap_cm: Option<f64>,
    /// Fixed penalty of a collision with the safety line (terminates the episode).
    pub collision_penalty: Option<f64>,
    /// Safety-line samples in the observation (RoofCrawl, Gait).
    pub roof_samples: Option<usize>,
    /// How far ahead of the front end the roof is observed (robot lengths).
    pub lookahead: Option<f64>,
    /// Profile (height) samples along the robot in the observation (Gait, TargetShape).
    pub profile_samples: Option<usize>,
    /// Target profiles (TargetShape).
    pub targets: Option<TargetSet>,
    /// Mean squared height error that counts as reaching the target (cm², TargetShape).
    pub success_error_cm2: Option<f64>,
    /// Shape error that costs a reward of 1 (cm², TargetShape).
    pub error_scale_cm2: Option<f64>,
}

impl EnvConfig {
    /// Parses a JSON object of options (`{}` for all defaults); errors name the key.
    pub fn from_json(text: &str) -> Result<EnvConfig> {
        let text = if text.trim().is_empty() { "{}" } else { text };
        serde_json::from_str(text).map_err(|e| {
            // Name the option whose value is wrong: try the keys one by one.
            if let Ok(serde_json::Value::Object(map)) = serde_json::from_str::<serde_json::Value>(text) {
                for (key, value) in map {
                    let single = serde_json::Value::Object([(key.clone(), value)].into_iter().collect());
                    if let Err(e) = serde_json::from_value::<EnvConfig>(single) {
                        return Error::invalid(format!("option '{key}'"), e.to_string());
                    }
                }
            }
            Error::invalid("environment options", e.to_string())
        })
    }

    /// The options set (not `None`), by key, with their values as JSON.
    pub fn set_options(&self) -> Vec<(String, serde_json::Value)> {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::Object(map)) => map.into_iter().filter(|(_, v)| !v.is_null()).collect(),
            _ => Vec::new(),
        }
    }

    /// Every option key there is.
    pub fn keys() -> Vec<String> {
        match serde_json::to_value(EnvConfig::default()) {
            Ok(serde_json::Value::Object(map)) => map.into_iter().map(|(k, _)| k).collect(),
            _ => Vec::new(),
        }
    }

    /// Errors for options set that `task` does not use.
    pub fn check_applies_to(&self, task: TaskKind) -> Result<()> {
        for (key, _) in self.set_options() {
            if !task.takes_option(&key) {
                let takers: Vec<&str> = TaskKind::all().filter(|k| k.takes_option(&key)).map(|k| k.name()).collect();
                return Err(Error::invalid(
                    format!("option '{key}'"),
                    format!("does not apply to {} (only to {})", task.name(), takers.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// The options as canonical JSON (keys in a fixed order, unset options left out): what
    /// snapshots fingerprint, independent of how the options were written.
    pub fn canonical_json(&self) -> String {
        let map: serde_json::Map<String, serde_json::Value> = self.set_options().into_iter().collect();
        serde_json::Value::Object(map).to_string()
    }

    /// The robot: the file named by `robot`, or the embedded default.
    pub fn load_robot(&self) -> Result<Robot> {
        match self.robot.as_deref() {
            None | Some("default") => Ok(Robot::default_robot()),
            Some(path) => Robot::from_file(Path::new(path)),
        }
    }
}

/// A list of strings, or one string as a list of one.
fn one_or_many<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Option<Vec<String>>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(String),
        Many(Vec<String>),
    }
    Ok(Option::<OneOrMany>::deserialize(d)?.map(|v| match v {
        OneOrMany::One(s) => vec![s],
        OneOrMany::Many(v) => v,
    }))
}

/// A positive finite option value, or its default; the error names the option.
pub(crate) fn positive(key: &str, value: Option<f64>, default: f64) -> Result<f64> {
    match value {
        None => Ok(default),
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        Some(v) => Err(Error::invalid(format!("option '{key}'"), format!("{v} must be a positive number"))),
    }
}

/// A non-negative finite option value, or its default.
pub(crate) fn non_negative(key: &str, value: Option<f64>, default: f64) -> Result<f64> {
    match value {
        None => Ok(default),
        Some(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Some(v) => Err(Error::invalid(format!("option '{key}'"), format!("{v} must be a non-negative number"))),
    }
}

/// A count option in `lo..=hi`, or its default.
pub(crate) fn count(key: &str, value: Option<usize>, default: usize, lo: usize, hi: usize) -> Result<usize> {
    match value {
        None => Ok(default),
        Some(v) if (lo..=hi).contains(&v) => Ok(v),
        Some(v) => Err(Error::invalid(format!("option '{key}'"), format!("{v} must be in {lo}..={hi}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_and_misplaced_options_are_named() {
        let e = EnvConfig::from_json(r#"{"substep": 4}"#).unwrap_err().to_string();
        assert!(e.contains("substep"), "{e}");
        let c = EnvConfig::from_json(r#"{"targets": "paper"}"#).unwrap();
        let e = c.check_applies_to(TaskKind::RoofCrawl).unwrap_err().to_string();
        assert!(e.contains("targets") && e.contains("TargetShape"), "{e}");
        assert!(c.check_applies_to(TaskKind::TargetShape).is_ok());
    }

    #[test]
    fn course_option_takes_names_and_generator_settings() {
        let c = EnvConfig::from_json(r#"{"course": "open"}"#).unwrap();
        assert_eq!(c.course, Some(CourseOption::Name("open".into())));
        let c = EnvConfig::from_json(r#"{"course": {"length_m": [0.2, 0.4]}}"#).unwrap();
        match c.course {
            Some(CourseOption::Spec(s)) => assert_eq!(s.length_m, (0.2, 0.4)),
            other => panic!("{other:?}"),
        }
        assert!(EnvConfig::from_json(r#"{"course": {"lenght_m": [0.2, 0.4]}}"#).is_err());
    }

    #[test]
    fn wrongly_typed_values_name_their_option() {
        for (json, key) in [
            (r#"{"substeps": 4, "loss_weight": "a"}"#, "loss_weight"),
            (r#"{"effects": [1]}"#, "effects"),
            (r#"{"action_mode": 3, "course": "open"}"#, "action_mode"),
        ] {
            let e = EnvConfig::from_json(json).unwrap_err().to_string();
            assert!(e.contains(&format!("option '{key}'")), "{json}: {e}");
        }
        let one = EnvConfig::from_json(r#"{"effects": "precurvature:kappa0_per_m=0.3"}"#).unwrap();
        assert_eq!(one.effects, Some(vec!["precurvature:kappa0_per_m=0.3".to_string()]));
        assert_eq!(EnvConfig::from_json("{}").unwrap().effects, None);
    }

    #[test]
    fn value_checks_name_the_option() {
        assert!(positive("loss_scale_cm", Some(f64::NAN), 1.0).unwrap_err().to_string().contains("loss_scale_cm"));
        assert_eq!(count("substeps", None, 8, 1, 64).unwrap(), 8);
        assert!(count("substeps", Some(0), 8, 1, 64).is_err());
    }
}
