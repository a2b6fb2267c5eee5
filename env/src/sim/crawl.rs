//! The crawl simulator: the robot on the floor, driven through voltage states in
//! quasi-static sub-steps, each re-solving the shape, anchoring by friction and checking the
//! roof.
//!
//! Positions are world x of the back end (s = 0); every point of the body is at
//! `x_back + X(s)`. At each sub-step the shape moves from the previous solution to the new
//! one; contacts of both (each with half its weight, a trapezoid rule in time) vote through
//! their friction for the rigid shift that keeps the median contact stuck
//! ([`super::anchoring`]). Where the contact that sticks switches inside a sub-step (the
//! weights of its start and of its end make different contacts stick), the trapezoid blend
//! of the two motions is off by up to their difference, and the error would shrink only
//! linearly with the step: such a sub-step is bisected until the two ends agree within
//! 1 µm (at most ten times), so a few sub-steps per phase give the displacement of many.
//! The sub-steps are fixed (`substeps` per phase, [`PhaseSteps::Fixed`], the default) or
//! chosen by an error estimate ([`PhaseSteps::Adaptive`]: each step checked against its two
//! halves and halved where they disagree). Under a roof, the exact clearance of the new shape is checked
//! ([`super::clearance`]). The roof is a constraint to respect, not an obstacle the robot
//! pushes against: a collision is reported, not simulated.

use super::anchoring::{anchor, move_atoms, switch_jump, Anchor, Atom, SAME_MOTION};
use super::clearance::shape_clearance;
use super::cycle_memory::{CycleMemory, Move, Slot, Stamp};
use super::exact_clearance::exact_clearance;
use super::fidelity::{solve_exact_or_fall_back, CrawlShape, Fidelity, CRAWL_ELASTICA_SEGMENTS};
use super::gait::Gait;
use super::roof::{Clearance, Roof, RoofLoss};
use crate::beam::contact::ContactLoad;
use crate::beam::{Shape, ShapeProblem, SolveStats, SolverOptions};
use crate::effects::EffectStack;
use crate::elastica::{ElasticaOptions, ElasticaShape};
use crate::error::{Error, Result};
use crate::robot::{FrictionZone, Robot};
use crate::sim::voltage_path::PathSolver;

pub use super::report::{CrawlCounters, CycleReport, PhaseReport, StepRecord};
pub use state::CrawlerState;

mod adaptive;
mod fixed;
mod state;

/// A sub-step inside which the contact that sticks switches is bisected while the shifts
/// its two ends' contact weights would choose differ by more than this (m): the error of a
/// switching move is at most that difference.
const SWITCH_TOLERANCE: f64 = 1e-6;
/// Bisections of one sub-step at most (down to 2⁻¹⁰ of it).
const MAX_REFINEMENT: u32 = 10;
/// Midpoints solved in one sub-step at most, however many switches it holds (bounds the
/// cost of a step and the memory of the cross-cycle cache; 3 000 random-voltage cycles
/// needed 23 at most).
const MAX_SPLITS: usize = 32;
/// A restored shape belongs to the robot when its length matches to this fraction.
const LENGTH_MATCH: f64 = 1e-9;

/// How a phase's voltage ramp is divided into steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhaseSteps {
    /// [`CrawlOptions::substeps`] equal sub-steps, each bisected where the contact that
    /// sticks switches inside it.
    Fixed,
    /// Steps chosen along the ramp by an error estimate (step doubling): a step is
    /// accepted when its shift and the sum of its two halves' shifts agree within
    /// `tolerance` (m), no half switches its sticking contact and, under a roof, the
    /// clearance of the midpoint is the mean of its ends' within a micrometre; otherwise it is
    /// halved. The cost of a phase grows with the events in it.
    Adaptive {
        /// Largest accepted difference between a step's shift and its halves' (m).
        tolerance: f64,
    },
}

impl PhaseSteps {
    /// The default adaptive setting.
    pub const ADAPTIVE: PhaseSteps = PhaseSteps::Adaptive { tolerance: adaptive::DEFAULT_TOLERANCE };
}

