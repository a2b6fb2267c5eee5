//! Solving the shape at new voltages from a known state, along the voltage path between them.
//!
//! A warm start settles in a few Newton iterations when the contact structure of the start is
//! close to the answer's. When the voltages jump (a policy changing its action, a phase
//! switching actuators), contacts can merge, split or travel far, and the warm search gives
//! up.
//!
//! Without adhesion the shape at given voltages is unique (a convex problem), so the route
//! only decides the cost: the path solver then goes cold at once. Walking the path costs more
//! on average: its stretches fail about as often as the direct attempt did (each failed warm
//! search costs some 20 factorisations), and a cold solve costs about 60. On random-action
//! RoofCrawl steps going cold at once needs about a fifth fewer factorisations.
//!
//! With adhesion the equilibrium depends on the history (a peeling front), and the path
//! solver walks the straight voltage path in halves, each stretch a warm solve from the
//! last, and only goes cold when even small stretches fail.

use crate::beam::{Shape, ShapeProblem, ShapeSolver, SolverOptions};
use crate::error::Result;
use crate::robot::Robot;

/// Shortest stretch of the voltage path tried before a cold solve.
const MIN_STRETCH: f64 = 1.0 / 16.0;

/// How a shape was reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Route {
    /// Warm from the hint (a similar earlier state).
    #[default]
    Hint,
    /// Warm from the current state.
    Direct,
    /// In stretches along the voltage path from the current state (only with adhesion).
    Path,
    /// From scratch.
    Cold,
}

/// A shape solver that reaches new voltages from the current state.
#[derive(Clone, Debug)]
pub struct PathSolver {
    solver: ShapeSolver,
    problem: ShapeProblem,
    voltages: Vec<f64>,
    here: Shape,
    there: Shape,
}

impl PathSolver {
    /// A path solver for `robot`.
    pub fn new(robot: &Robot, options: SolverOptions) -> Result<Self> {
        let zeros = vec![0.0; robot.actuator_count()];
        Ok(Self {
            solver: ShapeSolver::new(options)?,
            problem: robot.problem(&zeros)?,
            voltages: zeros,
            here: Shape::default(),
            there: Shape::default(),
        })
    }

    /// The underlying solver.
    pub fn solver(&self) -> &ShapeSolver {
        &self.solver
    }

    /// The underlying solver, to solve with.
    pub fn solver_mut(&mut self) -> &mut ShapeSolver {
        &mut self.solver
    }

    /// Solves the shape at voltages `to` into `out`. `problem` is the problem at `to`;
    /// `build` writes the problem at any voltages into a copy of it (the robot's cells, with
    /// whatever effects the caller applies). `from` is the current state (its voltages and
    /// shape, which may be unsolved); `hint` an optional earlier shape at voltages close to
    /// `to`, tried first.
    pub fn solve(
        &mut self,
        problem: &ShapeProblem,
        build: impl Fn(&[f64], &mut ShapeProblem) -> Result<()>,
        from: (&[f64], &Shape),
        hint: Option<&Shape>,
        to: &[f64],
        out: &mut Shape,
    ) -> Result<Route> {
        if let Some(h) = hint {
            if self.solver.try_warm(problem, h, out)? {
                return Ok(Route::Hint);
            }
        }
        let (v0, start) = from;
        if !start.is_solved() || v0.len() != to.len() {
            self.solver.solve_cold_into(problem, out)?;
            return Ok(Route::Cold);
        }
        if self.solver.try_warm(problem, start, out)? {
            return Ok(Route::Direct);
        }
        if !has_adhesion(problem) {
            // The unique solution, found cold for less than walking the path costs, its
            // structure stage starting from the current contacts.
            self.solver.solve_cold_near(problem, start, out)?;
            return Ok(Route::Cold);
        }
        // Along the path in stretches, halving a stretch that fails, doubling after success.
        self.problem.clone_from(problem);
        self.here.clone_from(start);
        let (mut a, mut stretch) = (0.0, 0.5);
        while stretch >= MIN_STRETCH {
            let b = (a + stretch).min(1.0);
            if b >= 1.0 {
                if self.solver.try_warm(problem, &self.here, out)? {
                    return Ok(Route::Path);
                }
            } else {
                self.voltages.clear();
                self.voltages.extend(v0.iter().zip(to).map(|(x, y)| x + b * (y - x)));
                build(&self.voltages, &mut self.problem)?;
                if self.solver.try_warm(&self.problem, &self.here, &mut self.there)? {
                    std::mem::swap(&mut self.here, &mut self.there);
                    a = b;
                    stretch *= 2.0;
                    continue;
                }
            }
            stretch *= 0.5;
        }
        self.solver.solve_cold_into(problem, out)?;
        Ok(Route::Cold)
    }
}

/// True when `problem`'s ground is adhesive (its equilibrium then depends on the history).
fn has_adhesion(problem: &ShapeProblem) -> bool {
    problem.ground.as_ref().is_some_and(|g| g.adhesion() != 0.0)
}
