//! The shape solver: the bound-constrained energy minimisation of the small-slope beam,
//! solved exactly by placing contacts on moving nodes.
//!
//! The unknowns of the exact stage are the contact *structure* — which points and flat zones
//! touch ([`super::features`]) — and their positions. For a given structure, Newton's method
//! places the features ([`super::newton`]); the placed state is then checked against the full
//! optimality conditions and the most severe violation changes the structure
//! ([`super::events`]): an active-set method whose "constraints" are contact features. A
//! structure is never visited twice, so the search cannot cycle.
//!
//! A warm solve starts from the previous shape's structure. A cold solve finds a structure
//! with the nodal obstacle problem ([`super::structure`]) and, if the search does not settle
//! from there, tries again on finer meshes.

use super::events::Violation;
use super::features::{structure_of_into, FeatureNodes, MeshScratch, Structure, Visited};
use super::mesh::{build_base_nodes, Node, NodeContact};
use super::newton::Newton;
use super::peel::Peel;
use super::problem::ShapeProblem;
use super::shape::{Shape, SolveStats};
use super::structure::find_structure;
use super::system::{ContactModel, System};
use super::tolerances::Tolerances;
use crate::error::{Error, Result};

/// The solver's current mesh and solution with `structure` placed on it, for Newton and the
/// optimality check: `placed!(self, structure, tol)`. A macro, not a method, so that it
/// borrows only the fields it reads and `self.newton` or `self.violations` can be written
/// beside it.
macro_rules! placed {
    ($solver:expr, $structure:expr, $tol:expr) => {
        crate::beam::placed::Placed {
            structure: $structure,
            map: &$solver.map,
            nodes: &$solver.nodes,
            system: &$solver.system,
            tol: $tol,
            jumps: &$solver.jumps,
            peel: $solver.peel,
        }
    };
}

mod peeling;
mod placement;
mod search;

use search::SearchMode;

/// Cold starts try the structure stage on the base mesh and, if the search does not settle
/// from there, on meshes this many times finer.
const STRUCTURE_REFINEMENT: f64 = 4.0;
/// Number of structure-stage resolutions a cold start tries.
const COLD_LEVELS: usize = 3;
/// A search that ends short of the strict tolerances still returns its best valid structure
/// if Newton's predicted contact shift there is at most this fraction of the beam length
/// (20 µm on the robot; about 5 µm of peak height). The shift is reported in the stats.
const ACCEPTABLE_SHIFT: f64 = 4e-5;
/// Elements of the fine mesh of the last-resort solve (0.5 mm on the robot).
const FALLBACK_ELEMENTS: f64 = 1000.0;
/// Each level of the last-resort solve has elements this many times shorter than the one
/// before, down to [`FALLBACK_ELEMENTS`].
const FALLBACK_REFINEMENT: f64 = 4.0;
/// Active-set iterations of a last-resort level per mesh node, besides the options' own
/// budget (each iteration changes one node's contact at most).
const FALLBACK_ITERATIONS_PER_NODE: usize = 20;
/// Structure changes a warm search may make before it gives way to a cold start (a cold
/// start finds a structure that changed a lot faster than many single changes).
const WARM_CHANGES: usize = 4;
/// A warm search gives way to a cold start as soon as a placement stalls with Newton still
/// predicting a contact shift above this many structure-stage elements: the contacts are
/// nowhere near where the start put them, and single changes only creep towards them.
const WARM_GIVE_UP_SHIFT: f64 = 1.0;

