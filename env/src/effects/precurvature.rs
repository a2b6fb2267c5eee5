//! `precurvature`: a residual free curvature κ₀ everywhere (bonding at the cure temperature
//! with mismatched expansion, or an amplifier offset): `κ = κ₀ + γV`. The robot is not flat
//! at 0 V — its ends curl up for κ₀ > 0.

use super::{info, Channel, Effect, EffectInfo, ParamInfo, ShotContext};
use crate::beam::ShapeProblem;
use crate::error::Result;
use crate::robot::Robot;

/// Uniform residual curvature.
#[derive(Debug)]
pub struct Precurvature {
    info: EffectInfo,
}

impl Precurvature {
    /// The effect with parameter `kappa0_per_m`.
    pub fn new() -> Precurvature {
        Precurvature {
            info: info(
                "precurvature",
                "a residual free curvature κ₀ on the whole strip, present at 0 V",
                vec![ParamInfo::new("kappa0_per_m", "1/m", (-3.0, 3.0), 0.3)],
                &[],
                &[Channel::Curvature],
                &["point_mass", "ground_shape", "camera", "end_load"],
                "shots at 0 V, and the robot flipped or moved on the floor (κ₀ moves with the body, the ground stays)",
            ),
        }
    }
}

impl Default for Precurvature {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for Precurvature {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn problem(&self, p: &[f64], _robot: &Robot, _shot: &ShotContext, problem: &mut ShapeProblem) -> Result<()> {
        problem.cells.iter_mut().for_each(|c| c.curvature += p[0]);
        Ok(())
    }
}