/// Settings of the simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrawlOptions {
    /// How each phase is divided into steps.
    pub phase_steps: PhaseSteps,
    /// Sub-steps per phase (≥ 1) with [`PhaseSteps::Fixed`]: contact and anchoring are
    /// re-evaluated at each.
    pub substeps: usize,
    /// Near-tie share of the friction weight for the ambiguity flag.
    pub tie: f64,
    /// Shape-solver settings (small-slope).
    pub solver: SolverOptions,
    /// Which shape model the crawl runs on (see [`Fidelity`]).
    pub fidelity: Fidelity,
    /// Settings of the exact (elastica) solves ([`CRAWL_ELASTICA_SEGMENTS`] elements by
    /// default).
    pub elastica: ElasticaOptions,
}

impl Default for CrawlOptions {
    fn default() -> Self {
        Self {
            phase_steps: PhaseSteps::Fixed,
            substeps: 8,
            tie: 0.05,
            solver: SolverOptions::default(),
            fidelity: Fidelity::default(),
            elastica: ElasticaOptions { segments: CRAWL_ELASTICA_SEGMENTS, ..ElasticaOptions::default() },
        }
    }
}

/// The simulator: one robot, its current shape and position.
#[derive(Clone, Debug)]
pub struct Crawler {
    robot: Robot,
    options: CrawlOptions,
    path: PathSolver,
    problem: ShapeProblem,
    /// The problem of a hand-over counterpart (see [`Crawler::anchor_move`]).
    other_problem: ShapeProblem,
    shape: CrawlShape,
    voltages: Vec<f64>,
    back_x: f64,
    loads: Vec<ContactLoad>,
    atoms: Vec<Atom>,
    /// The last cycle's solves and moves: the next cycle's solve at the same place starts
    /// from its counterpart when that is closer than the current state (whenever the gait
    /// repeats with similar voltages), and a repeated move is taken as it is.
    memory: CycleMemory,
    /// The stored shape the current shape is, if it is one.
    here: Option<Stamp>,
    /// Physical effects acting on the robot (none: the plain model).
    effects: EffectStack,
    /// Shape buffers of sub-step ends and midpoints (reused).
    spare: Vec<CrawlShape>,
    /// Scratch of [`switch_jump`].
    one_end: Vec<Atom>,
    /// Solves and samples so far.
    counters: CrawlCounters,
}

impl Crawler {
    /// A crawler with the robot lying flat (0 V) with its back end at `back_x`.
    pub fn new(robot: Robot, options: CrawlOptions, back_x: f64) -> Result<Self> {
        if options.substeps == 0 {
            return Err(Error::invalid("crawl substeps", "must be at least 1"));
        }
        if let PhaseSteps::Adaptive { tolerance } = options.phase_steps {
            if !(tolerance.is_finite() && tolerance > 0.0) {
                return Err(Error::invalid("crawl phase tolerance", format!("{tolerance} m must be positive")));
            }
        }
        if !(options.tie >= 0.0 && options.tie < 0.5) {
            return Err(Error::invalid("crawl tie", format!("{} must be in [0, 0.5)", options.tie)));
        }
        let zeros = vec![0.0; robot.actuator_count()];
        let problem = robot.problem(&zeros)?;
        let mut path = PathSolver::new(&robot, options.solver)?;
        options.elastica.validate()?;
        let small = path.solver_mut().solve(&problem)?;
        let mut c = Self {
            robot,
            options,
            path,
            other_problem: problem.clone(),
            problem,
            shape: CrawlShape { small, exact: None, slope: 0.0 },
            voltages: zeros,
            back_x: 0.0,
            loads: Vec::new(),
            atoms: Vec::new(),
            memory: CycleMemory::default(),
            here: None,
            effects: EffectStack::default(),
            spare: Vec::new(),
            one_end: Vec::new(),
            counters: CrawlCounters::default(),
        };
        c.reset(back_x, None)?;
        Ok(c)
    }

    /// The physical effects acting on the robot.
    pub fn effects(&self) -> &EffectStack {
        &self.effects
    }