/// Settings of the shape solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions {
    /// Longest element of the placement mesh (m). The solution is exact for any value (the
    /// mesh only has to hold the data breakpoints and the contacts); longer elements are
    /// faster.
    pub max_element: f64,
    /// Longest element of the cold structure stage's mesh (m): contacts narrower than this
    /// may be missed by the first structure guess and found later.
    pub structure_element: f64,
    /// Relative tolerance of forces, heights and slopes.
    pub rel_tolerance: f64,
    /// Maximum structure changes per solve stage.
    pub max_structure_changes: usize,
    /// Maximum Newton iterations per structure.
    pub max_newton_iterations: usize,
    /// Maximum active-set iterations of the cold structure stage.
    pub max_active_set_iterations: usize,
    /// Whether a cold solve the simulator makes after a failed warm search
    /// ([`ShapeSolver::solve_cold_near`]) starts its structure stages from the current
    /// contacts instead of from the beam lying flat. The nodal problem is convex, so this
    /// changes the cost (on random RoofCrawl actions, 2.3 times fewer instructions per step),
    /// not the answer (the exact search then ends within its tolerance of the same shape,
    /// round-off apart). Off, the simulator solves as it did before the option existed.
    pub cold_from_current: bool,
    /// Emit each step of the search as a `tracing` debug event (targets under
    /// `inchworm::beam::solver`): nothing is shown unless the application installs a
    /// subscriber (the CLI: `INCHWORM_LOG=inchworm::beam=debug`). Off, the solver emits nothing.
    pub trace: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            max_element: 0.1,
            structure_element: 0.025,
            rel_tolerance: 1e-10,
            max_structure_changes: 40,
            max_newton_iterations: 30,
            max_active_set_iterations: 400,
            cold_from_current: true,
            trace: false,
        }
    }
}

/// A reusable shape solver. Keep one per thread: it owns its buffers, so repeated solves
/// allocate little once warm.
#[derive(Clone, Debug, Default)]
pub struct ShapeSolver {
    options: SolverOptions,
    system: System,
    newton: Newton,
    nodes: Vec<Node>,
    mesh_scratch: MeshScratch,
    /// Nodes of the cold structure stage's mesh (a reused buffer).
    structure_nodes: Vec<Node>,
    base: Vec<Node>,
    positions: Vec<f64>,
    map: Vec<FeatureNodes>,
    jumps: Vec<f64>,
    /// The lift-off condition of the current problem's ground.
    peel: Peel,
    shifts: Vec<f64>,
    violations: Vec<Violation>,
    /// The fixed edges of zones the last Newton step squeezed to their shortest length.
    squeezed: Vec<f64>,
    visited: Visited,
    /// The warm start's structure (a reused buffer).
    start: Structure,
    base_key: Option<BaseKey>,
    solve_count: u64,
    /// The system's factorisation count when the current solve began.
    factorizations_before: u64,
    /// The structure a cold solve's first structure stage starts from, when
    /// [`ShapeSolver::solve_cold_near`] gave one (a reused buffer).
    cold_start: Structure,
    /// True while a cold solve runs with [`ShapeSolver::cold_start`].
    cold_start_set: bool,
}

/// What the base mesh depends on.
#[derive(Clone, Debug, PartialEq)]
struct BaseKey {
    length: f64,
    boundaries: Vec<f64>,
    point_loads: Vec<super::problem::PointLoad>,
    supports: Vec<super::problem::Support>,
    ground: Option<super::obstacle::ObstacleProfile>,
    roof: Option<super::obstacle::ObstacleProfile>,
    max_element: f64,
}

impl ShapeSolver {
    /// A solver with the given options.
    pub fn new(options: SolverOptions) -> Result<Self> {
        if !(options.max_element.is_finite() && options.max_element > 0.0) {
            return Err(Error::invalid("solver max_element", format!("{} m must be positive", options.max_element)));
        }
        if !(options.structure_element.is_finite() && options.structure_element > 0.0) {
            return Err(Error::invalid(
                "solver structure_element",
                format!("{} m must be positive", options.structure_element),
            ));
        }
        if !(options.rel_tolerance > 0.0 && options.rel_tolerance < 1e-3) {
            return Err(Error::invalid(
                "solver rel_tolerance",
                format!("{} must be in (0, 1e-3)", options.rel_tolerance),
            ));
        }
        Ok(Self { options, ..Self::default() })
    }

    /// The solver's options.
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// Solves `problem` from scratch.
    pub fn solve(&mut self, problem: &ShapeProblem) -> Result<Shape> {
        let mut shape = Shape::default();
        self.solve_into(problem, &mut shape)?;
        Ok(shape)
    }

