//! `RoofCrawl`: crawl a roof course, one gait cycle per step.
//!
//! The robot runs the forward gait of MODEL.md — flat → (V1,0,0,0,0) → (V1,V2,V3,V4,0) →
//! (0,V2,V3,V4,V5) → (0,0,0,0,V5) → flat, each phase ramped in `substeps` sub-steps with
//! contact and friction anchoring re-evaluated at each (bisected where the contact that sticks
//! switches, see [`crate::sim::crawl`]) — with the arch voltages the action sets for that
//! cycle. A taller arch is a longer stride; under a low roof it collides.
//!
//! - **Action**: `Box(−1, 1, (5,), float32)`, the voltages V1…V5 of the cycle, mapped so that
//!   0 is 0 V, +1 the highest and −1 the lowest command voltage (`+500 V` and `−1500 V` for the
//!   default robot); with `action_mode = "gait_fraction"` each entry is instead the fraction
//!   `(a + 1)/2` of the tallest forward arch's voltage of its actuator (see [`ActionMode`]).
//! - **Observation** (float32, every entry bounded): the roof's safety line sampled at
//!   `roof_samples` (24) points from the back end to `lookahead` (0.5) robot lengths ahead of
//!   the front end, as heights above the ground in cm clipped to [0, 3] (3 = no roof); the
//!   previous action (5); the last cycle's displacement (cm, clipped to ±1); the last cycle's
//!   clearance to the safety line, `−Δy_max` (cm, clipped to [−1, 3]; 3 with no roof overhead);
//!   and progress along the course (0 at the start, 1 at the finish).
//! - **Reward**: displacement per cycle and the paper's roof loss, see
//!   [`super::roof_world`]: `d/d₀ − w·max(d,0)/d₀·min(L, L_cap)/L_cap` when clear (`L` the
//!   usable headroom left unused), `−P − Δy_max/L₀` on a collision.
//! - **Termination**: a collision with the safety line at any sub-step of the cycle; the back end
//!   passing the course's finish (success); a failure of the shape solver (`sim_unstable`).
//! - **Truncation**: at `max_episode_steps` (1000 when made with `gymnasium.make`; the
//!   roof_profile heuristic finishes procedural courses in 320 cycles on average). The paper's
//!   step roof is 1.6 m long and the arches that fit under its 0.9 cm part stride about
//!   0.09 cm, so finishing it takes 2 174 cycles of roof_profile (2 833 of roof_aware): pass
//!   `max_episode_steps=3000`.
//! - **Courses**: the seeded procedural generator (default: [`super::roof_world::training_courses`]),
//!   `"open"`, `"paper_step"`, a roof file, or generator settings (option `course`).
//! - **Physics**: the robot file (option `robot`) and physical effects of the library, fixed or
//!   drawn at every reset for domain randomisation (option `effects`, see
//!   [`super::effects_option`]).
//! - **Fidelity** (option `fidelity`): `"small_slope"` (the default), `"exact"` (the
//!   geometrically exact elastica at every sub-step) or `"auto"` (exact where the small-slope
//!   shape's slope reaches [`crate::sim::AUTO_SLOPE_THRESHOLD`]); every step reports its largest
//!   slope and the model of its steepest shape ([`StepOutcome::max_slope`],
//!   [`StepOutcome::fidelity`]; README "Fidelity at large slopes").

use super::action::action_of;
use super::config::EnvConfig;
use super::crawl_world::{simulator_for, CrawlWorld};
use super::observation::{ObservationLayout, ROOF_CLIP_CM};
use super::registry::TaskKind;
use super::roof_world::{tallest_arch, tallest_arch_voltages, training_courses, CourseSource};
use super::snapshot::{check_plant_state, CourseState, TaskState};
use super::task::{StepOutcome, Task};
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::plant::{Plant, PlantState, Ramp};
use crate::render::scene::Scene;
use crate::robot::VoltageLimits;
use crate::sim::course::Course;
use crate::sim::crawl::{Crawler, PhaseReport};
use crate::sim::gait::Gait;
use serde::{Deserialize, Serialize};

/// The `RoofCrawl` task over a plant (the simulator unless built with
/// [`RoofCrawl::with_plant`]).
#[derive(Clone, Debug)]
pub struct RoofCrawl<P: Plant = Crawler> {
    plant: P,
    world: CrawlWorld,
    gait: Gait,
    layout: ObservationLayout,
    /// Where the fields after the roof samples start (`previous_action`, then the scalars).
    layout_after_roof: usize,
    /// The tallest forward arch's voltages (what `gait_fraction` actions scale).
    tallest: Vec<f64>,
    previous_action: Vec<f64>,
    last_displacement: f64,
    last_delta: Option<f64>,
    /// The most arched sample of the last cycle (voltages, back-end x), for pictures.
    arched: (Vec<f64>, f64),
    action_mode: ActionMode,
}

