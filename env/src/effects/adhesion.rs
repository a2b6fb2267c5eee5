//! `adhesion`: the strip sticks to the floor with an adhesion energy w per area; peeling it
//! off at a lift-off edge needs a bending couple √(2 w b EI) there (a curvature jump
//! √(2 w b / EI)), so contact patches are longer and lift-off edges sharper than the model's.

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

    fn problem(&self, p: &[f64], robot: &Robot, _shot: &ShotContext, _problem: &mut ShapeProblem) -> Result<()> {
        if p[0] < 0.0 {
            return Err(Error::invalid("adhesion energy_j_per_m2", format!("{} must not be negative", p[0])));
        }
        let _ = robot;
        if p[0] > 0.0 {
            return Err(Error::invalid("effect 'adhesion'", "the solver's lift-off couple is not built yet"));
        }
        Ok(())
    }
}
