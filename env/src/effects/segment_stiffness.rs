//! `segment_stiffness`: an actuator segment's bending stiffness differs by a fraction e_k
//! (epoxy thickness, steel gauge): `EI_k (1 + e_k)`; the piezo moment is unchanged, so its free
//! curvature per volt becomes `γ_k / (1 + e_k)`. Shows where the segment is lifted, even at
//! 0 V on it.

use super::{actuator_of, info, Channel, Effect, EffectInfo, ParamInfo, ShotContext};
use crate::beam::ShapeProblem;
use crate::error::Result;
use crate::robot::Robot;

/// Per-segment stiffness errors.
#[derive(Debug)]
pub struct SegmentStiffness {
    info: EffectInfo,
}

impl SegmentStiffness {
    /// The effect with parameters `stiffness_1` … `stiffness_5` (fractions).
    pub fn new() -> SegmentStiffness {
        let params = (1..=5).map(|k| ParamInfo::new(&format!("stiffness_{k}"), "1", (-0.6, 1.5), 0.3)).collect();
        SegmentStiffness {
            info: info(
                "segment_stiffness",
                "a segment's EI is off by a fraction e_k (its curvature per volt by 1/(1+e_k))",
                params,
                &[],
                &[Channel::Stiffness, Channel::Curvature],
                &["actuator_gain", "point_mass"],
                "shots where the segment is lifted but not driven (V_k = 0): its sag shows EI, not gain",
            ),
        }
    }
}

impl Default for SegmentStiffness {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for SegmentStiffness {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn problem(&self, p: &[f64], robot: &Robot, _shot: &ShotContext, problem: &mut ShapeProblem) -> Result<()> {
        for c in problem.cells.iter_mut() {
            let e = p.get(actuator_of(robot, c)).copied().unwrap_or(0.0).max(-0.95);
            c.stiffness *= 1.0 + e;
            c.curvature /= 1.0 + e;
        }
        Ok(())
    }
}
