//! Geometrically exact (Kirchhoff elastica) shapes with unilateral ground contact: the
//! `large_deflection` physical effect.
//!
//! [`crate::beam`] linearises the geometry (small slopes: curvature `w''`, lever arms along
//! `s`). This module solves the same [`ShapeProblem`] without that approximation: an
//! inextensible, unshearable planar rod of arc length `L`, tangent angle `θ(s)`,
//! `x' = cos θ`, `y' = sin θ`, bending moment `M = EI (θ' − κ(s))`, distributed weight `q`,
//! point forces and couples, free ends, resting on a frictionless ground `y ≥ g(x)`. The
//! equilibrium minimises
//!
//! `Π = ∫ ½ EI (θ' − κ)² ds + ∫ q y ds + Σ F y(s_F) − Σ C θ(s_C)`  subject to `y(s) ≥ g(x(s))`.
//!
//! # Discretisation
//! Nodes on a mesh of about [`ElasticaOptions::segments`] elements, with every cell
//! boundary, point load and support on a node. The tangent angle is linear on each element,
//! so each element is an **exact circular arc** of constant curvature and the bending energy
//! is exact for it; the weight is integrated exactly on the arc (trapezoid on the nodal
//! heights plus the closed-form area between arc and chord). Nodal heights are unknowns
//! tied to the angles by the exact arc rise, `y_{e+1} − y_e = h sin θ̄ sinc(Δθ/2)`, whose
//! multipliers are the shear forces. The result converges at second order in the element
//! length (see the tests: 300 vs 600 elements differ by well under a micrometre).
//!
//! # Contact
//! The ground constraint holds on the whole curve, not only at nodes: a node can rest on
//! the ground, and an element can touch it at an interior tangent point (its lowest point,
//! where the tangent is parallel to the ground, a smooth function of the element's end
//! angles). Tangent-point contacts are therefore placed exactly between nodes, which is what
//! makes the shape second-order accurate; flat contact zones are runs of contact nodes.
//!
//! # Solver
//! Newton's method on the KKT system (angles, heights, shears and active contact forces,
//! ordered node by node in a band of half-width 4, factored by banded LU with partial
//! pivoting). From a flat start, a short penalty phase (stiff springs on penetrating nodes)
//! finds the contact zones; then a primal–dual active-set iteration makes contact exact:
//! contacts pulling on the ground are released, penetrations are caught, and a tangent
//! point that leaves its element is handed to the neighbouring node. A warm start from a
//! nearby [`ElasticaShape`] skips the penalty phase unless its contact set is far from the
//! small-slope one (then the small-slope start is taken). A contact zone shorter than an
//! element has no exact representation on the mesh; when the active set cycles (a set seen
//! three times) the member with the most contact nodes is frozen: the shape stays within
//! 10 µm of a finer mesh, and one node may pull with a few percent of the weight.
//!
//! # Conventions and limits
//! * The ground is a function of the **horizontal distance from the back end**,
//!   `g(x(s) − x(0))` (an [`crate::beam::ObstacleProfile`] evaluated at `x` instead of `s`);
//!   reported `x` is measured from the back end, so `x(0) = 0`. The rigid horizontal
//!   position is irrelevant: nothing horizontal acts on the rod.
//! * Reactions are **vertical**. That is exact for flat frictionless ground (no horizontal
//!   force anywhere, the internal force is the shear alone). For a gently sloped ground it
//!   neglects the tangential component of a normal reaction (an error of order slope²
//!   in the force; the gap is still measured vertically and the lowest point of an element
//!   relative to the local ground slope is found exactly).
//! * Supports are vertical rollers: a pin prescribes the height, a clamp also the tangent
//!   angle `atan(slope)`; neither takes a horizontal force.
//! * A roof is not modelled (an error names it). Without ground and supports, the rod
//!   must carry no forces (an equilibrium needs something to hold it): it is then placed
//!   with its back end at the origin, tangent horizontal.

mod band;
mod dual;
mod element;
mod mesh;
mod shape;
mod solver;
mod system;

#[cfg(test)]
mod tests;

pub use shape::{ElasticaShape, Reaction};