    /// Solves `problem`, warm-starting from `shape` if it holds a previous solution of a
    /// beam of the same length, and writes the result into `shape`.
    pub fn solve_into(&mut self, problem: &ShapeProblem, shape: &mut Shape) -> Result<()> {
        let tol = self.prepare(problem)?;
        let mut stats = SolveStats::default();
        let mut result = Err(Error::NonConvergence("not started".into()));
        if self.usable_start(shape, problem, &tol) {
            stats.warm = true;
            let mut structure = std::mem::take(&mut self.start);
            structure_of_into(shape.nodes(), &mut structure);
            result = self.search(problem, &tol, &mut structure, &mut stats, SearchMode::Warm);
            self.start = structure;
            stats.restarted = result.is_err();
        }
        if result.is_err() {
            self.cold(problem, &tol, &mut stats)?;
        }
        self.finish(problem, stats, shape);
        Ok(())
    }

    /// Solves `problem` from scratch into `shape` (its buffers are reused).
    pub fn solve_cold_into(&mut self, problem: &ShapeProblem, shape: &mut Shape) -> Result<()> {
        let tol = self.prepare(problem)?;
        let mut stats = SolveStats::default();
        self.cold(problem, &tol, &mut stats)?;
        self.finish(problem, stats, shape);
        Ok(())
    }

    /// Solves `problem` from scratch into `shape`, like [`ShapeSolver::solve_cold_into`], with
    /// the first structure stage starting from the contacts of `near` (a solution of a
    /// nearby problem) instead of the beam lying flat: fewer active-set iterations when the
    /// contacts moved too far for a warm search but not far. The problem is convex without
    /// adhesion, so the start changes the cost, not the answer; a stage that does not
    /// settle from `near` runs again from flat. With the option `cold_from_current` off,
    /// the same as [`ShapeSolver::solve_cold_into`].
    pub fn solve_cold_near(&mut self, problem: &ShapeProblem, near: &Shape, shape: &mut Shape) -> Result<()> {
        let tol = self.prepare(problem)?;
        let mut stats = SolveStats::default();
        structure_of_into(near.nodes(), &mut self.cold_start);
        self.cold_start_set = self.options.cold_from_current && near.is_solved();
        let result = self.cold(problem, &tol, &mut stats);
        self.cold_start_set = false;
        result?;
        self.finish(problem, stats, shape);
        Ok(())
    }

    /// Tries only the warm search from `start` (a solution of a nearby problem): on success
    /// writes the solution into `out` and returns true; returns false, leaving `out` alone,
    /// when the search does not settle within a few structural changes. Callers with a path
    /// to `problem` (the simulator's voltage ramp) continue along it before going cold.
    pub fn try_warm(&mut self, problem: &ShapeProblem, start: &Shape, out: &mut Shape) -> Result<bool> {
        self.warm_from(problem, start, |s| structure_of_into(start.nodes(), s), out)
    }

    /// The warm search from the structure `fill` writes (into a reused buffer), for a
    /// problem near the one `start` solves: on success writes the solution into `out` and
    /// returns true; false, leaving `out` alone, when the search does not settle.
    pub(super) fn warm_from(
        &mut self,
        problem: &ShapeProblem,
        start: &Shape,
        fill: impl FnOnce(&mut Structure),
        out: &mut Shape,
    ) -> Result<bool> {
        let tol = self.prepare(problem)?;
        if !self.usable_start(start, problem, &tol) {
            return Ok(false);
        }
        let mut stats = SolveStats { warm: true, ..SolveStats::default() };
        let mut structure = std::mem::take(&mut self.start);
        fill(&mut structure);
        let result = self.search(problem, &tol, &mut structure, &mut stats, SearchMode::Warm);
        self.start = structure;
        if result.is_err() {
            return Ok(false);
        }
        self.finish(problem, stats, out);
        Ok(true)
    }

