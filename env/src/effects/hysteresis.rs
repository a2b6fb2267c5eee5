//! `hysteresis`: rate-independent hysteresis of the MFC (about 20 % of stroke), as one
//! Prandtl–Ishlinskii play operator per actuator: `V_eff = (1 − w) V + w · play_r(V)`, the play
//! of width r starting at 0 V with each session. The same voltage gives a different shape
//! approached from below than from above.

use super::{info, Channel, Effect, EffectInfo, Need, ParamInfo};

/// Play-operator hysteresis.
#[derive(Debug)]
pub struct Hysteresis {
    info: EffectInfo,
}

impl Hysteresis {
    /// The effect with parameters `width_v` (play half-width r, V) and `weight` (w).
    pub fn new() -> Hysteresis {
        Hysteresis {
            info: info(
                "hysteresis",
                "a play operator of half-width r and weight w lags the voltage each actuator feels",
                vec![
                    ParamInfo::located("width_v", "V", (0.0, 1000.0), 250.0, &[100.0, 250.0, 500.0]),
                    ParamInfo::new("weight", "1", (0.0, 1.0), 0.15),
                ],
                &[Need::VoltageHistory],
                &[Channel::Voltage],
                &["creep", "adhesion", "voltage_nonlinearity"],
                "up and down staircase sweeps with fixed dwell: the residual flips sign at each reversal",
            ),
        }
    }
}

impl Default for Hysteresis {
    fn default() -> Self {
        Self::new()
    }
}

/// The play operator of half-width `r` from state `z` driven to `v` (monotone ramps between
/// shots only need the end point).
pub fn play(z: f64, v: f64, r: f64) -> f64 {
    z.clamp(v - r, v + r)
}

impl Effect for Hysteresis {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn voltages(&self, p: &[f64], _times: &[f64], volts: &mut [Vec<f64>]) -> crate::error::Result<()> {
        let (r, w) = (p[0].max(0.0), p[1]);
        let n = volts.first().map_or(0, |v| v.len());
        let mut z = vec![0.0; n];
        for v in volts.iter_mut() {
            for (vk, zk) in v.iter_mut().zip(z.iter_mut()) {
                *zk = play(*zk, *vk, r);
                *vk = (1.0 - w) * *vk + w * *zk;
            }
        }
        Ok(())
    }
}
