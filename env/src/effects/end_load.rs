//! `end_load`: a tether or wire bundle at the front end (s = L): a downward force F and a
//! counter-clockwise couple M there. Visible only when that end is lifted.

use super::{info, Channel, Effect, EffectInfo, ParamInfo, ShotContext};
use crate::beam::{PointLoad, ShapeProblem};
use crate::error::Result;
use crate::robot::Robot;

/// A load at the front end.
#[derive(Debug)]
pub struct EndLoad {
    info: EffectInfo,
}

impl EndLoad {
    /// The effect with parameters `force_n` (down) and `couple_nm` (counter-clockwise).
    pub fn new() -> EndLoad {
        EndLoad {
            info: info(
                "end_load",
                "a tether at the front end pulls it down by F and twists it by M",
                vec![
                    ParamInfo::new("force_n", "N", (-0.1, 0.1), 0.005),
                    ParamInfo::new("couple_nm", "N·m", (-0.005, 0.005), 0.0002),
                ],
                &[],
                &[Channel::Load],
                &["point_mass", "precurvature"],
                "shots that lift the front end, with the cable slack and taut",
            ),
        }
    }
}

impl Default for EndLoad {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for EndLoad {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn problem(&self, p: &[f64], _robot: &Robot, _shot: &ShotContext, problem: &mut ShapeProblem) -> Result<()> {
        if p[0] != 0.0 || p[1] != 0.0 {
            problem.point_loads.push(PointLoad { s: problem.length, force_down: p[0], couple_ccw: p[1] });
        }
        Ok(())
    }
}