/// What a `RoofCrawl` action means (option `action_mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionMode {
    /// `"voltage"` (default): each entry is a voltage, 0 → 0 V, ±1 → the command limits.
    Voltage,
    /// `"gait_fraction"`: each entry `a` sets the fraction `(a + 1)/2` of the tallest forward
    /// arch's voltage of its actuator (the highest command voltage on the outer four, the
    /// lowest on the middle one): −1 lies flat, +1 is the tallest arch, 0 half of it. Every
    /// action is a forward gait, which is an easy start for exploration.
    GaitFraction,
}

impl ActionMode {
    /// The mode an option names (default `Voltage`).
    pub fn from_option(option: Option<&str>) -> Result<ActionMode> {
        match option {
            None | Some("voltage") => Ok(ActionMode::Voltage),
            Some("gait_fraction") => Ok(ActionMode::GaitFraction),
            Some(other) => {
                Err(Error::invalid("option 'action_mode'", format!("'{other}' is not one of voltage, gait_fraction")))
            }
        }
    }
}

/// The dynamic state of a `RoofCrawl` task (in snapshots).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct RoofCrawlState {
    plant: PlantState,
    course: CourseState,
    previous_action: Vec<f64>,
    last_displacement: f64,
    last_delta: Option<f64>,
    arched: (Vec<f64>, f64),
}

impl RoofCrawl<Crawler> {
    /// A `RoofCrawl` task over the simulator with `config`'s options.
    pub fn new(config: &EnvConfig) -> Result<RoofCrawl> {
        let robot = config.load_robot()?;
        RoofCrawl::with_plant(config, simulator_for(&robot, config)?, tallest_arch(&robot)?)
    }

    /// The simulator.
    pub fn crawler(&self) -> &Crawler {
        &self.plant
    }
}

impl<P: Plant> RoofCrawl<P> {
    /// A `RoofCrawl` task over `plant`, whose tallest forward arch peaks at `reach` (m; what
    /// the reward's unused-headroom term measures against), with `config`'s options (those
    /// of the simulator — `robot`, `substeps`, `tie` — belong to the plant and are ignored).
    pub fn with_plant(config: &EnvConfig, mut plant: P, reach: f64) -> Result<RoofCrawl<P>> {
        config.check_applies_to(TaskKind::RoofCrawl)?;
        let info = plant.info();
        if info.actuators != 5 {
            return Err(Error::invalid(
                format!("plant '{}'", info.name),
                format!("has {} actuators; RoofCrawl's forward gait needs 5", info.actuators),
            ));
        }
        let world = CrawlWorld::new(config, CourseSource::Procedural(training_courses()), (0.25, reach), &mut plant)?;
        let mut layout = ObservationLayout::new();
        world.describe_roof(&mut layout, info.length);
        layout
            .vector("previous_action", 5, (-1.0, 1.0), "action", "the last cycle's action (the voltage mode's units)")
            .scalar("last_displacement_cm", (-1.0, 1.0), "cm", "the last cycle's displacement of the back end")
            .scalar(
                "last_clearance_cm",
                (-1.0, ROOF_CLIP_CM),
                "cm",
                "the last cycle's closest approach to the safety line, −Δy_max (the clip = no roof overhead)",
            )
            .scalar("progress", (0.0, 1.0), "1", "the back end's progress along the course (0 start, 1 finish)");
        let tallest = tallest_arch_voltages(info.actuators, info.limits);
        let layout_after_roof = layout.range("previous_action").start;
        Ok(RoofCrawl {
            plant,
            world,
            gait: Gait::forward(&[0.0; 5])?,
            layout,
            layout_after_roof,
            tallest,
            previous_action: vec![0.0; 5],
            last_displacement: 0.0,
            last_delta: None,
            arched: (vec![0.0; 5], 0.0),
            action_mode: ActionMode::from_option(config.action_mode.as_deref())?,
        })
    }

    /// The current course.
    pub fn current_course(&self) -> &Course {
        &self.world.course
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The arch voltages of an action entry per actuator (V), as the action mode says.
    fn arch_voltages(&self, voltages: &[f64]) -> [f64; 5] {
        let limits = self.plant.info().limits;
        let mut v = [0.0; 5];
        for (k, (dst, &src)) in v.iter_mut().zip(voltages).enumerate() {
            *dst = match self.action_mode {
                ActionMode::Voltage => src,
                // The action's fraction (a + 1)/2 of the tallest forward arch's voltage.
                ActionMode::GaitFraction => self.tallest[k] * 0.5 * (action_of(&limits, src) + 1.0),
            };
        }
        v
    }

    /// Writes the observation of the current state into `obs` (what `reset` and `step`
    /// return; it allocates nothing). Errors if `obs` is shorter than the observation space.
    pub fn observe(&self, obs: &mut [f32]) -> Result<()> {
        if obs.len() < self.layout.space().len() {
            return Err(Error::invalid(
                "RoofCrawl observation buffer",
                format!("has {} entries, the observation {}", obs.len(), self.layout.space().len()),
            ));
        }
        let length = self.plant.info().length;
        let back_x = self.plant.back_x();
        // The fields after the roof's follow each other (see `with_plant`).
        let roof = self.layout_after_roof;
        self.world.observe_roof(back_x, length, &mut obs[..roof])?;
        let rest = &mut obs[roof..roof + 8];
        for (o, a) in rest[..5].iter_mut().zip(&self.previous_action) {
            *o = *a as f32;
        }
        rest[5] = (100.0 * self.last_displacement) as f32;
        rest[6] = self.last_delta.map_or(ROOF_CLIP_CM, |d| (-100.0 * d) as f32);
        rest[7] = self.world.progress(back_x);
        self.layout.space().clamp(obs);
        Ok(())
    }
}

impl<P: Plant> Task for RoofCrawl<P> {
    fn kind(&self) -> TaskKind {
        TaskKind::RoofCrawl
    }

