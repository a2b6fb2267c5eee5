//! The target-shape controller on a plant: solve for the target with the (calibrated) model,
//! command the voltages through the plant boundary ([`Plant::command`]), read back the shape
//! the plant shows (exact for the simulator, the camera's points for a rig), and, if asked,
//! update the online calibration from that measurement (the paper's operation loop).

use super::target_shape::{ShapeSolution, Target, TargetShapeController};
use crate::calibration::{Calibration, NlmsOptions, DEFAULT_BINS};
use crate::error::{Error, Result};
use crate::plant::{Plant, Profile};

/// Points of the plant's profile polyline the heights at the target's x are read from.
const PROFILE_POINTS: usize = 401;

/// What one commanded target shape gave.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeCommand {
    /// The controller's solution (voltages, the model's MSE, evaluations, time).
    pub solution: ShapeSolution,
    /// The plant's heights at the target's x after the command (m).
    pub heights: Vec<f64>,
    /// The plant's mean squared error against the target (m²).
    pub mse: f64,
}

/// Heights (m) of `profile` at floor positions `xs` (m from the back end), linear between
/// the points of its polyline. A position beyond an end of the profile (a target that
/// reaches further than the plant's arch spans) reads that end's height: the end lies on the
/// floor there. Errors name a non-finite position.
pub fn heights_at_x(profile: &dyn Profile, xs: &[f64]) -> Result<Vec<f64>> {
    let line = profile.polyline(0.0, PROFILE_POINTS);
    xs.iter()
        .enumerate()
        .map(|(i, &x)| {
            if !x.is_finite() {
                return Err(Error::invalid(format!("target x[{i}]"), format!("{x} is not a finite position")));
            }
            let k = line.partition_point(|p| p.0 < x).clamp(1, line.len() - 1);
            let ((x0, y0), (x1, y1)) = (line[k - 1], line[k]);
            Ok(if x <= x0 {
                y0
            } else if x >= x1 {
                y1
            } else {
                y0 + (x - x0) / (x1 - x0) * (y1 - y0)
            })
        })
        .collect()
}

/// Solves `target` with `controller`, commands the voltages to `plant` and measures the
/// result at the target's x. With `online`, the measurement then updates the controller's
/// calibration by one normalised-LMS step (a zero calibration of [`DEFAULT_BINS`] bins is
/// started if it has none).
pub fn command_target_shape(
    plant: &mut dyn Plant,
    controller: &mut TargetShapeController,
    target: &Target,
    online: Option<&NlmsOptions>,
) -> Result<ShapeCommand> {
    let solution = controller.solve(target)?;
    plant.command(&solution.volts)?;
    let heights = heights_at_x(plant.profile(), target.x())?;
    let mse = target.mse(&heights);
    if let Some(options) = online {
        let shot = controller.model_mut().residuals_of(&solution.volts, target.x(), &heights)?;
        let robot = controller.model().robot();
        let mut calibration = match controller.model().calibration() {
            Some(c) => c.clone(),
            None => Calibration::zero(robot.length(), DEFAULT_BINS, robot.actuator_count())?,
        };
        calibration.nlms_update(&shot, options)?;
        controller.set_calibration(Some(calibration))?;
    }
    Ok(ShapeCommand { solution, heights, mse })
}
