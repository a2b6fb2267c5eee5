//! The solve: from a flat start, penalty phases with stiffening springs find the contact
//! zones; then a primal–dual active-set Newton iteration makes contact exact, at nodes and
//! at tangent points between them.

use super::element::vertex;
use super::mesh::Mesh;
use super::shape::{self, ElasticaShape, NodeStatus};
use super::system::{newton_step, GroundAt, Linearization, NodeAngle, NodeRow, State, Step, Workspace};
use super::ElasticaOptions;

mod contacts;
mod starts;
use crate::beam::{ObstacleProfile, Shape, ShapeProblem, ShapeSolver, SolverOptions};
use crate::error::{Error, Result};
pub(crate) use starts::ColdStart;
use starts::{plan, Start};

/// Contact state of a node during the iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Node {
    /// Above the ground.
    Free,
    /// On the ground: height held.
    Hard,
    /// Touching the ground at the lowest point of its arc (between the neighbouring
    /// segment midpoints), reaction `state.vertex[j]`.
    Vertex,
    /// On a penalty spring (penalty phases only).
    Spring,
    /// Held by a bilateral support.
    Support,
}

/// Largest segment-angle change of one Newton step (rad); longer steps are scaled down.
const MAX_ANGLE_STEP: f64 = 0.5;

/// A tangent-point contact needs the arc to curve up by more than this (1/m); flatter
/// contacts (lift-off at the edge of a flat zone) stay on their node, which then dips
/// below the ground by less than `ĥ² c / 8` between nodes — nanometres.
const MIN_CURVATURE: f64 = 1e-3;

/// A tangent point is handed to the neighbouring node once it lies this far beyond the
/// half-way point between the two (a fraction of the segment): hysteresis against
/// ping-pong between two nearly equal arcs.
const HANDOVER: f64 = 0.05;

/// Contact sets remembered to detect a cycle of the active-set iteration.
const CYCLE_MEMORY: usize = 40;

/// A cycle is looked for only once the Newton step is this small (relative): the shape has
/// settled and only the contact set keeps changing.
const CYCLE_STEP: f64 = 1e-3;

/// Foundation lengths `(EI/k)^¼` of the penalty phases, as fractions of the rod length;
/// the last is replaced by three segments when that is longer.
const PENALTY_STAGES: [f64; 3] = [0.1, 0.03, 0.006];

struct Solve<'a> {
    mesh: &'a Mesh,
    ground: Option<&'a ObstacleProfile>,
    gauge: Option<f64>,
    opts: &'a ElasticaOptions,
    state: State,
    nodes: Vec<Node>,
    angles: Vec<NodeAngle>,
    at: GroundAt,
    x: Vec<f64>,
    gap_tol: f64,
    /// How many nodes an edge of a contact zone may release at once (doubles while zones
    /// keep shrinking, resets when a release overshoots).
    boost: usize,
    /// Newton iterations done.
    iterations: usize,
}

/// A warm start's rod length may differ from the problem's by this fraction (round-off).
const WARM_LENGTH_MATCH: f64 = 1e-12;

/// A node is caught by the ground when it lies deeper than this fraction of the rod length
/// below it (round-off of the heights is not a penetration).
const GAP_TOLERANCE: f64 = 1e-11;

/// A penalty stage is over when its spring set no longer changes and the step is below this.
const PENALTY_SETTLED_STEP: f64 = 1e-6;

/// Convergence is predicted from Newton's quadratic rate only once the step is within this
/// factor of the tolerance …
const NEAR_TOLERANCE: f64 = 1e3;
/// … and shrank by more than this factor in one iteration (the quadratic regime).
const QUADRATIC_DROP: f64 = 1e-2;

/// A rod on one contact rolls off when its centre of mass lies beyond the radius of
/// curvature there by more than this relative margin (round-off of a balanced rod is not).
const ROLL_MARGIN: f64 = 1e-9;

