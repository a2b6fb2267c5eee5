//! The receding-horizon roof planner: the arch of the next cycle chosen by how far the robot
//! crawls over the next `H` cycles, not over the next one alone.
//!
//! The one-step planner takes the tallest arch whose cycle stays clear. That is the fastest
//! cycle, but not always the fastest way through a roof: a long stride can leave the body
//! where the roof ahead allows only short ones, when a shorter stride now would have placed
//! it better. The receding-horizon planner branches the simulator at the decision: for the
//! one-step arch and `horizon_branches − 1` lower arches of the family, it simulates the
//! first cycle and then the one-step plans of the `H − 1` cycles after it (each under the
//! roof as seen from where the branch's robot has got to), and takes the first arch of the
//! branch that crawls furthest while every one of its cycles stays clear. Only the first
//! arch is applied; the next decision plans again from where the robot really is.
//!
//! A gait cycle starts and ends with the robot lying flat at rest, so at a cycle boundary the
//! simulator's state is the robot's position alone: a branch is the roof shifted by the
//! branch's predicted displacement, on the planner's own simulator (whose shapes only serve
//! as warm starts). The one-step choice is kept unless a branch beats it by more than
//! [`PREFER_ONE_STEP_WITHIN_M`], so a horizon never trades a sure stride for round-off.

use super::{roof_shifted, Candidate, RoofPlanner, RoofPlannerOptions, TOUCH_GUARD_M};
use super::{MAX_HORIZON_BRANCHES, MAX_HORIZON_CYCLES};
use crate::error::{Error, Result};
use crate::sim::roof::Roof;

/// A branch must crawl this much further (m) over the horizon than the one-step choice's to
/// replace it.
pub(super) const PREFER_ONE_STEP_WITHIN_M: f64 = 1e-7;

/// Checks the horizon settings of `options`.
pub(super) fn validate(options: &RoofPlannerOptions) -> Result<()> {
    if !(1..=MAX_HORIZON_CYCLES).contains(&options.horizon_cycles) {
        return Err(Error::invalid(
            "roof planner horizon_cycles",
            format!("{} must be in 1..={MAX_HORIZON_CYCLES}", options.horizon_cycles),
        ));
    }
    if !(2..=MAX_HORIZON_BRANCHES).contains(&options.horizon_branches) {
        return Err(Error::invalid(
            "roof planner horizon_branches",
            format!("{} must be in 2..={MAX_HORIZON_BRANCHES}", options.horizon_branches),
        ));
    }
    Ok(())
}

/// The first-cycle arches a decision branches over: the one-step choice `theta` and
/// `branches − 1` lower ones, evenly spaced down towards lying flat (θ = −1).
fn first_arches(theta: f64, branches: usize) -> Vec<f64> {
    let step = (theta + 1.0) / branches as f64;
    if step <= 0.0 {
        return vec![theta];
    }
    (0..branches).map(|j| theta - j as f64 * step).collect()
}

impl RoofPlanner {
    /// The first cycle's arch of the branch that crawls furthest over the horizon, and that
    /// branch's predicted displacement (m).
    pub(super) fn plan_over_horizon(&mut self, roof: &Roof) -> Result<(Candidate, f64)> {
        let one_step = self.plan_one_cycle(roof)?;
        let tail_cycles = self.options.horizon_cycles - 1;
        let warm_theta = self.theta;
        let mut best: Option<(f64, Candidate)> = None;
        for theta in first_arches(one_step.theta, self.options.horizon_branches) {
            let first = if theta == one_step.theta { one_step.clone() } else { self.evaluate(theta, roof, false)? };
            if first.delta > -TOUCH_GUARD_M {
                continue;
            }
            self.theta = first.theta;
            let Some(tail) = self.clear_tail(roof, first.displacement, tail_cycles)? else { continue };
            let total = first.displacement + tail;
            let better = match &best {
                None => true,
                Some((best_total, _)) => total > best_total + PREFER_ONE_STEP_WITHIN_M,
            };
            if better {
                best = Some((total, first));
            }
        }
        self.theta = warm_theta;
        // No branch stays clear over the whole horizon: the one-step choice is still the
        // safest arch of the next cycle.
        Ok(best.map(|(total, c)| (c, total)).unwrap_or_else(|| {
            let d = one_step.displacement;
            (one_step, d)
        }))
    }

    /// The displacement (m) of `cycles` one-step plans after the robot has crawled `start`
    /// (m) under `roof` (seen from where it was), or `None` if one of them cannot stay clear.
    fn clear_tail(&mut self, roof: &Roof, start: f64, cycles: usize) -> Result<Option<f64>> {
        let mut x = start;
        for _ in 0..cycles {
            let c = self.plan_one_cycle(&roof_shifted(roof, -x)?)?;
            if c.delta > -TOUCH_GUARD_M {
                return Ok(None);
            }
            self.theta = c.theta;
            x += c.displacement;
        }
        Ok(Some(x - start))
    }
}

#[cfg(test)]
mod tests {
    use super::first_arches;

    #[test]
    fn first_arches_start_at_the_one_step_choice_and_stay_above_flat() {
        let a = first_arches(0.5, 4);
        assert_eq!(a.len(), 4);
        assert_eq!(a[0], 0.5);
        assert!(a.windows(2).all(|w| w[1] < w[0]));
        assert!((a[3] - (0.5 - 3.0 * 1.5 / 4.0)).abs() < 1e-12);
        // Lying flat already: nothing lower to branch to.
        assert_eq!(first_arches(-1.0, 4), vec![-1.0]);
    }
}
