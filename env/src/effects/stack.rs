//! Effects with their parameter values, composed: the voltage effects in order, then the
//! problem edits, the geometry and the measurement map.

use super::{Effect, ShotContext};
use crate::beam::ShapeProblem;
use crate::error::{Error, Result};
use crate::robot::Robot;
use std::sync::Arc;

/// An effect with its parameter values.
#[derive(Clone, Debug)]
pub struct AppliedEffect {
    /// The effect.
    pub effect: Arc<dyn Effect>,
    /// Its parameters, in the order of its [`super::EffectInfo::params`].
    pub params: Vec<f64>,
}

impl AppliedEffect {
    /// `effect` with parameters `params` (checked: count and finiteness).
    pub fn new(effect: Arc<dyn Effect>, params: Vec<f64>) -> Result<AppliedEffect> {
        let info = effect.info();
        if params.len() != info.params.len() {
            return Err(Error::invalid(
                format!("effect '{}'", info.name),
                format!("takes {} parameters, got {}", info.params.len(), params.len()),
            ));
        }
        for (p, v) in info.params.iter().zip(&params) {
            crate::error::finite(format!("effect '{}' parameter {}", info.name, p.name), *v)?;
        }
        Ok(AppliedEffect { effect, params })
    }

    /// Parses an effect spec of the library (`name:param=value,…`, see [`super::spec`]:
    /// omitted magnitudes are 0, omitted locations plausible), e.g.
    /// `precurvature:kappa0_per_m=0.3` or `actuator_gain:gain_3=-0.15`.
    pub fn parse(spec: &str) -> Result<AppliedEffect> {
        spec.parse::<super::EffectSpec>()?.applied(&super::library())
    }

    /// The canonical name.
    pub fn name(&self) -> &str {
        &self.effect.info().name
    }
}

/// Effects applied together.
#[derive(Clone, Debug, Default)]
pub struct EffectStack {
    /// In the order they act.
    pub effects: Vec<AppliedEffect>,
}

impl EffectStack {
    /// A stack of these effects.
    pub fn new(effects: Vec<AppliedEffect>) -> EffectStack {
        EffectStack { effects }
    }

    /// True without effects.
    pub fn is_empty(&self) -> bool {
        self.effects.is_empty()
    }

    /// The effective voltages of one session's shots (commanded `volts` in time order).
    pub fn voltages(&self, times: &[f64], volts: &mut [Vec<f64>]) -> Result<()> {
        for e in &self.effects {
            e.effect.voltages(&e.params, times, volts)?;
        }
        Ok(())
    }

    /// The shape problem of one shot at effective voltages `volts`, into `problem`.
    pub fn problem_into(
        &self,
        robot: &Robot,
        volts: &[f64],
        shot: &ShotContext,
        problem: &mut ShapeProblem,
    ) -> Result<()> {
        robot.cells_into(volts, &mut problem.cells)?;
        problem.point_loads.clear();
        problem.ground = Some(crate::beam::ObstacleProfile::flat(0.0)?);
        for e in &self.effects {
            e.effect.problem(&e.params, robot, shot, problem)?;
        }
        Ok(())
    }

    /// The shape problem at commanded voltages `volts` for a simulator that keeps no history
    /// (the voltage effects see a single shot at time 0), into `problem`. Without effects
    /// this only rewrites the cells, the simulator's hot path.
    pub fn build(&self, robot: &Robot, volts: &[f64], problem: &mut ShapeProblem) -> Result<()> {
        if self.effects.is_empty() {
            return robot.cells_into(volts, &mut problem.cells);
        }
        let mut effective = [volts.to_vec()];
        self.voltages(&[0.0], &mut effective)?;
        self.problem_into(robot, &effective[0], &ShotContext::default(), problem)
    }

    /// The weight of the elastica in the prediction (the sum over effects, clamped to [0, 2]).
    pub fn elastica_weight(&self) -> f64 {
        self.effects.iter().map(|e| e.effect.elastica_weight(&e.params)).sum::<f64>().clamp(0.0, 2.0)
    }

    /// True if some effect maps measurements.
    pub fn maps_measurements(&self) -> bool {
        self.effects.iter().any(|e| e.effect.info().changes.contains(&super::Channel::Measurement))
    }

    /// What the camera reports at `x` given the robot's profile: the measurement maps of the
    /// effects composed (the first one is applied to the true profile).
    pub fn measure(&self, x: f64, profile: &dyn Fn(f64) -> f64) -> f64 {
        fn apply(effects: &[AppliedEffect], x: f64, profile: &dyn Fn(f64) -> f64) -> f64 {
            match effects.split_last() {
                None => profile(x),
                Some((last, rest)) => last.effect.measure(&last.params, x, &|u| apply(rest, u, profile)),
            }
        }
        apply(&self.effects, x, profile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_library_effect_is_neutral_at_zero() {
        let robot = Robot::default_robot();
        let v = [300.0, 258.0, -1292.0, 258.0, 300.0];
        let base = robot.problem(&v).unwrap();
        for effect in super::super::library() {
            let n = effect.info().params.len();
            let mut zero = vec![0.0; n];
            if effect.info().name == "point_mass" {
                zero[1] = 0.3; // a position, not a magnitude
            }
            let stack = EffectStack::new(vec![AppliedEffect::new(effect.clone(), zero).unwrap()]);
            let mut volts = vec![v.to_vec(); 3];
            stack.voltages(&[1.0, 2.0, 3.0], &mut volts).unwrap();
            assert!(volts.iter().all(|x| x == &v), "{}", effect.info().name);
            let mut p = base.clone();
            stack.problem_into(&robot, &v, &ShotContext::default(), &mut p).unwrap();
            assert_eq!(p.cells, base.cells, "{}", effect.info().name);
            assert!(p.point_loads.is_empty(), "{}", effect.info().name);
            assert_eq!(stack.measure(0.1, &|x| 2.0 * x), 0.2, "{}", effect.info().name);
            assert_eq!(stack.elastica_weight(), 0.0);
        }
    }

    #[test]
    fn adhesion_survives_a_ground_shape_in_either_order() {
        let robot = Robot::default_robot();
        let v = [300.0, 258.0, -1292.0, 258.0, 300.0];
        for order in [
            ["adhesion:energy_j_per_m2=0.02", "ground_shape:bowl_per_m=0.03"],
            ["ground_shape:bowl_per_m=0.03", "adhesion:energy_j_per_m2=0.02"],
        ] {
            let stack = EffectStack::new(order.iter().map(|s| AppliedEffect::parse(s).unwrap()).collect());
            let mut p = robot.problem(&v).unwrap();
            stack.problem_into(&robot, &v, &ShotContext::default(), &mut p).unwrap();
            let g = p.ground.as_ref().unwrap();
            assert!(!g.knots().is_empty(), "{order:?}: the bowl is lost");
            assert!((g.adhesion() - 0.02 * robot.width).abs() < 1e-15, "{order:?}: adhesion {}", g.adhesion());
        }
    }
}