/// The cubic Hermite interpolant of the shape's curve between nodes, its derivative and its
/// stationary points (for queries on the curve outside this module: the exact clearance).
pub(crate) use element::{hermite, hermite_slope, hermite_stationary};

use crate::beam::{Shape, ShapeProblem};
use crate::error::{Error, Result};

/// A rod held by nothing is in equilibrium when its point couples cancel to this fraction of
/// the largest (round-off).
const COUPLE_BALANCE: f64 = 1e-12;

/// Discretisation and convergence settings of [`solve_elastica`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticaOptions {
    /// Target number of elements over the whole rod (each stretch between cell
    /// boundaries, point loads and supports gets its share, at least one). 300 keeps the
    /// discretisation error of the robot's shapes below 0.1 µm.
    pub segments: usize,
    /// Convergence tolerance on the last Newton correction: angles in rad, heights relative
    /// to the rod length.
    pub tolerance: f64,
    /// Newton iterations allowed (penalty and active-set phases together).
    pub max_iterations: usize,
}

impl Default for ElasticaOptions {
    fn default() -> Self {
        Self { segments: 300, tolerance: 1e-10, max_iterations: 100 }
    }
}

impl ElasticaOptions {
    /// Rejects unusable settings.
    pub fn validate(&self) -> Result<()> {
        if self.segments < 2 || self.segments > 1_000_000 {
            return Err(Error::invalid("elastica segments", format!("{} must be in 2..=1000000", self.segments)));
        }
        if !(self.tolerance > 0.0) || !self.tolerance.is_finite() {
            return Err(Error::invalid(
                "elastica tolerance",
                format!("{} must be positive and finite", self.tolerance),
            ));
        }
        if self.max_iterations == 0 {
            return Err(Error::invalid("elastica max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

/// Solves the geometrically exact equilibrium shape of `problem` (see the module
/// documentation for the model). `warm`, a solution of a nearby problem (same rod length;
/// the mesh may differ), starts the iteration from that shape and contact state.
///
/// Errors: [`Error::InvalidInput`] for bad data (NaN, empty cells, …), a roof, or bad
/// options; [`Error::NoEquilibrium`] when nothing holds the rod (no ground and no supports
/// under a load, or a singular configuration such as a single pin); [`Error::NonConvergence`]
/// when Newton's method does not settle in `options.max_iterations`.
pub fn solve_elastica(
    problem: &ShapeProblem,
    options: &ElasticaOptions,
    warm: Option<&ElasticaShape>,
) -> Result<ElasticaShape> {
    solve_elastica_seeded(problem, options, warm, None)
}

/// [`solve_elastica`] with the small-slope solution of the same `problem` at hand
/// (`small_slope`, e.g. the crawl simulator's own shape): it seeds the contact set and checks
/// the warm start's contacts instead of a small-slope solve of its own. `None`, or a shape
/// that is not a converged exact solution, solves it afresh.
pub fn solve_elastica_seeded(
    problem: &ShapeProblem,
    options: &ElasticaOptions,
    warm: Option<&ElasticaShape>,
    small_slope: Option<&Shape>,
) -> Result<ElasticaShape> {
    options.validate()?;
    problem.validate()?;
    if problem.roof.is_some() {
        return Err(Error::invalid(
            "roof",
            "the elastica solver models ground contact only; remove the roof (solve it with the small-slope beam solver)",
        ));
    }
    let mesh = mesh::Mesh::build(problem, options.segments)?;
    let gauge = problem.ground.is_none() && problem.supports.is_empty();
    if gauge {
        let forces = mesh.elements.iter().any(|e| e.load != 0.0) || mesh.force.iter().any(|&f| f != 0.0);
        let couples: f64 = mesh.couple.iter().sum();
        let scale = mesh.couple.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        if forces || couples.abs() > COUPLE_BALANCE * scale.max(f64::MIN_POSITIVE) {
            return Err(Error::NoEquilibrium(
                "no ground and no supports: nothing holds the loaded rod (remove its loads, or add a ground or a \
                 support)"
                    .into(),
            ));
        }
    }
    let small_slope = small_slope.filter(|s| s.is_solved() && !s.stats().approximate);
    solver::solve(problem, &mesh, gauge, options, (warm, small_slope), solver::ColdStart::SmallSlope)
}
