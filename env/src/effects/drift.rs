//! `drift`: slow change with clock time (temperature, ageing, charge): the gain drifts by a
//! fraction d per hour and the free curvature by κ̇ per hour since the session started:
//! `V_eff = (1 + d·τ) V`, `κ += κ̇·τ`, τ in hours.

use super::{info, Channel, Effect, EffectInfo, Need, ParamInfo, ShotContext};
use crate::beam::ShapeProblem;
use crate::error::Result;
use crate::robot::Robot;

/// Drift with clock time.
#[derive(Debug)]
pub struct Drift {
    info: EffectInfo,
}

impl Drift {
    /// The effect with parameters `gain_per_hour` and `kappa_per_m_per_hour`.
    pub fn new() -> Drift {
        Drift {
            info: info(
                "drift",
                "gain and free curvature change slowly with time since the session started",
                vec![
                    ParamInfo::new("gain_per_hour", "1/h", (-2.0, 2.0), 0.2),
                    ParamInfo::new("kappa_per_m_per_hour", "1/(m·h)", (-5.0, 5.0), 0.3),
                ],
                &[Need::Time],
                &[Channel::Voltage, Channel::Curvature],
                &["creep", "actuator_gain", "precurvature"],
                "sentinel shots at one fixed voltage repeated through the session (and a logged temperature)",
            ),
        }
    }
}

impl Default for Drift {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for Drift {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn voltages(&self, p: &[f64], times: &[f64], volts: &mut [Vec<f64>]) -> crate::error::Result<()> {
        for (v, &t) in volts.iter_mut().zip(times) {
            let f = 1.0 + p[0] * t / 3600.0;
            v.iter_mut().for_each(|x| *x *= f);
        }
        Ok(())
    }

    fn problem(&self, p: &[f64], _robot: &Robot, shot: &ShotContext, problem: &mut ShapeProblem) -> Result<()> {
        let dk = p[1] * shot.time_s / 3600.0;
        problem.cells.iter_mut().for_each(|c| c.curvature += dk);
        Ok(())
    }
}
