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

use super::action::action_of;
use super::config::{count, EnvConfig, TaskKind};
use super::effects_option::EffectsOption;
use super::roof_world::{tallest_arch, training_courses, CourseSource, CrawlReward, RoofView, ROOF_CLIP_CM};
use super::snapshot::{CourseState, TaskState};
use super::spaces::BoxSpace;
use super::task::{StepOutcome, Task};
use crate::beam::Shape;
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::render::robot_scene;
use crate::render::scene::Scene;
use crate::robot::{Robot, VoltageLimits};
use crate::sim::course::Course;
use crate::sim::crawl::{CrawlOptions, Crawler};
use crate::sim::gait::Gait;
use crate::sim::roof::{Roof, RoofLoss};

/// The `RoofCrawl` task.
#[derive(Clone, Debug)]
pub struct RoofCrawl {
    crawler: Crawler,
    courses: CourseSource,
    course: Course,
    view: RoofView,
    loss: RoofLoss,
    reward: CrawlReward,
    effects: EffectsOption,
    gait: Gait,
    space: BoxSpace,
    previous_action: Vec<f64>,
    last_displacement: f64,
    last_delta: Option<f64>,
    /// The most arched sub-step of the last cycle (voltages, back-end x), for pictures.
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

impl RoofCrawl {
    /// A `RoofCrawl` task with `config`'s options.
    pub fn new(config: &EnvConfig) -> Result<RoofCrawl> {
        config.check_applies_to(TaskKind::RoofCrawl)?;
        let robot = config.load_robot()?;
        if robot.actuator_count() != 5 {
            return Err(Error::invalid(
                format!("robot '{}'", robot.name),
                format!("has {} actuators; RoofCrawl's forward gait needs 5", robot.actuator_count()),
            ));
        }
        let (crawler, effects) = crawler_for(&robot, config)?;
        let view = RoofView::from_config(config)?;
        let courses = CourseSource::from_option(config.course.as_ref(), CourseSource::Procedural(training_courses()))?;
        let course = Course::from_roof(Roof::open());
        let n = robot.actuator_count();
        let mut space = BoxSpace::new();
        space
            .push_n("safety_line_cm", view.samples, 0.0, ROOF_CLIP_CM)
            .push_n("previous_action", n, -1.0, 1.0)
            .push("last_displacement_cm", -1.0, 1.0)
            .push("last_clearance_cm", -1.0, ROOF_CLIP_CM)
            .push("progress", 0.0, 1.0);
        Ok(RoofCrawl {
            crawler,
            courses,
            course,
            loss: view.loss(),
            view,
            reward: CrawlReward::from_config(config, 0.25, tallest_arch(&robot)?)?,
            effects,
            gait: Gait::forward(&[0.0; 5])?,
            space,
            previous_action: vec![0.0; n],
            last_displacement: 0.0,
            last_delta: None,
            arched: (vec![0.0; n], 0.0),
            action_mode: ActionMode::from_option(config.action_mode.as_deref())?,
        })
    }

    /// The current course.
    pub fn course(&self) -> &Course {
        &self.course
    }

    /// The simulator.
    pub fn crawler(&self) -> &Crawler {
        &self.crawler
    }

    fn observe(&self, obs: &mut [f32]) -> Result<()> {
        let robot = self.crawler.robot();
        let k = self.view.samples;
        self.view.observe(&self.course.roof, self.crawler.back_x(), robot.length(), &mut obs[..k])?;
        for (o, a) in obs[k..].iter_mut().zip(&self.previous_action) {
            *o = *a as f32;
        }
        let i = k + self.previous_action.len();
        obs[i] = (100.0 * self.last_displacement) as f32;
        obs[i + 1] = self.last_delta.map_or(ROOF_CLIP_CM, |d| (-100.0 * d) as f32);
        let span = self.course.finish_x - self.course.start_x;
        obs[i + 2] = if span > 0.0 { ((self.crawler.back_x() - self.course.start_x) / span) as f32 } else { 1.0 };
        self.space.clamp(obs);
        Ok(())
    }
}

/// The simulator for `robot` with `config`'s sub-steps, tie threshold and effects (the fixed
/// values acting; ranged ones are drawn by [`start_episode`]), and the parsed effects.
pub(crate) fn crawler_for(robot: &Robot, config: &EnvConfig) -> Result<(Crawler, EffectsOption)> {
    let defaults = CrawlOptions::default();
    let options = CrawlOptions {
        substeps: count("substeps", config.substeps, defaults.substeps, 1, 64)?,
        tie: super::config::non_negative("tie", config.tie, defaults.tie)?,
        ..defaults
    };
    let effects = EffectsOption::parse(config.effects.as_deref().unwrap_or(&[]))?;
    let mut crawler = Crawler::new(robot.clone(), options, 0.0)?;
    crawler.set_effects(effects.fixed());
    Ok((crawler, effects))
}

/// A new episode of a crawling task: the next course, the episode's effects drawn when some
/// are ranged, and the robot lying flat at the course's start. Returns the course.
pub(crate) fn start_episode(
    courses: &CourseSource,
    effects: &EffectsOption,
    crawler: &mut Crawler,
    rng: &mut Rng,
) -> Result<Course> {
    let course = courses.next(rng);
    if effects.is_random() {
        crawler.set_effects(effects.draw(rng));
    }
    crawler.reset(course.start_x, None)?;
    Ok(course)
}

/// A picture of `shape` with its back end at `back_x` under `roof`.
pub(crate) fn crawl_scene(title: &str, shape: &Shape, back_x: f64, roof: &Roof, margin: f64) -> Scene {
    let length = shape.length();
    let scene = Scene::new(title).with_ground(0.0).with_curve("robot", robot_scene::profile(shape, back_x));
    robot_scene::with_roof(scene, roof, margin).with_x_range(back_x - 0.1 * length, back_x + 1.6 * length)
}

impl Task for RoofCrawl {
    fn kind(&self) -> TaskKind {
        TaskKind::RoofCrawl
    }

