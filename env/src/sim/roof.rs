//! Roofs: overhead barriers the robot crawls under, as named piecewise-linear height profiles
//! over world x (m, increasing in the crawl direction; heights y in m above the floor).
//!
//! A roof covers `[x_first, x_last]`; outside that extent there is no roof (height `+∞`).
//! Two consecutive vertices may share x, which makes a vertical step; at the step the roof is
//! taken at the lower of its two heights, so every query is conservative.
//!
//! The roof file format lives in [`mod@file`], the design paper's roof loss in [`loss`], queries
//! along a sweep in x in [`cursor`].

pub mod cursor;
pub mod file;
pub mod loss;

pub use cursor::RoofCursor;
pub use file::{OpenSpec, PiecewiseSpec, RoofFile, RoofSpec, SinusoidalSpec, SlantedSpec, StepSpec};
pub use loss::{Clearance, RoofLoss};

use crate::error::{finite, Error, Result};
use std::f64::consts::{FRAC_PI_2, TAU};

/// The height (m) [`Roof::sample_safety`] writes where there is no roof, so that observations
/// stay finite. It is above every admissible roof (heights are below 1 m).
pub const NO_ROOF_HEIGHT_M: f64 = 1.0;

/// Roof heights must lie strictly between 0 and this (m); anything else is a unit mistake.
pub const MAX_ROOF_HEIGHT_M: f64 = 1.0;

/// Roof x coordinates and lengths must lie strictly within `±` this (m).
pub const MAX_ABS_X_M: f64 = 100.0;

/// Vertices per wavelength of [`Roof::sinusoidal`] (the brief asks for at least 16).
pub const SINE_SEGMENTS_PER_WAVELENGTH: usize = 32;

/// Upper bound on the vertices of one roof, so a tiny wavelength cannot exhaust memory.
pub const MAX_ROOF_VERTICES: usize = 100_000;

/// A named piecewise-linear roof profile, or no roof at all ([`Roof::open`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Roof {
    name: String,
    /// Sorted by x; empty for an open roof. At most two vertices share an x.
    vertices: Vec<(f64, f64)>,
}

/// Checks that `value` is a plausible world x or length (m), naming `what`.
pub(crate) fn check_length(what: impl std::fmt::Display, value: f64) -> Result<f64> {
    let value = finite(&what, value)?;
    if value.abs() >= MAX_ABS_X_M {
        return Err(Error::invalid(
            what,
            format!("{value} is outside the plausible range (-{MAX_ABS_X_M}, {MAX_ABS_X_M}) m (is it in metres?)"),
        ));
    }
    Ok(value)
}

/// Checks that `value` is a plausible roof height (m), naming `what`.
pub(crate) fn check_height(what: impl std::fmt::Display, value: f64) -> Result<f64> {
    let value = finite(&what, value)?;
    if value <= 0.0 || value >= MAX_ROOF_HEIGHT_M {
        return Err(Error::invalid(
            what,
            format!(
                "{value} is outside the plausible range (0, {MAX_ROOF_HEIGHT_M}) m (is it in metres? 1.4 cm = 0.014)"
            ),
        ));
    }
    Ok(value)
}

/// Validates a vertex list; `label(i)` names vertex `i` in messages (an index, a CSV line, …).
pub(crate) fn check_vertices(vertices: &[(f64, f64)], label: &dyn Fn(usize) -> String) -> Result<()> {
    if vertices.len() < 2 {
        return Err(Error::invalid(
            "roof vertices",
            format!("at least 2 are needed, got {} (use the open roof for no roof)", vertices.len()),
        ));
    }
    if vertices.len() > MAX_ROOF_VERTICES {
        return Err(Error::invalid(
            "roof vertices",
            format!("{} is more than the limit of {MAX_ROOF_VERTICES}", vertices.len()),
        ));
    }
    for (i, &(x, y)) in vertices.iter().enumerate() {
        check_length(format!("{} x", label(i)), x)?;
        check_height(format!("{} height", label(i)), y)?;
        if i >= 1 && x < vertices[i - 1].0 {
            return Err(Error::invalid(
                label(i),
                format!(
                    "x = {x} is less than the previous vertex's x = {}; vertices must be sorted by x",
                    vertices[i - 1].0
                ),
            ));
        }
        if i >= 2 && x == vertices[i - 1].0 && x == vertices[i - 2].0 {
            return Err(Error::invalid(
                label(i),
                format!("three vertices share x = {x}; a vertical step has exactly two"),
            ));
        }
    }
    let (first, last) = (vertices[0].0, vertices[vertices.len() - 1].0);
    if last <= first {
        return Err(Error::invalid("roof vertices", format!("the roof has zero length (all vertices at x = {first})")));
    }
    Ok(())
}

