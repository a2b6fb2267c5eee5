//! The shape a plant shows: one interface for the model's exact shape and a camera's measured
//! points, so observations, clearances and pictures are computed by the same code from either.
//!
//! Coordinates are the body frame of the crawl simulator: arc length `s` from the back end
//! (0 … length), `x` along the floor from the back end, `y` the underside's height above the
//! floor (m).

use crate::beam::Shape;
use crate::error::{Error, Result};

/// A robot's shape, exact or measured.
pub trait Profile {
    /// The strip's arc length (m).
    fn length(&self) -> f64;

    /// `(x, y)` of the underside at arc length `s` (clamped to 0 … length).
    fn point(&self, s: f64) -> (f64, f64);

    /// The underside's height at arc length `s` (m).
    fn height(&self, s: f64) -> f64 {
        self.point(s).1
    }

    /// The highest point: `(height m, arc length m)`.
    fn peak(&self) -> (f64, f64);

    /// How far the front end lies ahead of the back end along the floor (m).
    fn span(&self) -> f64 {
        self.point(self.length()).0
    }

    /// The steepest slope magnitude along the strip (rad).
    fn max_slope(&self) -> f64;

    /// `n ≥ 2` evenly spaced `(x, y)` points along the arc length, shifted by `back_x` in x.
    fn polyline(&self, back_x: f64, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(2);
        let l = self.length();
        (0..n)
            .map(|k| {
                let (x, y) = self.point(l * k as f64 / (n - 1) as f64);
                (back_x + x, y)
            })
            .collect()
    }
}

impl Profile for Shape {
    fn length(&self) -> f64 {
        Shape::length(self)
    }

    fn point(&self, s: f64) -> (f64, f64) {
        let s = s.clamp(0.0, Shape::length(self));
        (self.x_of(s), Shape::height(self, s))
    }

    fn height(&self, s: f64) -> f64 {
        Shape::height(self, s.clamp(0.0, Shape::length(self)))
    }

    fn peak(&self) -> (f64, f64) {
        Shape::peak(self)
    }

    fn span(&self) -> f64 {
        Shape::span(self)
    }

    fn max_slope(&self) -> f64 {
        Shape::max_slope(self)
    }
}

/// A profile from measured points: the underside as a polyline from the back end to the
/// front end (body frame, m), parametrised by its own arc length and scaled to the strip's
/// known length (a camera sees the points, not the arc length).
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredProfile {
    points: Vec<(f64, f64)>,
    /// Cumulative arc length of the polyline at each point, scaled so the last is `length`.
    s: Vec<f64>,
    length: f64,
}

impl MeasuredProfile {
    /// The profile of `points` (at least two, finite, back end first) for a strip of arc
    /// length `length` (m).
    pub fn new(points: Vec<(f64, f64)>, length: f64) -> Result<MeasuredProfile> {
        if points.len() < 2 {
            return Err(Error::invalid("measured profile", format!("has {} points, at least 2 needed", points.len())));
        }
        if let Some(i) = points.iter().position(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return Err(Error::invalid(format!("measured profile point {i}"), "is not finite"));
        }
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::invalid("measured profile length", format!("{length} m must be positive")));
        }
        let mut s = Vec::with_capacity(points.len());
        let mut acc = 0.0;
        s.push(0.0);
        for w in points.windows(2) {
            acc += (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            s.push(acc);
        }
        if acc <= 0.0 {
            return Err(Error::invalid("measured profile", "all points coincide"));
        }
        s.iter_mut().for_each(|v| *v *= length / acc);
        Ok(MeasuredProfile { points, s, length })
    }

    /// The measured points (body frame, m).
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }
}

impl Profile for MeasuredProfile {
    fn length(&self) -> f64 {
        self.length
    }

    fn point(&self, s: f64) -> (f64, f64) {
        let s = s.clamp(0.0, self.length);
        let i = self.s.partition_point(|&v| v <= s).clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let h = self.s[i] - self.s[i - 1];
        let t = if h > 0.0 { (s - self.s[i - 1]) / h } else { 0.0 };
        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
    }

    fn peak(&self) -> (f64, f64) {
        let (i, p) = self
            .points
            .iter()
            .enumerate()
            .fold((0, self.points[0]), |b, (i, p)| if p.1 > b.1 .1 { (i, *p) } else { b });
        (p.1, self.s[i])
    }

    fn max_slope(&self) -> f64 {
        self.points.windows(2).map(|w| (w[1].1 - w[0].1).atan2(w[1].0 - w[0].0).abs()).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_measured_profile_interpolates_by_arc_length() {
        // A tent: up 0.3 over 0.4, down again; arc length 1.0 scaled to a strip of 0.5 m.
        let p = MeasuredProfile::new(vec![(0.0, 0.0), (0.4, 0.3), (0.8, 0.0)], 0.5).unwrap();
        assert_eq!(p.point(0.0), (0.0, 0.0));
        let (x, y) = p.point(0.25);
        assert!((x - 0.4).abs() < 1e-12 && (y - 0.3).abs() < 1e-12);
        let (x, y) = p.point(0.125);
        assert!((x - 0.2).abs() < 1e-12 && (y - 0.15).abs() < 1e-12);
        assert_eq!(p.peak(), (0.3, 0.25));
        assert!((p.span() - 0.8).abs() < 1e-12);
        assert!((p.max_slope() - 0.3f64.atan2(0.4)).abs() < 1e-12);
        assert_eq!(p.point(9.0), (0.8, 0.0));
    }

    #[test]
    fn bad_measured_profiles_are_named() {
        assert!(MeasuredProfile::new(vec![(0.0, 0.0)], 0.5).unwrap_err().to_string().contains("1 points"));
        let e = MeasuredProfile::new(vec![(0.0, 0.0), (f64::NAN, 0.0)], 0.5).unwrap_err().to_string();
        assert!(e.contains("point 1"), "{e}");
        assert!(MeasuredProfile::new(vec![(0.0, 0.0), (0.0, 0.0)], 0.5).is_err());
        assert!(MeasuredProfile::new(vec![(0.0, 0.0), (1.0, 0.0)], -1.0).is_err());
    }

    #[test]
    fn the_exact_shape_is_a_profile() {
        let robot = crate::robot::Robot::default_robot();
        let shape = robot.solve_shape(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
        let p: &dyn Profile = &shape;
        assert_eq!(p.peak(), shape.peak());
        let (x, y) = p.point(0.2);
        assert_eq!((x, y), (shape.x_of(0.2), shape.height(0.2)));
        // Sampling the exact shape densely and measuring it gives the same profile back.
        let measured = MeasuredProfile::new(p.polyline(0.0, 401), shape.length()).unwrap();
        for s in [0.05, 0.2, 0.31, 0.45] {
            assert!((measured.height(s) - shape.height(s)).abs() < 2e-5, "s = {s}");
        }
    }
}