/// Solves `problem` on `mesh` (`gauge`: nothing but the gauge orients the rod), from `warm`
/// if it is a usable start, else as `cold` says; `small`, the small-slope solution of
/// `problem` if the caller has one (else it is solved here when a start needs it).
pub(crate) fn solve(
    problem: &ShapeProblem,
    mesh: &Mesh,
    gauge: bool,
    opts: &ElasticaOptions,
    (warm, small): (Option<&ElasticaShape>, Option<&Shape>),
    cold: ColdStart,
) -> Result<ElasticaShape> {
    let ground = problem.ground.as_ref();
    let length = mesh.s[mesh.nodes() - 1];
    let mut angles = vec![NodeAngle::Free; mesh.nodes()];
    for sp in &mesh.supports {
        if let Some(a) = sp.angle {
            angles[sp.node] = NodeAngle::Clamped(a);
        }
    }
    // A shape lying flat on the ground carries no information about where the new one lifts
    // off (every contact would have to be released one by one): the small-slope start is the
    // better guess then.
    let warm = warm.filter(|w| {
        w.s.len() >= 2
            && (w.length - length).abs() <= WARM_LENGTH_MATCH * length
            && !(ground.is_some() && w.status.iter().all(|st| *st == NodeStatus::Contact))
    });
    // The small-slope shape checks a warm start's contacts and is the small-slope start;
    // solved once, here, when the caller has none.
    let needs_small = ground.is_some() && (warm.is_some() || cold == ColdStart::SmallSlope);
    let own = match small {
        None if needs_small => ShapeSolver::new(SolverOptions::default()).and_then(|mut s| s.solve(problem)).ok(),
        _ => None,
    };
    let small = small.or(own.as_ref());
    // A start that fails (a singular first step, no convergence) hands over to the next,
    // more robust one; the iterations of every attempt are counted.
    let mut spent = 0;
    let mut failure = None;
    for start in plan(warm.is_some(), ground.is_some(), cold) {
        let mut sv = Solve::new(mesh, ground, gauge, opts, angles.clone());
        if !sv.begin(start, warm, small) {
            continue;
        }
        let remaining = opts.max_iterations.saturating_sub(spent);
        if remaining == 0 {
            break;
        }
        let result = sv.run(start == Start::Flat && ground.is_some(), start.budget(remaining));
        spent += sv.iterations;
        let result = result.and_then(|()| match sv.instability() {
            Some(why) => Err(Error::NonConvergence(format!("elastica converged to an unstable equilibrium: {why}"))),
            None => Ok(()),
        });
        match result {
            Ok(()) => return Ok(sv.into_shape(spent, start == Start::Warm)),
            Err(e) => {
                tracing::debug!(?start, iterations = sv.iterations, error = %e, "elastica start failed");
                failure = Some(e)
            }
        }
    }
    Err(failure.unwrap_or_else(|| Error::NonConvergence("elastica: no start available".into())))
}

/// The buffers and memory of one [`Solve::run`].
struct Iteration {
    /// Spring stiffnesses of the penalty stages (empty without a penalty phase).
    stages: Vec<f64>,
    /// The current penalty stage (`stages.len()` once the exact phase began).
    stage: usize,
    rows: Vec<NodeRow>,
    ws: Workspace,
    step: Step,
    /// The last step's size (relative).
    last: f64,
    /// The step before, while the iteration converges undamped with a settled contact set.
    prev: Option<f64>,
    /// Recent contact sets, to detect a cycle of the active set.
    history: Vec<Vec<Node>>,
    /// The contact set is frozen (a cycle was broken).
    frozen: bool,
}

impl<'a> Solve<'a> {
    /// The height row of every node: free, held on the ground or a support, or on a penalty
    /// spring of `stiffness` per unit length.
    fn rows(&self, rows: &mut Vec<NodeRow>, stiffness: f64) {
        let m = self.mesh;
        rows.clear();
        for j in 0..m.nodes() {
            rows.push(match self.nodes[j] {
                Node::Free | Node::Vertex => NodeRow::Free,
                Node::Hard => NodeRow::Held(self.at.height[j]),
                Node::Spring => {
                    let hl = if j > 0 { m.elements[j - 1].h } else { 0.0 };
                    let hr = if j < m.elements.len() { m.elements[j].h } else { 0.0 };
                    NodeRow::Spring { k: stiffness * 0.5 * (hl + hr), ground: self.at.height[j] }
                }
                Node::Support => NodeRow::Free,
            });
        }
        for sp in &m.supports {
            rows[sp.node] = NodeRow::Held(sp.height);
        }
        if self.gauge.is_some() {
            rows[0] = NodeRow::Held(0.0);
        }
    }

    /// A solve of `mesh` starting nowhere yet: every node free, the given node angles.
    fn new(
        mesh: &'a Mesh,
        ground: Option<&'a ObstacleProfile>,
        gauge: bool,
        opts: &'a ElasticaOptions,
        angles: Vec<NodeAngle>,
    ) -> Self {
        let n = mesh.nodes();
        Solve {
            mesh,
            ground,
            // The back end's tangent horizontal: the first midpoint is κ h/2 further round.
            gauge: gauge.then(|| 0.5 * mesh.elements[0].curvature * mesh.elements[0].h),
            opts,
            state: State::default(),
            nodes: vec![Node::Free; n],
            angles,
            at: GroundAt { height: vec![0.0; n], angle: vec![0.0; n] },
            x: vec![0.0; n],
            gap_tol: GAP_TOLERANCE * mesh.s[n - 1],
            boost: 1,
            iterations: 0,
        }
    }

