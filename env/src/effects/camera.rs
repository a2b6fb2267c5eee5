//! `camera`: the vision system's calibration: an offset dy, a tilt θ and a scale error s
//! about the strip's middle x_c = L/2: `y_meas(x) = (1 + s) · y(x / (1 + s)) + θ (x − x_c) + dy`.
//! Offset and tilt show on a flat robot at 0 V; scale grows with the shape.

use super::{info, Channel, Effect, EffectInfo, ParamInfo};

/// Horizontal centre of the tilt (m): the middle of the default 0.5 m strip.
pub const TILT_CENTRE_M: f64 = 0.25;

/// Camera calibration errors.
#[derive(Debug)]
pub struct Camera {
    info: EffectInfo,
}

impl Camera {
    /// The effect with parameters `offset_m`, `tilt_rad` and `scale`.
    pub fn new() -> Camera {
        Camera {
            info: info(
                "camera",
                "the camera reports heights offset by dy, tilted by θ and scaled by 1 + s",
                vec![
                    ParamInfo::new("offset_m", "m", (-0.005, 0.005), 0.0003),
                    ParamInfo::new("tilt_rad", "rad", (-0.05, 0.05), 0.005),
                    ParamInfo::new("scale", "1", (-0.2, 0.2), 0.02),
                ],
                &[],
                &[Channel::Measurement],
                &["ground_shape", "actuator_gain", "precurvature"],
                "image a ruler or checkerboard in the robot's plane, and shots at 0 V",
            ),
        }
    }
}

impl Default for Camera {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for Camera {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn measure(&self, p: &[f64], x: f64, profile: &dyn Fn(f64) -> f64) -> f64 {
        let (dy, tilt, s) = (p[0], p[1], p[2]);
        let scale = 1.0 + s;
        scale * profile(x / scale) + tilt * (x - TILT_CENTRE_M) + dy
    }
}