    /// Lets `effects` act on the robot from the next solve on (the caller checks that they
    /// need nothing the simulator lacks, e.g. with [`crate::rl::EffectsOption`]). The
    /// last cycle's shapes are forgotten: they belong to other physics. Call
    /// [`Crawler::reset`] next for a consistent state.
    pub fn set_effects(&mut self, effects: EffectStack) {
        self.effects = effects;
        self.memory.clear();
        self.here = None;
    }

    /// Puts the robot at `back_x` in the state `voltages` (flat if `None`), solved from scratch.
    pub fn reset(&mut self, back_x: f64, voltages: Option<&[f64]>) -> Result<()> {
        crate::error::finite("crawl back-end position", back_x)?;
        let v: Vec<f64> = match voltages {
            Some(v) => v.to_vec(),
            None => vec![0.0; self.robot.actuator_count()],
        };
        self.effects.build(&self.robot, &v, &mut self.problem)?;
        self.path.solver_mut().solve_cold_into(&self.problem, &mut self.shape.small)?;
        self.shape.exact = if self.options.fidelity.solves_exactly(self.shape.small.max_slope()) {
            self.count_exact(solve_exact_or_fall_back(&self.problem, &self.options.elastica, None, &self.shape.small)?)
        } else {
            None
        };
        self.shape.find_slope();
        self.voltages = v;
        self.back_x = back_x;
        self.here = None;
        Ok(())
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The simulator settings.
    pub fn options(&self) -> &CrawlOptions {
        &self.options
    }

    /// What the simulator has cost so far (solves, factorisations, samples).
    pub fn counters(&self) -> CrawlCounters {
        CrawlCounters { factorizations: self.path.solver().factorizations(), ..self.counters }
    }

    /// The current small-slope shape (always solved; at `fidelity = "exact"` or above the
    /// `auto` threshold the crawl uses the exact one, see [`Crawler::crawl_shape`]).
    pub fn shape(&self) -> &Shape {
        &self.shape.small
    }

    /// The current shape with its exact counterpart, if solved.
    pub fn crawl_shape(&self) -> &CrawlShape {
        &self.shape
    }

    /// The current voltages.
    pub fn voltages(&self) -> &[f64] {
        &self.voltages
    }

    /// World x of the back end (m).
    pub fn back_x(&self) -> f64 {
        self.back_x
    }

    /// World x of the front end (m).
    pub fn front_x(&self) -> f64 {
        self.back_x + self.shape.span()
    }

    /// The top-surface clearance of the current shape under `roof`.
    pub fn clearance(&self, roof: &Roof, loss: &RoofLoss) -> Clearance {
        match &self.shape.exact {
            Some(e) => exact_clearance(e, self.back_x, self.robot.thickness(), roof, loss),
            None => shape_clearance(&self.shape.small, self.back_x, self.robot.thickness(), roof, loss),
        }
    }

    /// Ramps the voltages from the current state to `target` in `substeps` sub-steps
    /// (the options' [`PhaseSteps`] when `None`), calling `on_step` with the record and the
    /// new small-slope shape after each. A sub-step inside which the contact that sticks
    /// switches is bisected (down to 2⁻¹⁰ of it), so `on_step` may see more records than
    /// sub-steps.
    pub fn move_to(
        &mut self,
        target: &[f64],
        substeps: Option<usize>,
        roof: Option<(&Roof, &RoofLoss)>,
        phase: usize,
        mut on_step: impl FnMut(&StepRecord, &Shape),
    ) -> Result<PhaseReport> {
        self.move_to_shapes(target, substeps, roof, phase, |r, s| on_step(r, &s.small))
    }

    /// [`Crawler::move_to`], calling `on_step` with the record and the new [`CrawlShape`]
    /// (its exact shape too, when solved).
    pub fn move_to_shapes(
        &mut self,
        target: &[f64],
        substeps: Option<usize>,
        roof: Option<(&Roof, &RoofLoss)>,
        phase: usize,
        mut on_step: impl FnMut(&StepRecord, &CrawlShape),
    ) -> Result<PhaseReport> {
        self.robot.check_voltages(target)?;
        let mut ramp = Ramp {
            start: self.voltages.clone(),
            target: target.to_vec(),
            phase,
            roof,
            substep: 0,
            slot: (0, 0),
            delta: None,
        };
        let (back0, front0) = (self.back_x, self.front_x());
        let mut report = PhaseReport::default();
        match (substeps, self.options.phase_steps) {
            (None, PhaseSteps::Adaptive { tolerance }) => {
                self.ramp_adaptively(&mut ramp, tolerance, &mut report, &mut on_step)?
            }
            _ => self.ramp_in_substeps(
                &mut ramp,
                substeps.unwrap_or(self.options.substeps).max(1),
                &mut report,
                &mut on_step,
            )?,
        }
        report.back = self.back_x - back0;
        report.front = self.front_x() - front0;
        Ok(report)
    }

    /// How the move from the current state to `end` (solved at `end_voltages`, stored as
    /// `end_stamp`) goes: as remembered when the memory holds this very move, else anchored
    /// now (and remembered).
    fn anchored(&mut self, end: &CrawlShape, end_stamp: Option<Stamp>, end_voltages: &[f64]) -> Result<Anchoring> {
        if let Some(m) = self.memory.recall(self.here, end_stamp) {
            return Ok(Anchoring { anchor: m.anchor, switch: m.switch, zone: m.zone });
        }
        let (anchor, switch) = self.anchor_move(end, end_voltages)?;
        let zone = self.anchored_zone(anchor.shift);
        if let (Some(from), Some(to)) = (self.here, end_stamp) {
            self.memory.remember(to, Move { from, anchor, switch, zone });
        }
        Ok(Anchoring { anchor, switch, zone })
    }

    /// Commits the move `went` to `end`, the shape at ramp fraction `fraction`: shifts the
    /// robot, takes the shape, reports the sub-step (with its clearance under the roof:
    /// `known` when the caller found it already at the same place) and calls `on_step`.
    #[allow(clippy::too_many_arguments)]
    fn commit(
        &mut self,
        ramp: &Ramp<'_>,
        fraction: f64,
        (end, end_stamp): (&mut CrawlShape, Option<Stamp>),
        went: Anchoring,
        known: Option<Clearance>,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) {
        let (step, zone) = (went.anchor, went.zone);
        self.here = end_stamp;
        let v = ramp.at(fraction);
        self.back_x += step.shift;
        std::mem::swap(&mut self.shape, end);
        self.voltages.clone_from(&v);
        if report.anchors.last() != Some(&zone) {
            report.anchors.push(zone);
        }
        report.ambiguous |= step.ambiguous;
        report.ambiguity += step.spread;
        let (max_slope, fidelity) = (self.shape.max_slope(), self.shape.fidelity());
        report.note_slope(max_slope, fidelity);
        let clearance = known.or_else(|| ramp.roof.map(|(r, l)| self.clearance(r, l)));
        if let Some(c) = clearance {
            if c.delta_max.is_finite() {
                report.worst_delta = Some(report.worst_delta.map_or(c.delta_max, |w: f64| w.max(c.delta_max)));
            }
            report.collided |= c.collided;
        }
        let record = StepRecord {
            phase: ramp.phase,
            substep: ramp.substep,
            fraction,
            voltages: v,
            back_x: self.back_x,
            front_x: self.front_x(),
            shift: step.shift,
            anchored: zone,
            ambiguous: step.ambiguous,
            clearance,
            max_slope,
            fidelity,
        };
        self.counters.samples += 1;
        on_step(&record, &self.shape);
    }

    /// One gait cycle from the current state (normally the gait's first state), calling
    /// `on_step` with each record and the new small-slope shape.
    pub fn run_cycle(
        &mut self,
        gait: &Gait,
        roof: Option<(&Roof, &RoofLoss)>,
        mut on_step: impl FnMut(&StepRecord, &Shape),
    ) -> Result<CycleReport> {
        self.run_cycle_shapes(gait, roof, |r, s| on_step(r, &s.small))
    }

    /// [`Crawler::run_cycle`], calling `on_step` with the new [`CrawlShape`] (its exact shape
    /// too, when solved).
    pub fn run_cycle_shapes(
        &mut self,
        gait: &Gait,
        roof: Option<(&Roof, &RoofLoss)>,
        mut on_step: impl FnMut(&StepRecord, &CrawlShape),
    ) -> Result<CycleReport> {
        if gait.actuators() != self.robot.actuator_count() {
            return Err(Error::invalid(
                format!("gait '{}'", gait.name),
                format!("addresses {} actuators, the robot has {}", gait.actuators(), self.robot.actuator_count()),
            ));
        }
        let (back0, front0) = (self.back_x, self.front_x());
        let mut report = CycleReport::default();
        for k in 0..gait.phases() {
            let (_, to) = gait.phase(k);
            let p = self.move_to_shapes(to, None, roof, k, &mut on_step)?;
            if p.max_slope > report.max_slope || (p.max_slope == report.max_slope && p.fidelity == Fidelity::Exact) {
                (report.max_slope, report.fidelity) = (p.max_slope, p.fidelity);
            }
            report.ambiguous |= p.ambiguous;
            report.ambiguity += p.ambiguity;
            report.collided |= p.collided;
            if let Some(d) = p.worst_delta {
                report.worst_delta = Some(report.worst_delta.map_or(d, |w: f64| w.max(d)));
            }
            report.phases.push(p);
        }
        report.displacement = self.back_x - back0;
        report.front_displacement = self.front_x() - front0;
        if let (Some(d), Some((_, loss))) = (report.worst_delta, roof) {
            report.worst_loss = Some(loss.loss_of(d));
        }
        Ok(report)
    }

    /// The friction zone of the contacts that stuck in the last sub-step (those moving with
    /// the rigid shift), by the largest friction weight.
    fn anchored_zone(&self, shift: f64) -> FrictionZone {
        let mut weights = [0.0; 3];
        for a in self.atoms.iter().filter(|a| (a.dx + shift).abs() <= SAME_MOTION) {
            let i = match self.robot.friction.zone_at(a.s) {
                FrictionZone::BackFilm => 0,
                FrictionZone::Body => 1,
                FrictionZone::FrontFilm => 2,
            };
            weights[i] += a.weight;
        }
        let best = (0..3).max_by(|&a, &b| weights[a].total_cmp(&weights[b])).unwrap_or(1);
        [FrictionZone::BackFilm, FrictionZone::Body, FrictionZone::FrontFilm][best]
    }

    /// Solves the shape at `v` into `out`, from the current state, and remembers it at
    /// `slot` of the cycle for the next cycle; returns its stamp in the memory. The exact
    /// shape is solved too when the fidelity asks for it, warm from the same start as the
    /// small-slope one.
    fn solve_at(&mut self, v: &[f64], slot: Slot, out: &mut CrawlShape) -> Result<Option<Stamp>> {
        self.counters.solves += 1;
        let distance = |a: &[f64]| a.iter().zip(v).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let cached = self.memory.get(slot).filter(|(cv, _)| distance(cv) < distance(&self.voltages));
        match cached {
            // The same voltages as this solve of the last cycle: the same problem, whose
            // (unique) exact solution is the remembered shape. Take it as it is.
            Some((cv, shape)) if cv == v && !shape.small.stats().approximate => {
                out.clone_from(shape);
                let reused = SolveStats {
                    factorizations: 0,
                    refinements: 0,
                    warm: true,
                    restarted: false,
                    ..shape.small.stats()
                };
                out.small.stats = reused;
                return Ok(self.memory.stamp(slot));
            }
            _ => {
                // The problem is built only here: a shape taken from the memory needs none.
                self.effects.build(&self.robot, v, &mut self.problem)?;
                let (robot, effects) = (&self.robot, &self.effects);
                self.path.solve(
                    &self.problem,
                    |v, p| effects.build(robot, v, p),
                    (&self.voltages, &self.shape.small),
                    cached.map(|(_, shape)| &shape.small),
                    v,
                    &mut out.small,
                )?;
            }
        }
        // Every sub-step asks for the peak (roof clearance, pictures); found now, the
        // remembered copy carries it to the next cycle.
        out.small.peak();
        let small_slope = out.small.max_slope();
        out.exact = if self.options.fidelity.solves_exactly(small_slope) {
            let warm = cached.and_then(|(_, s)| s.exact.as_ref()).or(self.shape.exact.as_ref());
            let solved = solve_exact_or_fall_back(&self.problem, &self.options.elastica, warm, &out.small)?;
            self.count_exact(solved)
        } else {
            None
        };
        out.slope = match &out.exact {
            Some(e) => e.max_angle(),
            None => small_slope,
        };
        Ok(Some(self.memory.store(slot, v, out)))
    }

    /// Anchors the move from the current shape to `new`, solved at `new_voltages` (fills
    /// `self.atoms`). Also returns, when the contact that sticks switches inside the move
    /// (where the trapezoid weights blend two motions), the size of the jump (see
    /// [`switch_jump`]). Both ends are taken in one model: a move between a small-slope and
    /// an exact shape (a crossing of the `auto` threshold) is anchored on the exact model,
    /// with the missing end's exact counterpart solved for it.
    fn anchor_move(&mut self, new: &CrawlShape, new_voltages: &[f64]) -> Result<(Anchor, Option<f64>)> {
        let counterpart = self.exact_counterpart(new, new_voltages)?;
        let pair: (&dyn super::fidelity::Geometry, &dyn super::fidelity::Geometry) =
            match (&self.shape.exact, &new.exact, &counterpart) {
                (None, Some(end), Some(start)) => (start, end),
                (Some(start), None, Some(end)) => (start, end),
                // A counterpart with no exact equilibrium: the move is anchored small-slope.
                (None, Some(_), None) | (Some(_), None, None) => (&self.shape.small, &new.small),
                _ => (self.shape.geometry(), new.geometry()),
            };
        let old_atoms = move_atoms(pair, &self.robot.friction, &mut self.loads, &mut self.atoms);
        let switch = switch_jump(&self.atoms, old_atoms, SAME_MOTION, &mut self.one_end);
        Ok((anchor(&mut self.atoms, self.options.tie, SAME_MOTION), switch))
    }

    /// The exact counterpart of the end of a hand-over move that has none (a move between a
    /// small-slope and an exact shape), warm from the other end; `None` unless the move is one,
    /// or when that end has no exact equilibrium (then the move is anchored small-slope).
    fn exact_counterpart(&mut self, new: &CrawlShape, new_voltages: &[f64]) -> Result<Option<ElasticaShape>> {
        let (voltages, small, near) = match (&self.shape.exact, &new.exact) {
            (None, Some(end)) => (&self.voltages[..], &self.shape.small, end),
            (Some(start), None) => (new_voltages, &new.small, start),
            _ => return Ok(None),
        };
        self.effects.build(&self.robot, voltages, &mut self.other_problem)?;
        let solved = solve_exact_or_fall_back(&self.other_problem, &self.options.elastica, Some(near), small)?;
        Ok(self.count_exact(solved))
    }

    /// Counts an exact solve, and a fall-back to the small-slope shape when it found none.
    fn count_exact(&mut self, solved: Option<ElasticaShape>) -> Option<ElasticaShape> {
        self.counters.exact_solves += 1;
        self.counters.exact_fallbacks += u64::from(solved.is_none());
        solved
    }
}

/// The straight voltage ramp of one phase.
struct Ramp<'a> {
    start: Vec<f64>,
    target: Vec<f64>,
    phase: usize,
    roof: Option<(&'a Roof, &'a RoofLoss)>,
    /// The current sub-step (1-based, as in [`StepRecord::substep`]).
    substep: usize,
    /// The current sub-step's cycle slot and the number of midpoints solved in it so far
    /// (adaptive steps: the phase and the number of solves in it so far).
    slot: (usize, usize),
    /// `Δy_max` of the current state under the roof (adaptive steps; `None` without a roof).
    delta: Option<f64>,
}

/// How a move went: its anchoring, whether its sticking contact switches inside it (the
/// jump, see [`switch_jump`]) and the friction zone that stuck.
#[derive(Clone, Copy, Debug)]
struct Anchoring {
    anchor: Anchor,
    switch: Option<f64>,
    zone: FrictionZone,
}

impl Ramp<'_> {
    /// The voltages at ramp fraction `a` (`start + a·(target − start)`, the target up to
    /// round-off at 1).
    fn at(&self, a: f64) -> Vec<f64> {
        self.start.iter().zip(&self.target).map(|(s, t)| s + a * (t - s)).collect()
    }
}