    /// Sets up the iterate of `start` (`small`: the small-slope solution, if solved); false
    /// when that start does not apply (a warm start whose contacts are implausible, no
    /// small-slope solution).
    fn begin(&mut self, start: Start, warm: Option<&ElasticaShape>, small: Option<&Shape>) -> bool {
        match (start, warm) {
            (Start::Warm, Some(w)) => {
                self.start_warm(w);
                self.warm_contacts_plausible(small)
            }
            (Start::Warm, None) => false,
            (Start::SmallSlope, _) => {
                self.start_flat();
                small.is_some_and(|shape| self.start_small_slope(shape))
            }
            (Start::Flat, _) => {
                self.start_flat();
                true
            }
        }
    }

    /// The converged solve as a shape, after `iterations` in all.
    fn into_shape(self, iterations: usize, warm: bool) -> ElasticaShape {
        let status: Vec<NodeStatus> = self
            .nodes
            .iter()
            .map(|v| match v {
                Node::Hard | Node::Spring => NodeStatus::Contact,
                Node::Vertex => NodeStatus::Vertex,
                Node::Support => NodeStatus::Support,
                Node::Free => NodeStatus::Free,
            })
            .collect();
        let solution = shape::Converged {
            state: self.state,
            status,
            angles: &self.angles,
            ground: &self.at,
            x: self.x,
            iterations,
            warm,
        };
        shape::assemble(self.mesh, solution)
    }

    /// Newton iterations until the contact state is settled and the step is below the
    /// tolerance.
    fn run(&mut self, penalty: bool, budget: usize) -> Result<()> {
        let mut run = Iteration {
            stages: self.penalty_stages(penalty),
            stage: 0,
            rows: Vec::new(),
            ws: Workspace::default(),
            step: Step::default(),
            last: f64::INFINITY,
            prev: None,
            history: Vec::new(),
            frozen: false,
        };
        for it in 1..=budget {
            self.iterations = it;
            if self.iterate(it, &mut run)? {
                return Ok(());
            }
        }
        Err(Error::NonConvergence(format!(
            "elastica: no convergence in {budget} iterations (last step {:.3e}, tolerance {:.1e})",
            run.last, self.opts.tolerance
        )))
    }

    /// Spring stiffnesses of the penalty stages: foundation lengths [`PENALTY_STAGES`] of
    /// the rod, at least three of its longest segments. None without a penalty phase.
    fn penalty_stages(&self, penalty: bool) -> Vec<f64> {
        if !penalty {
            return vec![];
        }
        let m = self.mesh;
        let length = m.s[m.nodes() - 1];
        let ei_max = m.elements.iter().fold(0.0f64, |a, e| a.max(e.stiffness));
        let h_max = m.elements.iter().fold(0.0f64, |a, e| a.max(e.h));
        PENALTY_STAGES.iter().map(|f| ei_max / (f * length).max(3.0 * h_max).powi(4)).collect()
    }

    /// Newton iteration `it`: one damped step, then the contact update. True once converged.
    fn iterate(&mut self, it: usize, run: &mut Iteration) -> Result<bool> {
        let penalty = run.stages.get(run.stage).copied();
        self.rows(&mut run.rows, penalty.unwrap_or(0.0));
        let at = Linearization {
            mesh: self.mesh,
            state: &self.state,
            rows: &run.rows,
            angles: &self.angles,
            gauge: self.gauge,
            ground: &self.at,
        };
        newton_step(&at, &mut run.ws, &mut run.step).map_err(|e| {
            Error::NoEquilibrium(format!(
                "elastica Newton matrix singular at unknown {} (iteration {it}): a rigid motion is held by nothing (a \
                 single pin, no contact), or the contact set is degenerate",
                e.0
            ))
        })?;
        let alpha = self.take_step(&run.step, it, &mut run.last)?;
        let last = run.last;
        self.horizontal();
        let changed = if penalty.is_some() {
            self.update_springs()
        } else if run.frozen {
            false
        } else {
            let changed = self.update_contacts();
            if changed && last <= CYCLE_STEP {
                run.frozen = self.break_cycle(&mut run.history);
            }
            changed
        };
        if tracing::enabled!(tracing::Level::TRACE) {
            self.trace_iteration(it, penalty, alpha, last, changed);
        }
        if penalty.is_some() {
            if !changed && last <= PENALTY_SETTLED_STEP {
                self.next_penalty_stage(run);
            }
        } else if !changed && alpha == 1.0 {
            if self.converged(last, run.prev) {
                return Ok(true);
            }
            run.prev = Some(last);
            return Ok(false);
        }
        run.prev = None;
        Ok(false)
    }

