//! The model's prediction of every measured point: effective voltages per session, one shape
//! problem and solve per shot (warm-started from the shot's last solution), the elastica where
//! large deflection is on, and the camera map at the measured x positions.

use super::dataset::Dataset;
use crate::beam::{Shape, ShapeProblem, ShapeSolver, SolverOptions};
use crate::effects::{EffectStack, ShotContext};
use crate::error::Result;
use crate::robot::Robot;

/// The arc length where a small-slope shape reaches horizontal distance `x` from its back end
/// (`x(s) = s − ∫½w'²`), clamped to the strip.
pub fn s_at_x(shape: &Shape, x: f64) -> f64 {
    let l = shape.length();
    let mut s = x.clamp(0.0, l);
    for _ in 0..4 {
        let slope = shape.slope(s);
        let f = shape.x_of(s) - x;
        s = (s - f / (1.0 - 0.5 * slope * slope).max(0.5)).clamp(0.0, l);
        if f.abs() < 1e-12 {
            break;
        }
    }
    s
}

/// The height of an elastica shape at horizontal distance `x` from its back end (linear
/// between its nodes; clamped to its ends).
pub fn elastica_height_at_x(e: &crate::elastica::ElasticaShape, x: f64) -> f64 {
    let (xs, ys) = (e.x(), e.y());
    let j = xs.partition_point(|&v| v <= x);
    if j == 0 {
        return ys[0];
    }
    if j >= xs.len() {
        return ys[ys.len() - 1];
    }
    let (x0, x1) = (xs[j - 1], xs[j]);
    let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
    ys[j - 1] + t * (ys[j] - ys[j - 1])
}

/// Model predictions of a dataset, with per-shot warm starts kept between calls.
#[derive(Debug)]
pub struct Predictor {
    robot: Robot,
    solver: ShapeSolver,
    problem: ShapeProblem,
    shapes: Vec<Shape>,
    elastica: Vec<Option<crate::elastica::ElasticaShape>>,
    volts: Vec<Vec<f64>>,
    /// Shape solves done (for reports and benchmarks).
    pub solves: usize,
    /// Shots whose elastica solve failed (warm and cold) and that were predicted by the
    /// small-slope shape instead: a failed solve costs that shot's accuracy, not the whole
    /// candidate.
    pub fallbacks: usize,
}

impl Predictor {
    /// A predictor for `robot`.
    pub fn new(robot: &Robot) -> Result<Predictor> {
        let zeros = vec![0.0; robot.actuator_count()];
        Ok(Predictor {
            problem: robot.problem(&zeros)?,
            robot: robot.clone(),
            solver: ShapeSolver::new(SolverOptions::default())?,
            shapes: Vec::new(),
            elastica: Vec::new(),
            volts: Vec::new(),
            solves: 0,
            fallbacks: 0,
        })
    }

    /// The small-slope shapes of the last prediction, per shot.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Predicts every point of `data` under `effects` into `out` (m).
    pub fn predict(&mut self, data: &Dataset, effects: &EffectStack, out: &mut Vec<f64>) -> Result<()> {
        out.clear();
        out.resize(data.len(), 0.0);
        if self.shapes.len() != data.shots() {
            self.shapes = vec![Shape::default(); data.shots()];
            self.elastica = vec![None; data.shots()];
        }
        self.volts.clone_from(&data.volts);
        for range in &data.sessions {
            effects.voltages(&data.time_s[range.clone()], &mut self.volts[range.clone()])?;
        }
        let weight = effects.elastica_weight();
        for shot in 0..data.shots() {
            let ctx = ShotContext { time_s: data.time_s[shot], temperature_c: data.temperature_c[shot] };
            effects.problem_into(&self.robot, &self.volts[shot], &ctx, &mut self.problem)?;
            if self.problem.ground.as_ref().is_some_and(|g| g.adhesion() > 0.0) {
                // With adhesion the equilibrium depends on where the search starts (a peeled
                // edge is held where it is): always from the cold start, so the prediction is
                // a function of the inputs alone and a fit, its BIC and the report agree.
                self.solver.solve_cold_into(&self.problem, &mut self.shapes[shot])?;
            } else {
                self.solver.solve_into(&self.problem, &mut self.shapes[shot])?;
            }
            self.solves += 1;
            if weight > 0.0 {
                let warm = self.elastica[shot].take();
                let options = crate::elastica::ElasticaOptions::default();
                // A warm start that fails is retried cold; a shot that fails both is predicted
                // by its small-slope shape (and counted) rather than failing the prediction.
                let solved = crate::elastica::solve_elastica(&self.problem, &options, warm.as_ref()).or_else(|e| {
                    if warm.is_some() {
                        crate::elastica::solve_elastica(&self.problem, &options, None)
                    } else {
                        Err(e)
                    }
                });
                match solved {
                    Ok(e) => self.elastica[shot] = Some(e),
                    Err(e) => {
                        tracing::debug!(
                            "shot {} at {:?} V: elastica failed ({e}): small-slope",
                            shot + 1,
                            self.volts[shot]
                        );
                        self.fallbacks += 1;
                    }
                }
            }
            let small = &self.shapes[shot];
            let exact = self.elastica[shot].as_ref().filter(|_| weight > 0.0);
            let profile = |x: f64| {
                let ys = small.height(s_at_x(small, x));
                match exact {
                    Some(e) => (1.0 - weight) * ys + weight * elastica_height_at_x(e, x),
                    None => ys,
                }
            };
            for i in data.points[shot].clone() {
                out[i] = effects.measure(data.x[i], &profile);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::synth::{synthesize, SynthOptions};
    use crate::effects::AppliedEffect;

    /// With adhesion the prediction does not depend on what the predictor solved before (its
    /// warm starts): the same parameters give the same heights, bit for bit.
    #[test]
    fn adhesion_predictions_do_not_depend_on_the_warm_start() {
        let robot = Robot::default_robot();
        let options = SynthOptions { shots: 12, points: 40, ..SynthOptions::default() };
        let (train, _) = synthesize(&robot, &EffectStack::default(), &options).unwrap();
        let data = Dataset::new(&train, robot.actuator_count()).unwrap();
        let stack = |spec: &str| EffectStack::new(vec![AppliedEffect::parse(spec).unwrap()]);
        let sticky = stack("adhesion:energy_j_per_m2=0.1");
        let (mut fresh, mut fresh_y) = (Predictor::new(&robot).unwrap(), Vec::new());
        fresh.predict(&data, &sticky, &mut fresh_y).unwrap();
        let (mut used, mut y) = (Predictor::new(&robot).unwrap(), Vec::new());
        for other in ["adhesion:energy_j_per_m2=0.3", "precurvature:kappa0_per_m=-0.5", "adhesion:energy_j_per_m2=0.01"]
        {
            used.predict(&data, &stack(other), &mut y).unwrap();
        }
        used.predict(&data, &sticky, &mut y).unwrap();
        assert_eq!(y, fresh_y);
    }
}