    fn observation_layout(&self) -> &ObservationLayout {
        &self.layout
    }

    fn action_len(&self) -> usize {
        self.plant.info().actuators
    }

    fn voltage_limits(&self) -> VoltageLimits {
        self.plant.info().limits
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) -> Result<()> {
        self.world.start_episode(&mut self.plant, rng)?;
        self.previous_action.iter_mut().for_each(|a| *a = 0.0);
        self.last_displacement = 0.0;
        self.last_delta = None;
        self.arched = (vec![0.0; 5], self.world.course.start_x);
        self.observe(obs)
    }

    fn step(&mut self, voltages: &[f64], obs: &mut [f32]) -> Result<StepOutcome> {
        let limits = self.voltage_limits();
        self.gait.set_forward(&self.arch_voltages(voltages))?;
        let (back0, mut peak, mut collided, mut worst) = (self.plant.back_x(), f64::NEG_INFINITY, false, None);
        let arched = &mut self.arched;
        let mut steepest = PhaseReport::default();
        for k in 0..self.gait.phases() {
            let ramp = Ramp::to(self.gait.phase(k).1).phase(k).under(self.world.roof());
            let report = self.plant.ramp(ramp, &mut |sample| {
                let p = sample.profile.peak().0;
                if p > peak {
                    peak = p;
                    arched.0.clear();
                    arched.0.extend_from_slice(sample.voltages);
                    arched.1 = sample.back_x;
                }
            })?;
            collided |= report.collided;
            if let Some(d) = report.worst_delta {
                worst = Some(worst.map_or(d, |w: f64| w.max(d)));
            }
            steepest.note_slope(report.max_slope, report.fidelity);
        }
        let displacement = self.plant.back_x() - back0;
        for (a, &v) in self.previous_action.iter_mut().zip(voltages) {
            *a = action_of(&limits, v);
        }
        self.last_displacement = displacement;
        self.last_delta = worst;
        let success = self.world.finished(self.plant.back_x());
        self.observe(obs)?;
        Ok(StepOutcome {
            reward: self.world.reward.reward(displacement, worst, peak),
            terminated: collided || success,
            success: success && !collided,
            collided,
            sim_unstable: false,
            displacement,
            delta_max: worst.unwrap_or(f64::NAN),
            shape_error: f64::NAN,
            max_slope: steepest.max_slope,
            fidelity: steepest.fidelity,
        })
    }

    fn course(&self) -> Option<(&Course, f64, f64)> {
        Some((&self.world.course, self.plant.back_x(), self.plant.front_x()))
    }

    fn state(&self) -> Result<TaskState> {
        TaskState::encode(
            TaskKind::RoofCrawl,
            &RoofCrawlState {
                plant: self.plant.snapshot()?,
                course: CourseState::of(&self.world.course),
                previous_action: self.previous_action.clone(),
                last_displacement: self.last_displacement,
                last_delta: self.last_delta,
                arched: self.arched.clone(),
            },
        )
    }

    fn restore(&mut self, state: &TaskState) -> Result<()> {
        let s: RoofCrawlState = state.decode(TaskKind::RoofCrawl)?;
        if s.previous_action.len() != self.previous_action.len() || s.arched.0.len() != self.previous_action.len() {
            return Err(Error::invalid("snapshot", "is of a robot with another actuator count"));
        }
        check_plant_state(&s.plant)?;
        self.plant.restore(&s.plant)?;
        self.world.course = s.course.to_course()?;
        self.previous_action = s.previous_action;
        self.last_displacement = s.last_displacement;
        self.last_delta = s.last_delta;
        self.arched = s.arched;
        Ok(())
    }

    fn scene(&self) -> Scene {
        // The most arched moment of the last cycle, from the plant's model where it has one
        // (only pictures pay for the solve), else the plant's shape now.
        match self.plant.model_profile(&self.arched.0) {
            Some(profile) => self.world.scene("RoofCrawl", &*profile, self.arched.1),
            None => self.world.scene("RoofCrawl", self.plant.profile(), self.plant.back_x()),
        }
    }
}