    fn observation_space(&self) -> &BoxSpace {
        &self.space
    }

    fn action_len(&self) -> usize {
        self.crawler.robot().actuator_count()
    }

    fn voltage_limits(&self) -> VoltageLimits {
        self.crawler.robot().limits
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) -> Result<()> {
        self.course = start_episode(&self.courses, &self.effects, &mut self.crawler, rng)?;
        self.previous_action.iter_mut().for_each(|a| *a = 0.0);
        self.last_displacement = 0.0;
        self.last_delta = None;
        self.arched = (vec![0.0; self.action_len()], self.course.start_x);
        self.observe(obs)
    }

    fn step(&mut self, voltages: &[f64], obs: &mut [f32]) -> Result<StepOutcome> {
        let limits = self.voltage_limits();
        let mut v = [0.0; 5];
        for (k, (dst, &src)) in v.iter_mut().zip(voltages).enumerate() {
            *dst = match self.action_mode {
                ActionMode::Voltage => src,
                // The action's fraction (a + 1)/2 of the tallest forward arch's voltage.
                ActionMode::GaitFraction => {
                    let full = if k == 2 { limits.min } else { limits.max };
                    full * 0.5 * (action_of(&limits, src) + 1.0)
                }
            };
        }
        let [v1, v2, v3, v4, v5] = v;
        let states = [
            [0.0; 5],
            [v1, 0.0, 0.0, 0.0, 0.0],
            [v1, v2, v3, v4, 0.0],
            [0.0, v2, v3, v4, v5],
            [0.0, 0.0, 0.0, 0.0, v5],
        ];
        for (dst, src) in self.gait.states.iter_mut().zip(states) {
            dst.copy_from_slice(&src);
        }
        let mut peak = f64::NEG_INFINITY;
        let arched = &mut self.arched;
        let report = self.crawler.run_cycle(&self.gait, Some((&self.course.roof, &self.loss)), |rec, shape| {
            let p = shape.peak().0;
            if p > peak {
                peak = p;
                arched.0.clone_from(&rec.voltages);
                arched.1 = rec.back_x;
            }
        })?;
        for (a, &v) in self.previous_action.iter_mut().zip(voltages) {
            *a = action_of(&limits, v);
        }
        self.last_displacement = report.displacement;
        self.last_delta = report.worst_delta;
        let success = self.crawler.back_x() >= self.course.finish_x;
        self.observe(obs)?;
        Ok(StepOutcome {
            reward: self.reward.reward(report.displacement, report.worst_delta, peak),
            terminated: report.collided || success,
            success: success && !report.collided,
            collided: report.collided,
            sim_unstable: false,
            displacement: report.displacement,
            delta_max: report.worst_delta.unwrap_or(f64::NAN),
            shape_error: f64::NAN,
        })
    }

    fn state(&self) -> TaskState {
        TaskState::RoofCrawl {
            crawler: self.crawler.state(),
            course: CourseState::of(&self.course),
            previous_action: self.previous_action.clone(),
            last_displacement: self.last_displacement,
            last_delta: self.last_delta,
            arched: self.arched.clone(),
        }
    }

    fn restore(&mut self, state: &TaskState) -> Result<()> {
        let TaskState::RoofCrawl { crawler, course, previous_action, last_displacement, last_delta, arched } = state
        else {
            return Err(Error::invalid("snapshot", "is not of a RoofCrawl environment"));
        };
        if previous_action.len() != self.previous_action.len() || arched.0.len() != self.previous_action.len() {
            return Err(Error::invalid("snapshot", "is of a robot with another actuator count"));
        }
        self.crawler.restore(crawler)?;
        self.course = course.to_course()?;
        self.previous_action.clone_from(previous_action);
        self.last_displacement = *last_displacement;
        self.last_delta = *last_delta;
        self.arched.clone_from(arched);
        Ok(())
    }

    fn scene(&self) -> Scene {
        // The most arched moment of the last cycle, re-solved (only pictures pay for it).
        let (v, x) = (&self.arched.0, self.arched.1);
        let shape = self.crawler.robot().solve_shape(v).unwrap_or_else(|_| self.crawler.shape().clone());
        crawl_scene("RoofCrawl", &shape, x, &self.course.roof, self.loss.margin)
    }
}