    /// Checks `problem` and sets up its tolerances, jumps and base mesh.
    fn prepare(&mut self, problem: &ShapeProblem) -> Result<Tolerances> {
        if self.options.max_element <= 0.0 {
            self.options = SolverOptions::default();
        }
        problem.validate()?;
        let tol = Tolerances::for_problem(problem, self.options.rel_tolerance);
        self.find_jumps(problem, &tol);
        self.peel = Peel::of(problem);
        self.base_nodes_for(problem, &tol);
        self.factorizations_before = self.system.factorizations;
        Ok(tol)
    }

    /// True when `shape` is an exact solution of a beam of `problem`'s length.
    fn usable_start(&self, shape: &Shape, problem: &ShapeProblem, tol: &Tolerances) -> bool {
        shape.is_solved() && !shape.stats().approximate && (shape.length() - problem.length).abs() <= tol.min_gap
    }

    /// The cold search without adhesion: the structure stage on successively finer meshes,
    /// each followed by the exact search; the fine-mesh last resort when none settles. With
    /// a start from [`ShapeSolver::solve_cold_near`], every stage's active set starts from
    /// it (on the finer meshes, from flat, one-at-a-time changes take hundreds of
    /// factorisations of the large system).
    fn cold_plain(&mut self, problem: &ShapeProblem, tol: &Tolerances, stats: &mut SolveStats) -> Result<()> {
        let mut result = Err(Error::NonConvergence("not started".into()));
        let mut level = 0;
        while result.is_err() && level < COLD_LEVELS {
            let mut fine = std::mem::take(&mut self.structure_nodes);
            let h = self.options.structure_element / STRUCTURE_REFINEMENT.powi(level as i32);
            build_base_nodes(problem, h, tol.min_gap, &mut self.positions, &mut fine);
            if level > 0 || stats.warm {
                stats.restarted = true;
            }
            let iterations = self.options.max_active_set_iterations;
            let near = self.cold_start_set.then_some(&self.cold_start);
            let found = match find_structure(problem, &mut fine, &mut self.system, tol, iterations, near) {
                Err(_) if near.is_some() => find_structure(problem, &mut fine, &mut self.system, tol, iterations, None),
                found => found,
            };
            self.structure_nodes = fine;
            let mut structure = found?;
            if self.options.trace {
                tracing::debug!(h_cm = h * 100.0, features = ?structure.features, "structure stage");
            }
            result = self.search(problem, tol, &mut structure, stats, SearchMode::Cold);
            level += 1;
        }
        match result {
            Err(e) => self.last_resort(problem, tol, stats, e),
            Ok(()) => Ok(()),
        }
    }

    /// After the exact search failed with `e`: the fine-mesh nodal solution, flagged
    /// approximate.
    fn last_resort(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        stats: &mut SolveStats,
        e: Error,
    ) -> Result<()> {
        if self.options.trace {
            tracing::debug!(error = %e, "exact search failed; solving the nodal obstacle problem on a fine mesh");
        }
        self.fine_fallback(problem, tol)?;
        self.newton.unknowns.clear();
        stats.approximate = true;
        stats.residual_shift = 0.5 * problem.length / FALLBACK_ELEMENTS;
        Ok(())
    }

    /// Writes the solved state into `shape`.
    fn finish(&mut self, problem: &ShapeProblem, mut stats: SolveStats, shape: &mut Shape) {
        self.solve_count += 1;
        stats.factorizations = (self.system.factorizations - self.factorizations_before) as u32;
        shape.fill(problem.length, &self.nodes, &self.system, problem.total_load(), self.solve_count, stats);
    }