/// Linear interpolation on the segment `a`–`b` (with `a.0 < b.0`).
fn lerp(a: (f64, f64), b: (f64, f64), x: f64) -> f64 {
    if b.0 <= a.0 {
        return a.1.min(b.1);
    }
    a.1 + (b.1 - a.1) * ((x - a.0) / (b.0 - a.0))
}

impl Roof {
    /// A roof through `vertices` `(x_i, y_i)` (m), sorted by x. Needs at least two vertices,
    /// finite values, x non-decreasing with at most two vertices at one x (a vertical step),
    /// heights in (0, 1) m, x in (−100, 100) m, and a non-zero length. Errors name the vertex.
    pub fn new(name: impl Into<String>, vertices: Vec<(f64, f64)>) -> Result<Roof> {
        let name = name.into();
        check_vertices(&vertices, &|i| format!("roof '{name}' vertex {i}"))?;
        Ok(Roof { name, vertices })
    }

    /// Builds without validation; for callers that construct admissible vertices themselves.
    pub(crate) fn from_trusted(name: impl Into<String>, vertices: Vec<(f64, f64)>) -> Roof {
        Roof { name: name.into(), vertices }
    }

    /// No roof at all: [`Roof::height_at`] is `+∞` everywhere and [`Roof::extent`] is `None`.
    /// Nothing can be wrong with it, so unlike the other constructors it is infallible.
    pub fn open() -> Roof {
        Roof { name: "open".into(), vertices: Vec::new() }
    }

    /// The design paper's step roof: height `high` on `[x_start, x_step]`, `low` on
    /// `[x_step, x_end]` (m), with a vertical step at `x_step` (where the lower height counts).
    /// Needs `x_start < x_step < x_end`. Nothing forces `high > low`: a step up is a roof
    /// with `high < low`.
    pub fn step(x_start: f64, x_step: f64, x_end: f64, high: f64, low: f64) -> Result<Roof> {
        let xs = check_length("x_start_m", x_start)?;
        let xm = check_length("x_step_m", x_step)?;
        let xe = check_length("x_end_m", x_end)?;
        let h = check_height("high_m", high)?;
        let l = check_height("low_m", low)?;
        if !(xs < xm && xm < xe) {
            return Err(Error::invalid(
                "step roof",
                format!("needs x_start_m < x_step_m < x_end_m, got {xs}, {xm}, {xe}"),
            ));
        }
        Roof::new("step", vec![(xs, h), (xm, h), (xm, l), (xe, l)])
    }

    /// A straight roof from `(x_start, y_start)` to `(x_end, y_end)` (m), `x_start < x_end`.
    pub fn slanted(x_start: f64, y_start: f64, x_end: f64, y_end: f64) -> Result<Roof> {
        let xs = check_length("x_start_m", x_start)?;
        let ys = check_height("y_start_m", y_start)?;
        let xe = check_length("x_end_m", x_end)?;
        let ye = check_height("y_end_m", y_end)?;
        if xs >= xe {
            return Err(Error::invalid("slanted roof", format!("needs x_start_m < x_end_m, got {xs}, {xe}")));
        }
        Roof::new("slanted", vec![(xs, ys), (xe, ye)])
    }

