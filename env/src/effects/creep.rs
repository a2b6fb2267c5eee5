//! `creep`: after a voltage step the piezo keeps moving, logarithmically in time (PI's creep
//! law, typically 1–2 % per decade): `V_eff,k = V_k + c · ΔV_k · log10(t / t₀)`, with ΔV_k the
//! actuator's last voltage step, t the time since it (taken as completed right after the
//! previous shot, or at the session start) and t₀ = 0.1 s.

use super::{info, Channel, Effect, EffectInfo, Need, ParamInfo};

/// The reference time of the creep law (s).
pub const T0_S: f64 = 0.1;

/// Logarithmic creep after voltage steps.
#[derive(Debug)]
pub struct Creep {
    info: EffectInfo,
}

impl Creep {
    /// The effect with parameter `per_decade` (c, a fraction of the step per decade).
    pub fn new() -> Creep {
        Creep {
            info: info(
                "creep",
                "each voltage step keeps acting, growing by a fraction c per decade of time since it",
                vec![ParamInfo::new("per_decade", "1", (-0.1, 0.2), 0.02)],
                &[Need::VoltageHistory, Need::Time],
                &[Channel::Voltage],
                &["hysteresis", "drift"],
                "shots at 0.3, 3, 30 and 300 s after the same step",
            ),
        }
    }
}

impl Default for Creep {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for Creep {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn voltages(&self, p: &[f64], times: &[f64], volts: &mut [Vec<f64>]) -> crate::error::Result<()> {
        let c = p[0];
        let n = volts.first().map_or(0, |v| v.len());
        // Per actuator: the last step (ΔV) and when it happened.
        let mut held = vec![0.0; n];
        let mut step = vec![0.0; n];
        let mut since = vec![0.0; n];
        let mut previous_time = 0.0;
        for (v, &t) in volts.iter_mut().zip(times) {
            for k in 0..n {
                if v[k] != held[k] {
                    step[k] = v[k] - held[k];
                    since[k] = previous_time;
                    held[k] = v[k];
                }
                let dt = (t - since[k]).max(T0_S);
                v[k] += c * step[k] * (dt / T0_S).log10();
            }
            previous_time = t;
        }
        Ok(())
    }
}
