//! Obstacles along the beam: the ground below and an optional roof above, as functions of
//! arc length `s`.
//!
//! An obstacle is a C¹ piecewise-cubic (Hermite) curve. C¹ because a smooth beam that rests
//! on a smooth surface is tangent to it, which is what lets the solver place a contact
//! *between* mesh nodes exactly. A corner (a roof step) is represented by a short smooth
//! transition of chosen width. Callers that know the obstacle in world coordinates `x`
//! (the simulator) map it onto `s` with the robot's current horizontal layout.
//!
//! The ground may also hold the beam with an adhesion energy per unit length of contact
//! ([`ObstacleProfile::with_adhesion`]); the solver then peels lift-off edges against it.

use crate::error::{finite, Error, Result};

/// A C¹ piecewise-cubic height profile over arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleProfile {
    knots: Vec<f64>,
    values: Vec<f64>,
    slopes: Vec<f64>,
    /// Adhesion energy per unit length of beam in contact (J/m = N): w·b.
    adhesion: f64,
}

impl ObstacleProfile {
    /// A constant height (a flat floor at `height` metres).
    pub fn flat(height: f64) -> Result<Self> {
        finite("obstacle height", height)?;
        Ok(Self { knots: vec![], values: vec![height], slopes: vec![0.0], adhesion: 0.0 })
    }

    /// A profile through `(knots[i], values[i])` with the given slopes at the knots.
    /// Outside the knot range the profile continues along the end tangents.
    pub fn from_hermite(knots: Vec<f64>, values: Vec<f64>, slopes: Vec<f64>) -> Result<Self> {
        if knots.is_empty() || knots.len() != values.len() || knots.len() != slopes.len() {
            return Err(Error::invalid(
                "obstacle profile",
                format!(
                    "needs equally many knots, values and slopes (got {}, {}, {})",
                    knots.len(),
                    values.len(),
                    slopes.len()
                ),
            ));
        }
        for (i, ((s, v), d)) in knots.iter().zip(&values).zip(&slopes).enumerate() {
            finite(format_args!("obstacle knot {i} position"), *s)?;
            finite(format_args!("obstacle knot {i} height"), *v)?;
            finite(format_args!("obstacle knot {i} slope"), *d)?;
            if i > 0 && *s <= knots[i - 1] {
                return Err(Error::invalid(
                    "obstacle profile",
                    format!("knot positions must increase (knot {i}: {s} after {})", knots[i - 1]),
                ));
            }
        }
        Ok(Self { knots, values, slopes, adhesion: 0.0 })
    }

    /// A smooth profile through sampled heights, with slopes from a shape-preserving
    /// (monotone cubic, Fritsch–Carlson) rule so that it does not overshoot between samples.
    pub fn from_samples(knots: Vec<f64>, values: Vec<f64>) -> Result<Self> {
        let n = knots.len();
        if n < 2 || values.len() != n {
            return Err(Error::invalid(
                "obstacle samples",
                format!("need at least two (position, height) pairs of equal count (got {n} and {})", values.len()),
            ));
        }
        let mut slopes = vec![0.0; n];
        let secant: Vec<f64> = (0..n - 1).map(|i| (values[i + 1] - values[i]) / (knots[i + 1] - knots[i])).collect();
        slopes[0] = secant[0];
        slopes[n - 1] = secant[n - 2];
        for i in 1..n - 1 {
            let (a, b) = (secant[i - 1], secant[i]);
            slopes[i] = if a * b <= 0.0 {
                0.0
            } else {
                // Weighted harmonic mean: monotone and C¹.
                let (h0, h1) = (knots[i] - knots[i - 1], knots[i + 1] - knots[i]);
                let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
                (w1 + w2) / (w1 / a + w2 / b)
            };
        }
        Self::from_hermite(knots, values, slopes)
    }

