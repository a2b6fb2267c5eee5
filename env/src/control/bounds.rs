//! Box bounds on the command voltages, and the unit cube the optimisers work in.

use crate::error::{Error, Result};
use crate::robot::Robot;

/// Lower and upper bounds per actuator (V), inside the robot's command limits.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Bounds {
    /// The robot's whole command range for every actuator.
    pub fn of_robot(robot: &Robot) -> Bounds {
        let n = robot.actuator_count();
        Bounds { lower: vec![robot.limits.min; n], upper: vec![robot.limits.max; n] }
    }

    /// Bounds `lower[k] ≤ V_k ≤ upper[k]` for `robot`: one pair per actuator, finite, ordered
    /// and inside the command limits (errors name the actuator). Equal bounds fix a voltage.
    pub fn new(robot: &Robot, lower: &[f64], upper: &[f64]) -> Result<Bounds> {
        let n = robot.actuator_count();
        for (what, v) in [("lower", lower), ("upper", upper)] {
            if v.len() != n {
                return Err(Error::invalid(
                    format!("{what} voltage bounds"),
                    format!("expected {n} values (one per actuator), got {}", v.len()),
                ));
            }
        }
        let bounds = Bounds::from_ranges(lower, upper)?;
        let limits = robot.limits;
        for k in 0..n {
            let (lo, hi) = (lower[k], upper[k]);
            if lo < limits.min || hi > limits.max {
                let what = format!("voltage bounds of V{}", k + 1);
                return Err(Error::invalid(
                    what,
                    format!("[{lo}, {hi}] V leaves the command limits [{}, {}] V", limits.min, limits.max),
                ));
            }
        }
        Ok(bounds)
    }

    /// Bounds on any variables: `lower` and `upper` of one length (≥ 1), finite and ordered.
    pub fn from_ranges(lower: &[f64], upper: &[f64]) -> Result<Bounds> {
        if lower.len() != upper.len() || lower.is_empty() {
            return Err(Error::invalid(
                "bounds",
                format!("need as many lower ({}) as upper ({}) values, at least one", lower.len(), upper.len()),
            ));
        }
        for (k, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
            let what = format!("voltage bounds of V{}", k + 1);
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(Error::invalid(what, format!("[{lo}, {hi}] V must be finite")));
            }
            if lo > hi {
                return Err(Error::invalid(what, format!("lower {lo} V is above upper {hi} V")));
            }
        }
        Ok(Bounds { lower: lower.to_vec(), upper: upper.to_vec() })
    }

    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// The lower bounds (V).
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// The upper bounds (V).
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Width of variable `k`'s range (V; 0 for a fixed one).
    pub fn width(&self, k: usize) -> f64 {
        self.upper[k] - self.lower[k]
    }

    /// Clamps `v` into the box.
    pub fn project(&self, v: &mut [f64]) {
        for (k, x) in v.iter_mut().enumerate() {
            *x = x.clamp(self.lower[k], self.upper[k]);
        }
    }

    /// The point of the unit cube `z ∈ [0, 1]ⁿ` in volts: `lower + z·(upper − lower)`.
    pub fn from_unit(&self, z: &[f64], v: &mut [f64]) {
        for k in 0..self.dim() {
            v[k] = self.lower[k] + z[k].clamp(0.0, 1.0) * self.width(k);
        }
    }

    /// The inverse of [`Bounds::from_unit`] (a fixed variable maps to 0.5).
    pub fn to_unit(&self, v: &[f64], z: &mut [f64]) {
        for k in 0..self.dim() {
            let w = self.width(k);
            z[k] = if w > 0.0 { ((v[k] - self.lower[k]) / w).clamp(0.0, 1.0) } else { 0.5 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_bounds_name_the_actuator() {
        let robot = Robot::default_robot();
        let lo = [-1500.0; 5];
        let hi = [500.0; 5];
        assert!(Bounds::new(&robot, &lo, &hi).is_ok());
        let e = Bounds::new(&robot, &lo[..4], &hi).unwrap_err().to_string();
        assert!(e.contains("lower") && e.contains("got 4"), "{e}");
        let mut bad = hi;
        bad[2] = -1600.0;
        let e = Bounds::new(&robot, &lo, &bad).unwrap_err().to_string();
        assert!(e.contains("V3") && e.contains("above upper"), "{e}");
        bad[2] = 600.0;
        let e = Bounds::new(&robot, &lo, &bad).unwrap_err().to_string();
        assert!(e.contains("V3") && e.contains("command limits"), "{e}");
        bad[2] = f64::NAN;
        assert!(Bounds::new(&robot, &lo, &bad).unwrap_err().to_string().contains("finite"));
    }

    #[test]
    fn unit_cube_round_trip_and_projection() {
        let robot = Robot::default_robot();
        let b = Bounds::new(&robot, &[-1500.0, 0.0, -1500.0, 0.0, 100.0], &[500.0, 500.0, 0.0, 500.0, 100.0]).unwrap();
        let v = [-700.0, 250.0, -300.0, 0.0, 100.0];
        let mut z = [0.0; 5];
        b.to_unit(&v, &mut z);
        assert_eq!(z[4], 0.5);
        let mut back = [0.0; 5];
        b.from_unit(&z, &mut back);
        for (a, c) in v.iter().zip(&back) {
            assert!((a - c).abs() < 1e-9);
        }
        let mut out = [-2000.0, 900.0, 10.0, -1.0, 0.0];
        b.project(&mut out);
        assert_eq!(out, [-1500.0, 500.0, 0.0, 0.0, 100.0]);
    }
}