    /// A wavy roof `y = mean + amplitude·sin(2π (x − x_start)/wavelength + phase)` on
    /// `[x_start, x_end]` (m, rad), sampled with [`SINE_SEGMENTS_PER_WAVELENGTH`] segments per
    /// wavelength on a phase grid that contains every crest and trough, so the roof's lowest
    /// and highest heights are exact; between vertices the chords deviate from the sine by at
    /// most `amplitude·(1 − cos(π/32)) ≈ 0.5 %` of the amplitude. Needs `0 ≤ amplitude < mean`,
    /// `mean + amplitude < 1 m` and `wavelength > 0`.
    pub fn sinusoidal(
        x_start: f64,
        x_end: f64,
        mean: f64,
        amplitude: f64,
        wavelength: f64,
        phase_rad: f64,
    ) -> Result<Roof> {
        let xs = check_length("x_start_m", x_start)?;
        let xe = check_length("x_end_m", x_end)?;
        let mean = check_height("mean_m", mean)?;
        let amp = finite("amplitude_m", amplitude)?;
        let wl = check_length("wavelength_m", wavelength)?;
        let phase = finite("phase_rad", phase_rad)?;
        if xs >= xe {
            return Err(Error::invalid("sinusoidal roof", format!("needs x_start_m < x_end_m, got {xs}, {xe}")));
        }
        if amp < 0.0 {
            return Err(Error::invalid("amplitude_m", format!("{amp} must not be negative")));
        }
        if amp >= mean {
            return Err(Error::invalid(
                "amplitude_m",
                format!("{amp} must be less than mean_m = {mean}, or the roof would reach the floor"),
            ));
        }
        check_height("mean_m + amplitude_m (the highest crest)", mean + amp)?;
        if wl <= 0.0 {
            return Err(Error::invalid("wavelength_m", format!("{wl} must be positive")));
        }
        let segments = (SINE_SEGMENTS_PER_WAVELENGTH as f64) * (xe - xs) / wl;
        if segments + 2.0 > MAX_ROOF_VERTICES as f64 {
            return Err(Error::invalid(
                "wavelength_m",
                format!("{wl} is too short for a roof {} m long: it would need {segments:.0} vertices", xe - xs),
            ));
        }
        let vertices = sine_vertices(xs, xe, mean, amp, wl, phase);
        Roof::new("sinusoidal", vertices)
    }

    /// The same roof under another name.
    pub fn with_name(mut self, name: impl Into<String>) -> Roof {
        self.name = name.into();
        self
    }

    /// The roof's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The vertices `(x, y)` (m), sorted by x; empty for an open roof.
    pub fn vertices(&self) -> &[(f64, f64)] {
        &self.vertices
    }

    /// `true` for the open roof (no roof anywhere).
    pub fn is_open(&self) -> bool {
        self.vertices.is_empty()
    }

    /// `[x_first, x_last]` (m), or `None` for an open roof.
    pub fn extent(&self) -> Option<(f64, f64)> {
        match (self.vertices.first(), self.vertices.last()) {
            (Some(a), Some(b)) => Some((a.0, b.0)),
            _ => None,
        }
    }

    /// Roof height (m) at world `x`: `+∞` outside the extent, the lower of the two heights at
    /// a vertical step, linear in between vertices. NaN in, NaN out.
    pub fn height_at(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        let v = &self.vertices;
        // First vertex strictly right of x.
        let idx = v.partition_point(|p| p.0 <= x);
        if idx == 0 {
            return f64::INFINITY; // left of the roof (or open roof)
        }
        let left = v[idx - 1];
        if left.0 == x {
            // On a vertex, maybe the right-hand vertex of a step.
            if idx >= 2 && v[idx - 2].0 == x {
                return left.1.min(v[idx - 2].1);
            }
            return left.1;
        }
        if idx == v.len() {
            return f64::INFINITY; // right of the roof
        }
        lerp(left, v[idx], x)
    }

    /// Exact minimum of the roof height over `[x0, x1]` (m; the ends may come in either
    /// order): the lower of the heights at the two ends and at every vertex in between.
    /// `+∞` if the interval misses the roof; NaN if an end is NaN.
    pub fn min_height_over(&self, x0: f64, x1: f64) -> f64 {
        if x0.is_nan() || x1.is_nan() {
            return f64::NAN;
        }
        let (lo, hi) = if x0 <= x1 { (x0, x1) } else { (x1, x0) };
        let v = &self.vertices;
        let first = v.partition_point(|p| p.0 < lo);
        let end = v.partition_point(|p| p.0 <= hi);
        let inner = v[first..end.max(first)].iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        inner.min(self.height_at(lo)).min(self.height_at(hi))
    }

    /// The roof moved up by `dy` (m; negative lowers it). The result is not re-validated, so
    /// it may dip to or below the floor; it is meant for derived lines such as the safety line.
    pub fn shifted(&self, dy: f64) -> Roof {
        Roof { name: self.name.clone(), vertices: self.vertices.iter().map(|&(x, y)| (x, y + dy)).collect() }
    }