    /// The same profile holding the beam with adhesion energy `energy_per_length` (J/m: the
    /// adhesion energy per area w times the strip width b). Peeling the beam off at a
    /// lift-off edge then takes a couple `√(2 w b EI)` there. Only the ground's adhesion is
    /// used (a roof carries no flat zones). Errors on a negative or non-finite value.
    pub fn with_adhesion(mut self, energy_per_length: f64) -> Result<Self> {
        finite("obstacle adhesion energy", energy_per_length)?;
        if energy_per_length < 0.0 {
            return Err(Error::invalid(
                "obstacle adhesion energy",
                format!("{energy_per_length} J/m must not be negative"),
            ));
        }
        self.adhesion = energy_per_length;
        Ok(self)
    }

    /// Adhesion energy per unit length of contact (J/m); 0 for a non-sticky surface.
    pub fn adhesion(&self) -> f64 {
        self.adhesion
    }

    /// Knot positions (where the cubic pieces join); empty for a flat profile.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// True for a constant profile.
    pub fn is_flat(&self) -> bool {
        self.knots.is_empty()
    }

    /// Height and slope at `s`.
    pub fn eval(&self, s: f64) -> (f64, f64) {
        let n = self.knots.len();
        if n == 0 {
            return (self.values[0], 0.0);
        }
        if s <= self.knots[0] {
            return (self.values[0] + self.slopes[0] * (s - self.knots[0]), self.slopes[0]);
        }
        if s >= self.knots[n - 1] {
            return (self.values[n - 1] + self.slopes[n - 1] * (s - self.knots[n - 1]), self.slopes[n - 1]);
        }
        let i = self.knots.partition_point(|&k| k <= s) - 1;
        let (a, b) = (self.knots[i], self.knots[i + 1]);
        let h = b - a;
        let t = (s - a) / h;
        let (y0, y1, d0, d1) = (self.values[i], self.values[i + 1], self.slopes[i], self.slopes[i + 1]);
        let t2 = t * t;
        let t3 = t2 * t;
        let v = (1.0 - 3.0 * t2 + 2.0 * t3) * y0
            + h * (t - 2.0 * t2 + t3) * d0
            + (3.0 * t2 - 2.0 * t3) * y1
            + h * (t3 - t2) * d1;
        let dv = ((-6.0 * t + 6.0 * t2) * y0 + (6.0 * t - 6.0 * t2) * y1) / h
            + (1.0 - 4.0 * t + 3.0 * t2) * d0
            + (3.0 * t2 - 2.0 * t) * d1;
        (v, dv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_profile_reproduces_a_cubic() {
        let f = |s: f64| 0.01 + 0.2 * s - 0.5 * s * s + 2.0 * s * s * s;
        let df = |s: f64| 0.2 - s + 6.0 * s * s;
        let knots = vec![0.0, 0.1, 0.35, 0.5];
        let p = ObstacleProfile::from_hermite(
            knots.clone(),
            knots.iter().map(|&s| f(s)).collect(),
            knots.iter().map(|&s| df(s)).collect(),
        )
        .unwrap();
        for k in 0..=50 {
            let s = k as f64 * 0.01;
            let (v, d) = p.eval(s);
            assert!((v - f(s)).abs() < 1e-14 && (d - df(s)).abs() < 1e-12);
        }
    }

    #[test]
    fn sampled_profile_does_not_overshoot_a_step() {
        let p = ObstacleProfile::from_samples(vec![0.0, 0.1, 0.11, 0.3], vec![0.014, 0.014, 0.009, 0.009]).unwrap();
        for k in 0..=300 {
            let (v, _) = p.eval(k as f64 * 0.001);
            assert!((0.009 - 1e-15..=0.014 + 1e-15).contains(&v));
        }
    }

    #[test]
    fn bad_profiles_are_rejected() {
        assert!(ObstacleProfile::from_hermite(vec![0.0, 0.0], vec![0.0, 0.0], vec![0.0, 0.0]).is_err());
        assert!(ObstacleProfile::from_samples(vec![0.0, f64::NAN], vec![0.0, 0.0]).is_err());
        assert!(ObstacleProfile::flat(f64::INFINITY).is_err());
    }
}
