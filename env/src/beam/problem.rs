//! The shape problem as data: what the solver needs to know about the beam and its
//! surroundings, and nothing about robots, voltages or effects.
//!
//! Physical effects change the model by editing this data — the curvature, stiffness and
//! load of each cell, point loads, the ground — so that the solver never changes when an
//! effect is added.

use super::obstacle::ObstacleProfile;
use crate::error::{finite, Error, Result};

/// A stretch `[start, end]` of the beam with uniform section, free curvature and load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// Arc length where the cell starts (m).
    pub start: f64,
    /// Arc length where the cell ends (m).
    pub end: f64,
    /// Bending stiffness EI (N·m²), > 0.
    pub stiffness: f64,
    /// Free (stress-free) curvature κ (1/m): positive curls the ends up (w'' > 0),
    /// negative arches.
    pub curvature: f64,
    /// Distributed load q (N/m), positive downward (the weight per length).
    pub load: f64,
}

/// Consecutive cells must meet, and the last end at the beam's length, to this fraction of
/// the length (round-off of the boundaries).
const CELL_TILING: f64 = 1e-12;

/// A concentrated load at one point of the beam (a payload, a tether, a wire).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLoad {
    /// Where it acts (m of arc length).
    pub s: f64,
    /// Force (N), positive downward like a weight.
    pub force_down: f64,
    /// Couple (N·m), positive counter-clockwise (it raises the slope).
    pub couple_ccw: f64,
}

/// How a bilateral support holds the beam.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SupportKind {
    /// Height prescribed, slope free.
    Pinned,
    /// Height and slope prescribed.
    Clamped,
}

/// A bilateral support (a clamp or a pin of a test fixture); it can pull as well as push.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Support {
    /// Where it holds the beam (m of arc length).
    pub s: f64,
    /// Pin or clamp.
    pub kind: SupportKind,
    /// Prescribed height (m).
    pub height: f64,
    /// Prescribed slope (rad), used by clamps only.
    pub slope: f64,
}

/// Everything the shape solver needs: a beam `[0, length]` made of cells, with point
/// loads, bilateral supports and unilateral obstacles.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeProblem {
    /// Arc length of the beam (m).
    pub length: f64,
    /// Cells in order, tiling `[0, length]` without gaps.
    pub cells: Vec<Cell>,
    /// Concentrated loads.
    pub point_loads: Vec<PointLoad>,
    /// Bilateral supports (test fixtures); a robot on the floor has none.
    pub supports: Vec<Support>,
    /// The surface below: heights `w ≥ ground(s)`. `None` means nothing below.
    pub ground: Option<ObstacleProfile>,
    /// A ceiling above: `w ≤ roof(s)`. `None` means open above.
    pub roof: Option<ObstacleProfile>,
}

impl ShapeProblem {
    /// A beam of uniform cells lying on a flat floor at height 0.
    pub fn on_flat_ground(length: f64, cells: Vec<Cell>) -> Result<Self> {
        let p = Self {
            length,
            cells,
            point_loads: vec![],
            supports: vec![],
            ground: Some(ObstacleProfile::flat(0.0)?),
            roof: None,
        };
        p.validate()?;
        Ok(p)
    }

    /// Total downward load: distributed plus point forces (N).
    pub fn total_load(&self) -> f64 {
        self.cells.iter().map(|c| c.load * (c.end - c.start)).sum::<f64>()
            + self.point_loads.iter().map(|p| p.force_down).sum::<f64>()
    }

    /// Index of the cell containing `s` (the left one at a shared boundary is never chosen:
    /// a boundary belongs to the cell that starts there).
    pub fn cell_at(&self, s: f64) -> usize {
        let i = self.cells.partition_point(|c| c.end <= s);
        i.min(self.cells.len() - 1)
    }

    /// Checks every number and the tiling; errors name the offending item.
    pub fn validate(&self) -> Result<()> {
        finite("beam length", self.length)?;
        if self.length <= 0.0 {
            return Err(Error::invalid("beam length", format!("{} m must be positive", self.length)));
        }
        if self.cells.is_empty() {
            return Err(Error::invalid("beam cells", "at least one cell is needed"));
        }
        let tol = CELL_TILING * self.length;
        let mut expected_start = 0.0;
        for (i, c) in self.cells.iter().enumerate() {
            finite(format_args!("cell {i} start"), c.start)?;
            finite(format_args!("cell {i} end"), c.end)?;
            finite(format_args!("cell {i} bending stiffness"), c.stiffness)?;
            finite(format_args!("cell {i} curvature"), c.curvature)?;
            finite(format_args!("cell {i} load"), c.load)?;
            if (c.start - expected_start).abs() > tol {
                return Err(Error::invalid(
                    format_args!("cell {i}"),
                    format!("starts at {} m but the previous cell ends at {expected_start} m", c.start),
                ));
            }
            if c.end <= c.start {
                return Err(Error::invalid(format_args!("cell {i}"), "must have positive length"));
            }
            if c.stiffness <= 0.0 {
                return Err(Error::invalid(
                    format_args!("cell {i} bending stiffness"),
                    format!("{} N·m² must be positive", c.stiffness),
                ));
            }
            expected_start = c.end;
        }
        if (expected_start - self.length).abs() > tol {
            return Err(Error::invalid(
                "beam cells",
                format!("end at {expected_start} m but the beam is {} m long", self.length),
            ));
        }
        for (i, p) in self.point_loads.iter().enumerate() {
            finite(format_args!("point load {i} position"), p.s)?;
            finite(format_args!("point load {i} force"), p.force_down)?;
            finite(format_args!("point load {i} couple"), p.couple_ccw)?;
            if p.s < 0.0 || p.s > self.length {
                return Err(Error::invalid(
                    format_args!("point load {i} position"),
                    format!("{} m is outside the beam [0, {}] m", p.s, self.length),
                ));
            }
        }
        for (i, sp) in self.supports.iter().enumerate() {
            finite(format_args!("support {i} position"), sp.s)?;
            finite(format_args!("support {i} height"), sp.height)?;
            finite(format_args!("support {i} slope"), sp.slope)?;
            if sp.s < 0.0 || sp.s > self.length {
                return Err(Error::invalid(
                    format_args!("support {i} position"),
                    format!("{} m is outside the beam [0, {}] m", sp.s, self.length),
                ));
            }
        }
        Ok(())
    }
}