    /// The safety line: the roof lowered by `margin` (m; the design paper uses 1 mm).
    pub fn safety_line(&self, margin: f64) -> Roof {
        self.shifted(-margin)
    }

    /// Writes the safety-line height `height_at(x) − margin` (m) at `x = x0 + k·dx`,
    /// `k = 0..n`, into `out[..n]`. Where there is no roof it writes [`NO_ROOF_HEIGHT_M`]
    /// (1 m, above any admissible roof) so observations stay finite. Errors if `out` is
    /// shorter than `n` or an argument is not finite.
    pub fn sample_safety(&self, x0: f64, dx: f64, n: usize, margin: f64, out: &mut [f32]) -> Result<()> {
        finite("sample_safety x0", x0)?;
        finite("sample_safety dx", dx)?;
        finite("sample_safety margin", margin)?;
        if out.len() < n {
            return Err(Error::invalid("sample_safety out", format!("has {} slots but n = {n}", out.len())));
        }
        for (k, slot) in out[..n].iter_mut().enumerate() {
            let h = self.height_at(x0 + k as f64 * dx);
            *slot = if h.is_finite() { (h - margin) as f32 } else { NO_ROOF_HEIGHT_M as f32 };
        }
        Ok(())
    }

    /// Like [`Roof::sample_safety`], but each sample is the **lowest** safety-line height over
    /// its cell `[x_k − dx/2, x_k + dx/2]` (clipped to `[x0, x0 + (n−1)·dx]`), so a notch
    /// narrower than the spacing still shows: what an observation of the roof should report.
    pub fn sample_safety_cells(&self, x0: f64, dx: f64, n: usize, margin: f64, out: &mut [f32]) -> Result<()> {
        finite("sample_safety_cells x0", x0)?;
        finite("sample_safety_cells dx", dx)?;
        finite("sample_safety_cells margin", margin)?;
        if out.len() < n {
            return Err(Error::invalid("sample_safety_cells out", format!("has {} slots but n = {n}", out.len())));
        }
        let last = x0 + n.saturating_sub(1) as f64 * dx;
        // The cells follow each other in x: one sweep over the vertices, no searches.
        let mut cursor = RoofCursor::new(self);
        for (k, slot) in out[..n].iter_mut().enumerate() {
            let x = x0 + k as f64 * dx;
            let (lo, hi) = ((x - 0.5 * dx).max(x0), (x + 0.5 * dx).min(last));
            let h = cursor.min_over(lo.min(hi), lo.max(hi));
            *slot = if h.is_finite() { (h - margin) as f32 } else { NO_ROOF_HEIGHT_M as f32 };
        }
        Ok(())
    }
}

/// Crests and troughs of a sinusoidal roof closer than this fraction of its wavelength to
/// its ends are the ends (no sliver of a stretch).
const CREST_MERGE: f64 = 1e-9;