    /// Applies `step`, scaled down to at most [`MAX_ANGLE_STEP`]; writes its relative size to
    /// `last` and returns the scale. Errors if the iterate is no longer finite.
    fn take_step(&mut self, step: &Step, it: usize, last: &mut f64) -> Result<f64> {
        let length = self.mesh.s[self.mesh.nodes() - 1];
        let dmax = step.theta.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let alpha = if dmax > MAX_ANGLE_STEP { MAX_ANGLE_STEP / dmax } else { 1.0 };
        let st = &mut self.state;
        for e in 0..st.theta.len() {
            st.theta[e] += alpha * step.theta[e];
            st.shear[e] += alpha * step.shear[e];
        }
        for j in 0..st.y.len() {
            st.y[j] += alpha * step.y[j];
            if let Some(mu) = st.vertex[j].as_mut() {
                *mu += alpha * step.vertex[j];
            }
        }
        let finite = st.theta.iter().chain(&st.y).chain(&st.shear).all(|v| v.is_finite());
        if !finite {
            return Err(Error::NonConvergence(format!("elastica iterate not finite at iteration {it}")));
        }
        let ymax = step.y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        *last = alpha * dmax.max(ymax / length);
        Ok(alpha)
    }

    /// The next penalty stage; after the last, the springs become hard contacts and the
    /// exact phase begins.
    fn next_penalty_stage(&mut self, run: &mut Iteration) {
        run.stage += 1;
        if run.stage == run.stages.len() {
            for v in self.nodes.iter_mut() {
                if *v == Node::Spring {
                    *v = Node::Hard;
                }
            }
            self.update_contacts();
        }
    }

    /// Converged when the step `last` is below the tolerance, or when it is small and
    /// Newton's quadratic rate predicts the next one is: `δ_{k+1} ≈ δ_k³ / δ_{k−1}²` from the
    /// step before, `prev`.
    fn converged(&self, last: f64, prev: Option<f64>) -> bool {
        let tolerance = self.opts.tolerance;
        let small = last <= NEAR_TOLERANCE * tolerance;
        let predicted = prev.filter(|&p| small && last < QUADRATIC_DROP * p).map(|p| last * (last / p).powi(2));
        last <= tolerance || predicted.is_some_and(|p| p <= tolerance)
    }

    /// Detects a cycle of the active-set iteration (a contact set seen in the last few
    /// iterations comes back) and breaks it: a contact zone shorter than an element has no
    /// exact representation on the mesh, and the iteration then circles between a two-node
    /// zone, a one-node zone and a tangent point. The member of the cycle with the most
    /// contact nodes is kept (no penetration; its pulls are tiny, the zone being that short)
    /// and the contact set is frozen. Returns whether it froze.
    fn break_cycle(&mut self, history: &mut Vec<Vec<Node>>) -> bool {
        history.push(self.nodes.clone());
        if history.len() > CYCLE_MEMORY {
            history.remove(0);
        }
        // A set seen three times is a cycle (twice can be a detour the iteration recovers from).
        let seen: Vec<usize> = (0..history.len()).filter(|&k| history[k] == self.nodes).collect();
        if seen.len() < 3 {
            return false;
        }
        let first = seen[seen.len() - 2];
        let count = |nodes: &[Node]| nodes.iter().filter(|v| matches!(v, Node::Hard | Node::Vertex)).count();
        let best = history[first..].iter().max_by_key(|h| count(h)).cloned().unwrap_or_else(|| self.nodes.clone());
        for (j, v) in best.iter().enumerate() {
            self.state.vertex[j] = match v {
                Node::Vertex => Some(self.state.vertex[j].unwrap_or(0.0)),
                _ => None,
            };
        }
        self.nodes = best;
        tracing::debug!(states = history.len() - 1 - first, "elastica: active-set cycle, contact set frozen");
        true
    }

