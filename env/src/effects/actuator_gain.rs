//! `actuator_gain`: each actuator's free curvature per volt differs from the nominal γ by a
//! fraction g_k (bond thickness, fibre volume, depolarisation): `V_eff,k = (1 + g_k) V_k`.

use super::{info, Channel, Effect, EffectInfo, ParamInfo};

/// Per-actuator gain errors.
#[derive(Debug)]
pub struct ActuatorGain {
    info: EffectInfo,
}

impl ActuatorGain {
    /// The effect with five parameters `gain_1` … `gain_5` (fractions).
    pub fn new() -> ActuatorGain {
        let params = (1..=5).map(|k| ParamInfo::new(&format!("gain_{k}"), "1", (-0.6, 0.6), 0.15)).collect();
        ActuatorGain {
            info: info(
                "actuator_gain",
                "each actuator's curvature per volt is off by a fraction g_k",
                params,
                &[],
                &[Channel::Voltage],
                &["segment_stiffness", "voltage_nonlinearity", "camera", "drift"],
                "single-actuator voltage sweeps, and shots where a passive segment is lifted (stiffness shows there, gain does not)",
            ),
        }
    }
}

impl Default for ActuatorGain {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for ActuatorGain {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn voltages(&self, p: &[f64], _times: &[f64], volts: &mut [Vec<f64>]) -> crate::error::Result<()> {
        for v in volts.iter_mut() {
            for (vk, g) in v.iter_mut().zip(p) {
                *vk *= 1.0 + g;
            }
        }
        Ok(())
    }
}
