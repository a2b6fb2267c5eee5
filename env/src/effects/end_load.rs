//! `end_load`: a tether, cable or wire bundle at one end of the strip: a downward force F and a
//! counter-clockwise couple M there, either sign. The `end` parameter says which end: 0 the
//! back end (s = 0), 1 the front end (s = L, the default); it is a choice, not a quantity (a
//! value below ½ is the back end), so a fit holds it where the screening put it. Visible only
//! when that end is lifted.

use super::{info, Channel, Effect, EffectInfo, ParamInfo, ShotContext};
use crate::beam::{PointLoad, ShapeProblem};
use crate::error::{Error, Result};
use crate::robot::Robot;

/// A load at one end.
#[derive(Debug)]
pub struct EndLoad {
    info: EffectInfo,
}

impl EndLoad {
    /// The effect with parameters `force_n` (down), `couple_nm` (counter-clockwise) and `end`
    /// (0 back, 1 front).
    pub fn new() -> EndLoad {
        EndLoad {
            info: info(
                "end_load",
                "a tether at one end pulls it down (or up) by F and twists it by M",
                vec![
                    ParamInfo::new("force_n", "N", (-0.1, 0.1), 0.005),
                    ParamInfo::new("couple_nm", "N·m", (-0.005, 0.005), 0.0002),
                    ParamInfo::located("end", "1", (0.0, 1.0), 1.0, &[0.0, 1.0]),
                ],
                &[],
                &[Channel::Load],
                &["point_mass", "precurvature"],
                "shots that lift the loaded end, with the cable slack and taut",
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
        if !(0.0..=1.0).contains(&p[2]) {
            return Err(Error::invalid("end_load end", format!("{} must be 0 (back end) or 1 (front end)", p[2])));
        }
        if p[0] != 0.0 || p[1] != 0.0 {
            let s = if p[2] < 0.5 { 0.0 } else { problem.length };
            problem.point_loads.push(PointLoad { s, force_down: p[0], couple_ccw: p[1] });
        }
        Ok(())
    }
}
