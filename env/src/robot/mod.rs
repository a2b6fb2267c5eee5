//! The robot: a strip of actuator segments with friction zones and voltage limits, built
//! from a robot file, and the map from five voltages to the shape problem.

pub(crate) mod file;
pub(crate) mod layers;

use crate::beam::{Cell, Perturbation, Shape, ShapeProblem, ShapeSolver, SolverOptions};
use crate::error::{Error, Result};
pub use file::RobotFile;
pub use layers::{section_properties, Layer, Piezo, SectionProperties};

/// Segment and friction-zone boundaries closer than this (m) to each other or to a beam end
/// are one breakpoint (a nanometre: round-off of the lengths in the robot file).
const BREAKPOINT_MERGE: f64 = 1e-9;

/// The robot file of MODEL.md, embedded so the default robot needs no file.
pub const DEFAULT_ROBOT_TOML: &str = include_str!("../../../scenarios/robots/default.toml");

/// One actuator's stretch of the strip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Arc length where it starts (m).
    pub start: f64,
    /// Arc length where it ends (m).
    pub end: f64,
    /// Bending stiffness EI (N·m²).
    pub stiffness: f64,
    /// Free curvature per volt γ (1/(m·V)).
    pub gamma: f64,
    /// Weight per length q (N/m).
    pub load: f64,
}

/// Which friction zone a point of the underside is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionZone {
    /// The high-friction film at the back end.
    BackFilm,
    /// The low-friction body.
    Body,
    /// The high-friction film at the front end.
    FrontFilm,
}

impl FrictionZone {
    /// `"back_film"`, `"body"` or `"front_film"`.
    pub fn name(self) -> &'static str {
        match self {
            FrictionZone::BackFilm => "back_film",
            FrictionZone::Body => "body",
            FrictionZone::FrontFilm => "front_film",
        }
    }
}

/// Friction coefficients along the underside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// The back film covers `[0, back_film_end]` (m).
    pub back_film_end: f64,
    /// The front film covers `[front_film_start, L]` (m).
    pub front_film_start: f64,
    /// μ of the back film.
    pub back_mu: f64,
    /// μ of the front film.
    pub front_mu: f64,
    /// μ of the body.
    pub body_mu: f64,
}

impl Friction {
    /// The zone at arc length `s`.
    pub fn zone_at(&self, s: f64) -> FrictionZone {
        if s < self.back_film_end {
            FrictionZone::BackFilm
        } else if s > self.front_film_start {
            FrictionZone::FrontFilm
        } else {
            FrictionZone::Body
        }
    }

    /// μ at arc length `s`.
    pub fn mu_at(&self, s: f64) -> f64 {
        match self.zone_at(s) {
            FrictionZone::BackFilm => self.back_mu,
            FrictionZone::FrontFilm => self.front_mu,
            FrictionZone::Body => self.body_mu,
        }
    }
}

/// The command range of the actuators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoltageLimits {
    /// Lowest (V).
    pub min: f64,
    /// Highest (V).
    pub max: f64,
}

impl VoltageLimits {
    /// True if `v` may be commanded.
    pub fn contains(&self, v: f64) -> bool {
        v >= self.min && v <= self.max
    }

    /// Maps `a ∈ [−1, 1]` linearly onto `[min, max]` (values outside are clamped).
    pub fn from_unit(&self, a: f64) -> f64 {
        let a = a.clamp(-1.0, 1.0);
        self.min + 0.5 * (a + 1.0) * (self.max - self.min)
    }

    /// Inverse of [`VoltageLimits::from_unit`].
    pub fn to_unit(&self, v: f64) -> f64 {
        2.0 * (v - self.min) / (self.max - self.min) - 1.0
    }
}

/// The robot as the model sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Name of the parameter set.
    pub name: String,
    /// Actuator segments, back to front.
    pub segments: Vec<Segment>,
    /// Friction zones.
    pub friction: Friction,
    /// Command limits.
    pub limits: VoltageLimits,
    /// Section properties computed from the layers (before overrides).
    pub section: SectionProperties,
    /// Width (m).
    pub width: f64,
    /// Cell boundaries inside the strip: actuator ends and film edges (m).
    breakpoints: Vec<f64>,
}

