//! The gaits of the core, for Python: the one definition of the forward gait and of the
//! tallest arch, so scripted policies and controllers do not write them again.

use crate::errors::IntoPyResult;
use inchworm::rl::tallest_arch_voltages;
use inchworm::robot::VoltageLimits;
use inchworm::sim::Gait;
use pyo3::prelude::*;

/// The states (V) of the forward gait of arch voltages `voltages` (five): flat →
/// (V1,0,0,0,0) → (V1,V2,V3,V4,0) → (0,V2,V3,V4,V5) → (0,0,0,0,V5); the cycle returns to the
/// first state.
#[pyfunction]
pub fn forward_gait_states(voltages: Vec<f64>) -> PyResult<Vec<Vec<f64>>> {
    Ok(Gait::forward(&voltages).py()?.states)
}

/// The voltages (V) of the tallest forward arch of a robot with `actuators` actuators and
/// command limits `(min, max)`: the outer actuators at the highest, the middle one(s) at the
/// lowest command voltage.
#[pyfunction]
pub fn tallest_arch_voltages_of(actuators: usize, limits: (f64, f64)) -> Vec<f64> {
    tallest_arch_voltages(actuators, VoltageLimits { min: limits.0, max: limits.1 })
}