    /// One iteration as a `tracing` trace event: the step and the contact runs.
    fn trace_iteration(&self, it: usize, penalty: Option<f64>, alpha: f64, last: f64, changed: bool) {
        let runs = |want: &dyn Fn(Node) -> bool| {
            let mut out: Vec<(usize, usize)> = Vec::new();
            for (j, v) in self.nodes.iter().enumerate() {
                if want(*v) {
                    match out.last_mut() {
                        Some(r) if r.1 + 1 == j => r.1 = j,
                        _ => out.push((j, j)),
                    }
                }
            }
            out
        };
        tracing::trace!(
            iteration = it,
            ?penalty,
            alpha,
            step = last,
            changed,
            held = ?runs(&|v| matches!(v, Node::Hard | Node::Spring)),
            vertex = ?runs(&|v| v == Node::Vertex),
            "elastica iteration"
        );
    }

    /// Penalty phase: springs on the penetrating nodes. Returns true if the set changed.
    fn update_springs(&mut self) -> bool {
        let mut changed = false;
        let mut any = false;
        for j in 0..self.nodes.len() {
            if self.nodes[j] == Node::Support {
                any = true;
                continue;
            }
            let want = self.state.y[j] - self.at.height[j] < 0.0;
            if want != (self.nodes[j] == Node::Spring) {
                changed = true;
                self.nodes[j] = if want { Node::Spring } else { Node::Free };
            }
            any |= want;
        }
        if !any {
            let j = self.lowest_node();
            self.nodes[j] = Node::Spring;
            changed = true;
        }
        changed
    }

    fn lowest_node(&self) -> usize {
        let gap = |j: usize| self.state.y[j] - self.at.height[j];
        (0..self.nodes.len())
            .filter(|&j| self.nodes[j] != Node::Support)
            .min_by(|&a, &b| gap(a).total_cmp(&gap(b)))
            .unwrap_or(0)
    }

    /// A converged equilibrium the rod would roll off: resting on a single contact with its
    /// centre of mass above the centre of curvature there (a rigid rolling mode lowers the
    /// energy), e.g. balanced on one tip. `None` when it holds, or when supports or the
    /// gauge orient the rod. A necessary condition of stability, not a full second-order
    /// test (flexible modes are not examined).
    fn instability(&self) -> Option<String> {
        let m = self.mesh;
        let n = m.nodes();
        if self.ground.is_none() || !m.supports.is_empty() {
            return None;
        }
        let on = |j: usize| matches!(self.nodes[j], Node::Hard | Node::Vertex);
        let groups = (0..n).filter(|&j| on(j) && (j == 0 || !on(j - 1))).count();
        if groups != 1 {
            return None;
        }
        let j = (0..n).find(|&j| on(j)).unwrap();
        if j + 1 < n && on(j + 1) {
            return None; // a flat zone
        }
        let (mut w, mut wy) = (0.0, 0.0);
        for i in 0..n {
            let f = m.nodal_weight(i) + m.force[i];
            w += f;
            wy += f * self.state.y[i];
        }
        if !(w > 0.0) {
            return None;
        }
        let height = wy / w - self.at.height[j];
        let curvature = if j == 0 || j + 1 == n {
            f64::INFINITY // a tip: a corner
        } else {
            let nd = &m.dual[j];
            let th = [self.state.theta[j - 1], self.state.theta[j]];
            let (kl, kr) = super::element::side_curvatures(nd, th);
            let alpha = super::element::tangent(nd, th).v - self.at.angle[j];
            if alpha > 0.0 {
                kl.v
            } else {
                kr.v
            }
        };
        (height * curvature > 1.0 + ROLL_MARGIN).then(|| {
            format!(
                "resting on one point (s = {:.4} m) with the centre of mass {:.3e} m above it, beyond the radius of \
                 curvature there",
                m.s[j], height
            )
        })
    }

    /// Discrete curvature at interior node `j` (1/m).
    fn curvature(&self, j: usize) -> f64 {
        (self.state.theta[j] - self.state.theta[j - 1]) / self.mesh.dual[j].length
    }

    /// The arc vertex of interior node `j`: `(offset δ from the node, gap at the vertex)`.
    fn vertex_of(&self, j: usize) -> Option<(f64, f64)> {
        let m = self.mesh;
        if j == 0 || j + 1 >= m.nodes() || self.nodes[j] == Node::Support {
            return None;
        }
        let nd = &m.dual[j];
        let th = [self.state.theta[j - 1], self.state.theta[j]];
        vertex(nd, th, self.at.angle[j], MIN_CURVATURE).map(|(d, g)| (d, self.state.y[j] - self.at.height[j] + g.v))
    }
}
