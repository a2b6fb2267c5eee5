//! The physical effects the base model leaves out, as composable model edits shared by the
//! simulator (domain randomisation), the diagnostics and the hardware twin.
//!
//! An effect has a few physical parameters (0 everywhere means absent) and changes the model
//! through one or more *channels*: the voltages the actuators feel (gain, nonlinearity,
//! hysteresis, creep, drift), the shape problem the solver gets (pre-curvature, stiffness,
//! payloads and tethers, the ground), the geometry (large deflection) or the mapping to what
//! a camera measures. The solver never changes when an effect is added. Each effect declares
//! its parameters with units, prior ranges and plausible magnitudes, the state it needs, and
//! the effects it can be confused with, with the experiment that would separate them.
//!
//! The canonical names (`../shared/data/FORMAT.md`): `actuator_gain`, `voltage_nonlinearity`,
//! `hysteresis`, `creep`, `precurvature`, `segment_stiffness`, `point_mass`, `end_load`,
//! `large_deflection`, `adhesion`, `ground_shape`, `camera`, `drift`.

pub(crate) mod actuator_gain;
pub(crate) mod adhesion;
pub(crate) mod camera;
pub(crate) mod creep;
pub(crate) mod drift;
pub(crate) mod end_load;
pub(crate) mod ground_shape;
pub(crate) mod hysteresis;
pub(crate) mod large_deflection;
pub(crate) mod point_mass;
pub(crate) mod precurvature;
pub(crate) mod segment_stiffness;
pub(crate) mod spec;
pub(crate) mod stack;
pub(crate) mod voltage_nonlinearity;

use crate::beam::ShapeProblem;
use crate::error::{Error, Result};
use crate::robot::Robot;
use std::fmt;
use std::sync::Arc;

pub use spec::{EffectSpec, ResolvedSpec, SpecValue};
pub use stack::{AppliedEffect, EffectStack};

/// One parameter of an effect.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Name, with its unit as a suffix where it has one (`kappa0_per_m`).
    pub name: String,
    /// Unit, for reports (`1/m`, `kg`, `1` for fractions).
    pub unit: String,
    /// The physically possible range; fits are clipped to it.
    pub prior: (f64, f64),
    /// A typical magnitude of a real robot: the size of the secant step and of synthetic tests.
    pub plausible: f64,
    /// For a location or shape parameter (where a mass sits, how wide a hysteresis loop is):
    /// the values a linear screening tries. Empty for a magnitude, whose 0 means "absent".
    pub grid: Vec<f64>,
}

impl ParamInfo {
    /// A magnitude parameter (0 = absent).
    pub fn new(name: &str, unit: &str, prior: (f64, f64), plausible: f64) -> ParamInfo {
        ParamInfo { name: name.into(), unit: unit.into(), prior, plausible, grid: Vec::new() }
    }

    /// A location or shape parameter, screened at the values of `grid`.
    pub fn located(name: &str, unit: &str, prior: (f64, f64), plausible: f64, grid: &[f64]) -> ParamInfo {
        ParamInfo { name: name.into(), unit: unit.into(), prior, plausible, grid: grid.to_vec() }
    }

    /// True for a magnitude (as opposed to a location or shape) parameter.
    pub fn is_magnitude(&self) -> bool {
        self.grid.is_empty()
    }
}

/// State an effect reads besides the present voltages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Need {
    /// The sequence of voltages of the session.
    VoltageHistory,
    /// Time since the session started or since the last change.
    Time,
    /// Ambient temperature.
    Temperature,
}

/// Where an effect changes the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// The effective actuator voltages.
    Voltage,
    /// Free curvature of the cells.
    Curvature,
    /// Bending stiffness of the cells.
    Stiffness,
    /// Point or distributed loads.
    Load,
    /// The ground profile.
    Ground,
    /// The geometry of the beam theory (small slope vs elastica).
    Geometry,
    /// The contact condition at lift-off.
    Contact,
    /// The map from the robot's profile to what the camera reports.
    Measurement,
}