    /// The last resort when the exact search does not settle: the nodal obstacle problem (a
    /// convex QP) on a mesh of [`FALLBACK_ELEMENTS`] elements, contacts pinned at nodes. Its
    /// contacts are exact to half an element, its shape exact between them.
    fn fine_fallback(&mut self, problem: &ShapeProblem, tol: &Tolerances) -> Result<()> {
        // Coarse to fine, each level starting from the contacts of the one before, so that
        // the active set only needs local corrections.
        let target = problem.length / FALLBACK_ELEMENTS;
        let mut h = self.options.structure_element;
        let mut previous: Vec<Node> = Vec::new();
        loop {
            build_base_nodes(problem, h.max(target), tol.min_gap, &mut self.positions, &mut self.nodes);
            for n in self.nodes.iter_mut() {
                if n.support.is_some() || problem.ground.is_none() {
                    continue;
                }
                n.contact = if previous.is_empty() {
                    NodeContact::Pinned(super::mesh::Side::Ground)
                } else {
                    let i = previous.partition_point(|p| p.s <= n.s);
                    let before = i.checked_sub(1).map(|k| previous[k].contact);
                    let after = previous.get(i).map(|p| p.contact);
                    match (before, after) {
                        (Some(b), _) if previous[i - 1].s == n.s => b,
                        (Some(b), Some(a)) if b.side().is_some() && b.side() == a.side() => {
                            NodeContact::Pinned(b.side().unwrap())
                        }
                        _ => NodeContact::Free,
                    }
                };
            }
            let iterations = FALLBACK_ITERATIONS_PER_NODE * self.nodes.len() + self.options.max_active_set_iterations;
            let pinned = ContactModel::Pinned;
            if super::active_set::settle(problem, &mut self.nodes, &mut self.system, pinned, tol, iterations).is_err() {
                // The inherited contacts do not hold the beam: this level from flat.
                for n in self.nodes.iter_mut() {
                    if n.support.is_none() && problem.ground.is_some() {
                        n.contact = NodeContact::Pinned(super::mesh::Side::Ground);
                    }
                }
                super::active_set::settle(problem, &mut self.nodes, &mut self.system, pinned, tol, iterations)?;
            }
            if h <= target {
                return Ok(());
            }
            previous.clone_from(&self.nodes);
            h /= FALLBACK_REFINEMENT;
        }
    }

    /// Factorisations of the banded system since the solver was made (a cost counter).
    pub fn factorizations(&self) -> u64 {
        self.system.factorizations
    }

    /// Identifier of the last successful solve (the factorisation still held).
    pub(crate) fn last_solve_id(&self) -> u64 {
        self.solve_count
    }

    /// The linear system of the last solve.
    pub(crate) fn system(&self) -> &System {
        &self.system
    }

    /// The contact-position unknowns of the last solve, with their Jacobian machinery.
    pub(crate) fn newton(&self) -> &Newton {
        &self.newton
    }

    /// [`ShapeSolver::system`] and the Newton buffers of the last solve, the latter to
    /// compute its Jacobian in place.
    pub(crate) fn system_and_newton(&mut self) -> (&System, &mut Newton) {
        (&self.system, &mut self.newton)
    }

    /// The base mesh of `problem`, rebuilt only when its geometry (cell boundaries, loads,
    /// supports, obstacles) differs from the last problem's.
    fn base_nodes_for(&mut self, problem: &ShapeProblem, tol: &Tolerances) {
        let same = self.base_key.as_ref().is_some_and(|k| {
            k.length == problem.length
                && k.boundaries.len() == problem.cells.len()
                && k.boundaries.iter().zip(&problem.cells).all(|(b, c)| *b == c.end)
                && k.point_loads == problem.point_loads
                && k.supports == problem.supports
                && k.ground == problem.ground
                && k.roof == problem.roof
                && k.max_element == self.options.max_element
        });
        if same && !self.base.is_empty() {
            return;
        }
        build_base_nodes(problem, self.options.max_element, tol.min_gap, &mut self.positions, &mut self.base);
        self.base_key = Some(BaseKey {
            length: problem.length,
            boundaries: problem.cells.iter().map(|c| c.end).collect(),
            point_loads: problem.point_loads.clone(),
            supports: problem.supports.clone(),
            ground: problem.ground.clone(),
            roof: problem.roof.clone(),
            max_element: self.options.max_element,
        });
    }

    fn find_jumps(&mut self, problem: &ShapeProblem, tol: &Tolerances) {
        self.jumps.clear();
        for w in problem.cells.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if (a.stiffness * a.curvature - b.stiffness * b.curvature).abs() > tol.couple {
                self.jumps.push(a.end);
            }
        }
    }
}