/// Vertices of a sinusoid on `[xs, xe]` on a phase grid of step 2π/32 anchored at the
/// troughs (phase −π/2), plus the two ends. Arguments are already validated.
pub(crate) fn sine_vertices(xs: f64, xe: f64, mean: f64, amp: f64, wl: f64, phase: f64) -> Vec<(f64, f64)> {
    let phase = phase.rem_euclid(TAU);
    let dtheta = TAU / SINE_SEGMENTS_PER_WAVELENGTH as f64;
    let theta = |x: f64| phase + TAU * (x - xs) / wl;
    let y = |th: f64| mean + amp * th.sin();
    let k0 = ((theta(xs) + FRAC_PI_2) / dtheta).floor() as i64;
    let k1 = ((theta(xe) + FRAC_PI_2) / dtheta).ceil() as i64;
    let eps = CREST_MERGE * wl;
    let mut out = Vec::with_capacity((k1 - k0 + 3).max(2) as usize);
    out.push((xs, y(theta(xs))));
    for k in k0..=k1 {
        let th = -FRAC_PI_2 + k as f64 * dtheta;
        let x = xs + (th - phase) * wl / TAU;
        if x > xs + eps && x < xe - eps {
            out.push((x, y(th)));
        }
    }
    out.push((xe, y(theta(xe))));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn interpolation_steps_and_outside() {
        let r = Roof::step(0.55, 0.95, 1.6, 0.014, 0.009).unwrap();
        assert_eq!(r.extent(), Some((0.55, 1.6)));
        assert_eq!(r.height_at(0.5), f64::INFINITY);
        assert_eq!(r.height_at(1.7), f64::INFINITY);
        assert_eq!(r.height_at(0.55), 0.014);
        assert_eq!(r.height_at(0.7), 0.014);
        assert_eq!(r.height_at(0.95), 0.009, "the lower side of the step counts");
        assert_eq!(r.height_at(1.2), 0.009);
        assert_eq!(r.height_at(1.6), 0.009);
        assert!(r.height_at(f64::NAN).is_nan());
        let up = Roof::step(0.0, 0.5, 1.0, 0.009, 0.014).unwrap();
        assert_eq!(up.height_at(0.5), 0.009, "a step up also takes the lower side");
        let s = Roof::slanted(0.0, 0.02, 1.0, 0.01).unwrap();
        assert!(close(s.height_at(0.25), 0.0175));
        assert!(close(s.height_at(1.0), 0.01));
        let o = Roof::open();
        assert!(o.is_open() && o.extent().is_none());
        assert_eq!(o.height_at(0.3), f64::INFINITY);
        assert_eq!(o.min_height_over(-1.0, 1.0), f64::INFINITY);
    }

    #[test]
    fn step_at_the_start_of_a_roof() {
        let r = Roof::new("wall", vec![(0.0, 0.02), (0.0, 0.01), (1.0, 0.01)]).unwrap();
        assert_eq!(r.height_at(0.0), 0.01);
        assert_eq!(r.height_at(-1e-9), f64::INFINITY);
    }

    #[test]
    fn minimum_over_intervals() {
        let r = Roof::new("v", vec![(0.0, 0.02), (0.4, 0.01), (0.4, 0.012), (1.0, 0.018)]).unwrap();
        assert!(close(r.min_height_over(0.0, 0.2), 0.015));
        assert!(close(r.min_height_over(0.2, 0.0), 0.015), "ends in either order");
        assert_eq!(r.min_height_over(0.1, 0.9), 0.01);
        assert_eq!(r.min_height_over(0.4, 0.4), 0.01);
        assert!(close(r.min_height_over(0.5, 2.0), 0.013));
        assert_eq!(r.min_height_over(-2.0, -1.0), f64::INFINITY);
        assert_eq!(r.min_height_over(-2.0, 0.0), 0.02);
        assert!(r.min_height_over(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn sinusoid_has_exact_troughs_and_enough_segments() {
        let r = Roof::sinusoidal(0.55, 1.75, 0.014, 0.003, 0.4, 0.0).unwrap();
        let v = r.vertices();
        assert!(v.len() > 16 * 3, "{} segments", v.len() - 1);
        assert!(v.windows(2).all(|w| w[1].0 > w[0].0));
        let min = v.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let max = v.iter().map(|p| p.1).fold(0.0, f64::max);
        assert!((min - 0.011).abs() < 1e-15 && (max - 0.017).abs() < 1e-15, "{min} {max}");
        // The first trough is at 3/4 of a wavelength.
        assert!((r.height_at(0.55 + 0.3) - 0.011).abs() < 1e-15);
        for &(x, y) in v {
            let exact = 0.014 + 0.003 * (TAU * (x - 0.55) / 0.4).sin();
            assert!((y - exact).abs() < 1e-15);
        }
        // A huge phase is reduced, not amplified into rounding error.
        let big = Roof::sinusoidal(0.0, 1.0, 0.014, 0.003, 0.4, 1e6 * TAU).unwrap();
        assert!((big.height_at(0.0) - 0.014).abs() < 1e-9);
    }

    #[test]
    fn bad_vertices_and_parameters_are_named() {
        let err = |r: Result<Roof>| r.unwrap_err().to_string();
        assert!(err(Roof::new("a", vec![(0.0, 0.01)])).contains("at least 2"));
        let e = err(Roof::new("a", vec![(0.0, 0.01), (1.0, 0.01), (0.5, 0.01)]));
        assert!(e.contains("vertex 2") && e.contains("sorted"), "{e}");
        let e = err(Roof::new("a", vec![(0.0, 0.01), (1.0, 0.01), (1.0, 0.02), (1.0, 0.03)]));
        assert!(e.contains("vertex 3") && e.contains("three"), "{e}");
        let e = err(Roof::new("a", vec![(0.0, 0.01), (1.0, -0.01)]));
        assert!(e.contains("vertex 1 height"), "{e}");
        let e = err(Roof::new("a", vec![(0.0, 14.0), (1.0, 0.01)]));
        assert!(e.contains("vertex 0 height") && e.contains("metres"), "{e}");
        let e = err(Roof::new("a", vec![(f64::NAN, 0.01), (1.0, 0.01)]));
        assert!(e.contains("vertex 0 x") && e.contains("finite"), "{e}");
        assert!(err(Roof::new("a", vec![(1.0, 0.01), (1.0, 0.02)])).contains("zero length"));
        assert!(err(Roof::step(0.0, 1.0, 0.5, 0.014, 0.009)).contains("x_step_m"));
        assert!(err(Roof::step(0.0, 0.5, 1.0, 1.4, 0.9)).contains("high_m"));
        assert!(err(Roof::slanted(1.0, 0.01, 0.0, 0.01)).contains("x_start_m < x_end_m"));
        assert!(err(Roof::sinusoidal(0.0, 1.0, 0.01, 0.01, 0.4, 0.0)).contains("amplitude_m"));
        assert!(err(Roof::sinusoidal(0.0, 1.0, 0.01, -0.001, 0.4, 0.0)).contains("negative"));
        assert!(err(Roof::sinusoidal(0.0, 1.0, 0.01, 0.001, 0.0, 0.0)).contains("wavelength_m"));
        assert!(err(Roof::sinusoidal(0.0, 99.0, 0.01, 0.001, 1e-5, 0.0)).contains("too short"));
        assert!(err(Roof::sinusoidal(0.0, 1.0, 0.01, 0.001, 0.4, f64::INFINITY)).contains("phase_rad"));
    }

    #[test]
    fn every_scenario_roof_file_parses() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/roofs");
        let mut names = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let roof = Roof::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
                names.push(roof.name().to_string());
            }
        }
        names.sort();
        assert_eq!(names, ["custom example", "open", "paper step", "sinusoidal", "slanted"]);
        let paper = Roof::from_file(&dir.join("paper_step.toml")).unwrap();
        assert_eq!(paper.vertices(), Roof::step(0.55, 0.95, 1.6, 0.014, 0.009).unwrap().vertices());
        // The design note: arch 2 (1.232 cm) clears the high part, arch 3 (0.758 cm) the low.
        let safety = paper.safety_line(1e-3);
        assert!((safety.height_at(0.7) - 0.01232 - 0.00068).abs() < 1e-12);
        assert!((safety.height_at(1.2) - 0.00758 - 0.00042).abs() < 1e-12);
        let custom = Roof::from_file(&dir.join("custom_example.toml")).unwrap();
        assert_eq!(custom.height_at(0.85), 0.011);
        assert!(Roof::from_file(&dir.join("open.toml")).unwrap().is_open());
    }

    #[test]
    fn safety_line_and_sampling() {
        let r = Roof::step(0.55, 0.95, 1.6, 0.014, 0.009).unwrap();
        let s = r.safety_line(1e-3);
        assert!(close(s.height_at(0.6), 0.013) && close(s.height_at(1.0), 0.008));
        assert_eq!(r.shifted(0.001).name(), "step");
        let mut out = [0.0f32; 5];
        r.sample_safety(0.45, 0.3, 5, 1e-3, &mut out).unwrap();
        let want = [1.0, 0.013, 0.008, 0.008, 1.0];
        for (o, w) in out.iter().zip(want) {
            assert!((*o as f64 - w).abs() < 1e-7, "{out:?}");
        }
        assert!(r.sample_safety(0.0, 0.1, 6, 1e-3, &mut out).is_err());
        assert!(r.sample_safety(f64::NAN, 0.1, 5, 1e-3, &mut out).is_err());
        let mut open = [0.0f32; 2];
        Roof::open().sample_safety(0.0, 0.1, 2, 1e-3, &mut open).unwrap();
        assert_eq!(open, [1.0, 1.0]);
    }
}
