//! `adhesion`: the strip sticks to the floor with an adhesion energy w per area; peeling it
//! off at a lift-off edge needs a bending couple √(2 w b EI) there (a curvature jump
//! √(2 w b / EI)), so contact patches are longer and lift-off edges sharper than the model's.
//!
//! The effect sets the ground's adhesion energy per length, w b ([`ObstacleProfile::with_adhesion`]);
//! the shape solver places every lift-off edge where it carries the peel couple
//! ([`crate::beam::peel`]). An effect that replaces the ground afterwards (`ground_shape`
//! listed after `adhesion`) drops it.
//!
//! [`ObstacleProfile::with_adhesion`]: crate::beam::ObstacleProfile::with_adhesion

use super::{info, Channel, Effect, EffectInfo, ParamInfo, ShotContext};
use crate::beam::ShapeProblem;
use crate::error::{Error, Result};
use crate::robot::Robot;

/// Adhesion at lift-off.
#[derive(Debug)]
pub struct Adhesion {
    info: EffectInfo,
}

impl Adhesion {
    /// The effect with parameter `energy_j_per_m2` (w).
    pub fn new() -> Adhesion {
        Adhesion {
            info: info(
                "adhesion",
                "the floor holds the strip with an adhesion energy w: peeling needs a couple at lift-off",
                vec![ParamInfo::new("energy_j_per_m2", "J/m²", (0.0, 0.5), 0.02)],
                &[],
                &[Channel::Contact],
                &["hysteresis", "precurvature"],
                "the same shape reached by lifting vs by landing, and a clean vs a dusty floor",
            ),
        }
    }
}

impl Default for Adhesion {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for Adhesion {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn problem(&self, p: &[f64], robot: &Robot, _shot: &ShotContext, problem: &mut ShapeProblem) -> Result<()> {
        let w = p[0];
        if !w.is_finite() {
            return Err(Error::invalid("adhesion energy_j_per_m2", format!("{w} is not a finite number")));
        }
        if w < 0.0 {
            return Err(Error::invalid("adhesion energy_j_per_m2", format!("{w} must not be negative")));
        }
        if w == 0.0 {
            return Ok(());
        }
        // The ground holds the strip's whole width: w b per unit length of contact.
        if let Some(ground) = problem.ground.take() {
            problem.ground = Some(ground.with_adhesion(w * robot.width)?);
        }
        Ok(())
    }
}