/// What an effect is, for the library, the reports and the user.
#[derive(Clone, Debug, PartialEq)]
pub struct EffectInfo {
    /// Canonical name.
    pub name: String,
    /// One line on the mechanism.
    pub summary: String,
    /// Its parameters.
    pub params: Vec<ParamInfo>,
    /// State it reads.
    pub needs: Vec<Need>,
    /// Where it changes the model.
    pub changes: Vec<Channel>,
    /// Effects whose signatures can look like this one's.
    pub confusable_with: Vec<String>,
    /// The experiment that tells it from them.
    pub separating_experiment: String,
}

/// What an effect may read about one shot besides its effective voltages.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShotContext {
    /// Seconds since the session started.
    pub time_s: f64,
    /// Ambient temperature (°C), if measured.
    pub temperature_c: Option<f64>,
}

/// A physical effect. Every hook has a no-op default; an effect implements those of its
/// channels. Parameters arrive as a slice in the order of [`EffectInfo::params`].
pub trait Effect: Send + Sync + fmt::Debug {
    /// What the effect is.
    fn info(&self) -> &EffectInfo;

    /// Turns the commanded voltages of one session's shots (in time order, with their times
    /// in s) into the voltages the actuators feel, in place.
    fn voltages(&self, _params: &[f64], _times: &[f64], _volts: &mut [Vec<f64>]) -> Result<()> {
        Ok(())
    }

    /// Edits one shot's shape problem, built by the robot from the effective voltages.
    fn problem(&self, _params: &[f64], _robot: &Robot, _shot: &ShotContext, _problem: &mut ShapeProblem) -> Result<()> {
        Ok(())
    }

    /// Weight of the geometrically exact (elastica) shape in the prediction (0: the
    /// small-slope model alone).
    fn elastica_weight(&self, _params: &[f64]) -> f64 {
        0.0
    }

    /// What the camera reports at horizontal position `x` (m from the back end) given the
    /// robot's underside profile `profile(x)` (m).
    fn measure(&self, _params: &[f64], x: f64, profile: &dyn Fn(f64) -> f64) -> f64 {
        profile(x)
    }
}

/// Every effect of the library, in canonical order.
pub fn library() -> Vec<Arc<dyn Effect>> {
    vec![
        Arc::new(actuator_gain::ActuatorGain::new()),
        Arc::new(voltage_nonlinearity::VoltageNonlinearity::new()),
        Arc::new(hysteresis::Hysteresis::new()),
        Arc::new(creep::Creep::new()),
        Arc::new(precurvature::Precurvature::new()),
        Arc::new(segment_stiffness::SegmentStiffness::new()),
        Arc::new(point_mass::PointMass::new()),
        Arc::new(end_load::EndLoad::new()),
        Arc::new(large_deflection::LargeDeflection::new()),
        Arc::new(adhesion::Adhesion::new()),
        Arc::new(ground_shape::GroundShape::new()),
        Arc::new(camera::Camera::new()),
        Arc::new(drift::Drift::new()),
    ]
}

/// The library effect called `name`.
pub fn by_name(name: &str) -> Result<Arc<dyn Effect>> {
    library().into_iter().find(|e| e.info().name == name).ok_or_else(|| {
        let names: Vec<String> = library().iter().map(|e| e.info().name.clone()).collect();
        Error::invalid(format!("effect '{name}'"), format!("is not in the library ({})", names.join(", ")))
    })
}

/// Helper for effect constructors: an [`EffectInfo`] from string slices.
pub(crate) fn info(
    name: &str,
    summary: &str,
    params: Vec<ParamInfo>,
    needs: &[Need],
    changes: &[Channel],
    confusable_with: &[&str],
    separating_experiment: &str,
) -> EffectInfo {
    EffectInfo {
        name: name.into(),
        summary: summary.into(),
        params,
        needs: needs.to_vec(),
        changes: changes.to_vec(),
        confusable_with: confusable_with.iter().map(|s| s.to_string()).collect(),
        separating_experiment: separating_experiment.into(),
    }
}

/// Index of the actuator whose span holds the middle of `cell` (for per-actuator edits).
pub(crate) fn actuator_of(robot: &Robot, cell: &crate::beam::Cell) -> usize {
    robot.actuator_at(0.5 * (cell.start + cell.end))
}
