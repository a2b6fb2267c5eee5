//! `ground_shape`: the floor under the robot is not flat: a bowl of curvature c and a tilt a
//! about the strip's middle, `g(x) = a (x − L/2) + ½ c (x − L/2)²` (x ≈ s, small slopes). Inside
//! contact the robot follows it; it moves with the robot's position on the floor.

use super::{info, Channel, Effect, EffectInfo, ParamInfo, ShotContext};
use crate::beam::{ObstacleProfile, ShapeProblem};
use crate::error::Result;
use crate::robot::Robot;

/// A bowl-shaped, tilted floor.
#[derive(Debug)]
pub struct GroundShape {
    info: EffectInfo,
}

impl GroundShape {
    /// The effect with parameters `bowl_per_m` (c) and `tilt_rad` (a).
    pub fn new() -> GroundShape {
        GroundShape {
            info: info(
                "ground_shape",
                "the floor is a bowl of curvature c, tilted by a, under the robot",
                vec![ParamInfo::new("bowl_per_m", "1/m", (-1.0, 1.0), 0.03), ParamInfo::new("tilt_rad", "rad", (-0.05, 0.05), 0.004)],
                &[],
                &[Channel::Ground],
                &["camera", "precurvature"],
                "move the robot along the floor (the ground stays, the robot's own shape moves), or image the bare floor",
            ),
        }
    }
}

impl Default for GroundShape {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for GroundShape {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn problem(&self, p: &[f64], _robot: &Robot, _shot: &ShotContext, problem: &mut ShapeProblem) -> Result<()> {
        let (c, a) = (p[0], p[1]);
        if c == 0.0 && a == 0.0 {
            return Ok(());
        }
        let l = problem.length;
        let m = 0.5 * l;
        // The quadratic is exact in a cubic Hermite profile on any knots.
        let knots = vec![0.0, m, l];
        let g = |x: f64| a * (x - m) + 0.5 * c * (x - m) * (x - m);
        let dg = |x: f64| a + c * (x - m);
        let values = knots.iter().map(|&x| g(x)).collect();
        let slopes = knots.iter().map(|&x| dg(x)).collect();
        // The floor's stickiness (set by `adhesion`, in either order) carries over.
        let adhesion = problem.ground.as_ref().map_or(0.0, |g| g.adhesion());
        problem.ground = Some(ObstacleProfile::from_hermite(knots, values, slopes)?.with_adhesion(adhesion)?);
        Ok(())
    }
}
