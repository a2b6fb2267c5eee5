//! `voltage_nonlinearity`: the MFC's strain grows faster than linearly with voltage and
//! differently for the two polarities: `V_eff = V + β V² / V_ref`, then `× (1 + a)` for V < 0,
//! with V_ref = 1500 V. β makes the response even in part (R(V) + R(−V) ≠ 0); a shows only in
//! arching (V < 0) shots.

use super::{info, Channel, Effect, EffectInfo, ParamInfo};

/// The voltage scale of β (V).
pub const V_REF: f64 = 1500.0;

/// Quadratic and polarity-asymmetric voltage–strain.
#[derive(Debug)]
pub struct VoltageNonlinearity {
    info: EffectInfo,
}

impl VoltageNonlinearity {
    /// The effect with parameters `beta` (fraction at 1500 V) and `negative_gain` (fraction).
    pub fn new() -> VoltageNonlinearity {
        VoltageNonlinearity {
            info: info(
                "voltage_nonlinearity",
                "strain grows as V + βV²/1500 V, with an extra gain a for negative voltages",
                vec![
                    ParamInfo::new("beta", "1", (-0.5, 0.5), 0.1),
                    ParamInfo::new("negative_gain", "1", (-0.5, 0.5), 0.1),
                ],
                &[],
                &[Channel::Voltage],
                &["actuator_gain", "hysteresis", "large_deflection"],
                "±V pairs at three or more amplitudes (the even part and the growth rate), with both sweep directions",
            ),
        }
    }
}

impl Default for VoltageNonlinearity {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for VoltageNonlinearity {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn voltages(&self, p: &[f64], _times: &[f64], volts: &mut [Vec<f64>]) -> crate::error::Result<()> {
        let (beta, a) = (p[0], p[1]);
        for v in volts.iter_mut().flatten() {
            let w = *v + beta * *v * *v / V_REF;
            *v = if *v < 0.0 { w * (1.0 + a) } else { w };
        }
        Ok(())
    }
}
