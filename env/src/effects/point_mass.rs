//! `point_mass`: a payload, connector or glue blob: a mass m at arc length s_m, a point force
//! m·g down. Invisible while that point lies on the ground.

use super::{info, Channel, Effect, EffectInfo, ParamInfo, ShotContext};
use crate::beam::{PointLoad, ShapeProblem};
use crate::error::Result;
use crate::robot::Robot;

/// Standard gravity of the model (m/s²; MODEL.md uses 9.8).
pub const G: f64 = 9.8;

/// A concentrated mass.
#[derive(Debug)]
pub struct PointMass {
    info: EffectInfo,
}

impl PointMass {
    /// The effect with parameters `mass_kg` and `s_m` (where along the strip).
    pub fn new() -> PointMass {
        PointMass {
            info: info(
                "point_mass",
                "a mass m at arc length s_m pulls the strip down there",
                vec![
                    ParamInfo::new("mass_kg", "kg", (0.0, 0.02), 0.0015),
                    ParamInfo::located("s_m", "m", (0.0, 0.5), 0.25, &[0.05, 0.15, 0.25, 0.35, 0.45]),
                ],
                &[],
                &[Channel::Load],
                &["precurvature", "segment_stiffness", "end_load"],
                "voltage patterns that lift different regions in turn: the load shows only when its point is lifted",
            ),
        }
    }
}

impl Default for PointMass {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for PointMass {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn problem(&self, p: &[f64], _robot: &Robot, _shot: &ShotContext, problem: &mut ShapeProblem) -> Result<()> {
        let (m, s) = (p[0], p[1].clamp(0.0, problem.length));
        if m != 0.0 {
            problem.point_loads.push(PointLoad { s, force_down: m * G, couple_ccw: 0.0 });
        }
        Ok(())
    }
}