impl Robot {
    /// The robot of MODEL.md (the embedded default robot file).
    pub fn default_robot() -> Self {
        Self::from_toml(DEFAULT_ROBOT_TOML, "<embedded default robot>").expect("the embedded robot file is valid")
    }

    /// Reads a robot file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text = crate::error::read_text(path)?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Parses robot-file text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Self> {
        let file = RobotFile::parse(text, path)?;
        Self::from_spec(&file).map_err(|e| Error::file(path, e))
    }

    /// Builds the robot from a parsed file.
    pub fn from_spec(file: &RobotFile) -> Result<Self> {
        file.validate()?;
        let section = section_properties(&file.layers(), file.width_m, file.gravity_m_per_s2)?;
        let mut segments = Vec::with_capacity(file.actuators.count);
        let mut start = 0.0;
        for &len in &file.actuators.lengths_m {
            segments.push(Segment {
                start,
                end: start + len,
                stiffness: section.stiffness,
                gamma: section.gamma,
                load: section.weight_per_length,
            });
            start += len;
        }
        for o in &file.segment_overrides {
            let seg = &mut segments[o.actuator - 1];
            if let Some(v) = o.bending_stiffness_n_m2 {
                seg.stiffness = v;
            }
            if let Some(v) = o.gamma_per_m_per_v {
                seg.gamma = v;
            }
            if let Some(v) = o.weight_per_length_n_per_m {
                seg.load = v;
            }
        }
        let length = start;
        let f = &file.friction;
        let friction = Friction {
            back_film_end: f.back_film_length_m,
            front_film_start: length - f.front_film_length_m,
            back_mu: f.back_film_mu,
            front_mu: f.front_film_mu,
            body_mu: f.body_mu,
        };
        let mut breakpoints: Vec<f64> = segments.iter().map(|s| s.end).collect();
        breakpoints.push(friction.back_film_end);
        breakpoints.push(friction.front_film_start);
        breakpoints.retain(|&b| b > BREAKPOINT_MERGE && b < length - BREAKPOINT_MERGE);
        breakpoints.sort_by(|a, b| a.total_cmp(b));
        breakpoints.dedup_by(|a, b| (*a - *b).abs() < BREAKPOINT_MERGE);
        breakpoints.push(length);
        Ok(Self {
            name: file.name.clone(),
            segments,
            friction,
            limits: VoltageLimits { min: file.voltage_limits.min_v, max: file.voltage_limits.max_v },
            section,
            width: file.width_m,
            breakpoints,
        })
    }

    /// Arc length of the strip (m).
    pub fn length(&self) -> f64 {
        self.segments.last().map(|s| s.end).unwrap_or(0.0)
    }

    /// Number of actuators.
    pub fn actuator_count(&self) -> usize {
        self.segments.len()
    }

    /// Total thickness of the strip (m): the top surface is this far above the underside.
    pub fn thickness(&self) -> f64 {
        self.section.thickness
    }

    /// Total weight (N).
    pub fn weight(&self) -> f64 {
        self.segments.iter().map(|s| s.load * (s.end - s.start)).sum()
    }

    /// Index of the actuator whose segment contains `s`.
    pub fn actuator_at(&self, s: f64) -> usize {
        self.segments.iter().position(|seg| s < seg.end).unwrap_or(self.segments.len() - 1)
    }

    /// Rejects a voltage vector of the wrong length or with non-finite entries.
    pub fn check_voltages(&self, volts: &[f64]) -> Result<()> {
        if volts.len() != self.segments.len() {
            return Err(Error::invalid(
                "voltages",
                format!("expected {} values (V1..V{}), got {}", self.segments.len(), self.segments.len(), volts.len()),
            ));
        }
        for (i, v) in volts.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(format!("voltage V{}", i + 1), format!("{v} is not a finite number")));
            }
        }
        Ok(())
    }

    /// Actuators (0-based) whose voltage is outside the command limits.
    pub fn outside_limits(&self, volts: &[f64]) -> Vec<usize> {
        volts.iter().enumerate().filter(|(_, v)| !self.limits.contains(**v)).map(|(i, _)| i).collect()
    }

    /// The cells of the shape problem at `volts`, written to `out`: one per actuator,
    /// split at the film edges so that friction zones sit on mesh nodes.
    pub fn cells_into(&self, volts: &[f64], out: &mut Vec<Cell>) -> Result<()> {
        self.check_voltages(volts)?;
        out.clear();
        let mut start = 0.0;
        for &end in &self.breakpoints {
            let seg = &self.segments[self.actuator_at(0.5 * (start + end))];
            let k = self.actuator_at(0.5 * (start + end));
            out.push(Cell { start, end, stiffness: seg.stiffness, curvature: seg.gamma * volts[k], load: seg.load });
            start = end;
        }
        Ok(())
    }

    /// The shape problem at `volts` on flat ground.
    pub fn problem(&self, volts: &[f64]) -> Result<ShapeProblem> {
        let mut cells = Vec::new();
        self.cells_into(volts, &mut cells)?;
        ShapeProblem::on_flat_ground(self.length(), cells)
    }

    /// Solves the shape at `volts` on flat ground with a fresh solver (for one-off use; keep
    /// a [`ShapeSolver`] to warm-start repeated solves).
    pub fn solve_shape(&self, volts: &[f64]) -> Result<Shape> {
        let mut solver = ShapeSolver::new(SolverOptions::default())?;
        solver.solve(&self.problem(volts)?)
    }

    /// ∂κ/∂V_k per cell (a [`Perturbation`] for the sensitivity of the shape to `V_k`).
    pub fn voltage_perturbation(&self, k: usize) -> Perturbation {
        let mut curvature = Vec::with_capacity(self.breakpoints.len());
        let mut start = 0.0;
        for &end in &self.breakpoints {
            let a = self.actuator_at(0.5 * (start + end));
            curvature.push(if a == k { self.segments[a].gamma } else { 0.0 });
            start = end;
        }
        Perturbation { curvature, ..Perturbation::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_robot_matches_model_md() {
        let r = Robot::default_robot();
        assert_eq!(r.actuator_count(), 5);
        assert!((r.length() - 0.5).abs() < 1e-12);
        assert!((r.segments[2].stiffness - 5.0382e-3).abs() < 5e-7);
        assert!((r.weight() - 0.235415).abs() < 1e-4);
        assert_eq!(r.friction.zone_at(0.01), FrictionZone::BackFilm);
        assert_eq!(r.friction.zone_at(0.25), FrictionZone::Body);
        assert_eq!(r.friction.zone_at(0.49), FrictionZone::FrontFilm);
        let mut cells = Vec::new();
        r.cells_into(&[1.0, 2.0, 3.0, 4.0, 5.0], &mut cells).unwrap();
        let ends: Vec<f64> = cells.iter().map(|c| (c.end * 1000.0).round()).collect();
        assert_eq!(ends, vec![50.0, 100.0, 200.0, 300.0, 400.0, 450.0, 500.0]);
        assert!((cells[1].curvature - r.segments[0].gamma).abs() < 1e-15);
        assert!((cells[6].curvature - 5.0 * r.segments[4].gamma).abs() < 1e-15);
    }

    #[test]
    fn voltage_limits_map_the_unit_interval() {
        let l = Robot::default_robot().limits;
        assert_eq!(l.from_unit(-1.0), -1500.0);
        assert_eq!(l.from_unit(1.0), 500.0);
        assert_eq!(l.from_unit(0.0), -500.0);
        assert!((l.to_unit(l.from_unit(0.3)) - 0.3).abs() < 1e-15);
    }
}
