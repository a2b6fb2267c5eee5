//! `Gait`: discover inchworm locomotion, one quasi-static phase per step.
//!
//! Each step ramps the actuators from their current voltages to the ones the action names, in
//! `substeps` sub-steps with contact and friction anchoring re-evaluated at each (the same
//! physics as a gait phase of the crawl simulator). Nothing tells the agent to curl an end,
//! arch and swap: it has to find that the friction films anchor whichever end lies flat.
//!
//! - **Action**: `Box(−1, 1, (n,), float32)`, the next voltage of each of the n actuators (5 for
//!   the default robot), mapped so that 0 is 0 V, +1 the highest and −1 the lowest command
//!   voltage.
//! - **Observation** (float32, bounded): the current voltages in action units (n); the
//!   profile's heights at `profile_samples` (11) evenly spaced points along the strip (cm,
//!   clipped to [0, 5]); the last phase's displacement of the back and the front end (cm,
//!   clipped to ±1); the roof's safety line over and ahead of the body as in `RoofCrawl`
//!   (`roof_samples`, 24; 3 = no roof); progress along the course (0…1).
//! - **Reward**: as `RoofCrawl` (see [`super::roof_world`]) with `d` the displacement of the
//!   body's middle (the mean of the two ends) in the phase and `d₀ = 0.05 cm` (a fifth of the
//!   paper's cycle) and the phase's highest peak: `d/d₀ − w·max(d,0)/d₀·min(L, L_cap)/L_cap`
//!   when clear, `−P − Δy_max/L₀` on a collision.
//! - **Termination**: collision with the safety line; the back end passing the course's finish
//!   (success); a failure of the shape solver (`sim_unstable`).
//! - **Truncation**: at `max_episode_steps` (500 when made with `gymnasium.make`).
//! - **Courses**: open ground by default (option `course` as for `RoofCrawl`).

use super::action::action_of;
use super::config::{count, EnvConfig, TaskKind};
use super::effects_option::EffectsOption;
use super::roof_crawl::{crawl_scene, crawler_for, start_episode};
use super::roof_world::{tallest_arch, CourseSource, CrawlReward, RoofView, ROOF_CLIP_CM};
use super::snapshot::{CourseState, TaskState};
use super::spaces::BoxSpace;
use super::task::{StepOutcome, Task};
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::render::scene::Scene;
use crate::robot::VoltageLimits;
use crate::sim::course::Course;
use crate::sim::crawl::Crawler;
use crate::sim::roof::{Roof, RoofLoss};

/// Height (cm) at which observed profile samples are clipped.
pub const PROFILE_CLIP_CM: f32 = 5.0;

/// The `Gait` task.
#[derive(Clone, Debug)]
pub struct GaitTask {
    crawler: Crawler,
    courses: CourseSource,
    course: Course,
    view: RoofView,
    loss: RoofLoss,
    reward: CrawlReward,
    effects: EffectsOption,
    profile_samples: usize,
    space: BoxSpace,
    last_back: f64,
    last_front: f64,
    phase: usize,
}

impl GaitTask {
    /// A `Gait` task with `config`'s options.
    pub fn new(config: &EnvConfig) -> Result<GaitTask> {
        config.check_applies_to(TaskKind::Gait)?;
        let robot = config.load_robot()?;
        let (crawler, effects) = crawler_for(&robot, config)?;
        let view = RoofView::from_config(config)?;
        let open = CourseSource::Fixed(Course::from_roof(Roof::open()));
        let courses = CourseSource::from_option(config.course.as_ref(), open)?;
        let profile_samples = count("profile_samples", config.profile_samples, 11, 2, 256)?;
        let n = robot.actuator_count();
        let mut space = BoxSpace::new();
        space
            .push_n("voltage", n, -1.0, 1.0)
            .push_n("height_cm", profile_samples, 0.0, PROFILE_CLIP_CM)
            .push("last_back_displacement_cm", -1.0, 1.0)
            .push("last_front_displacement_cm", -1.0, 1.0)
            .push_n("safety_line_cm", view.samples, 0.0, ROOF_CLIP_CM)
            .push("progress", 0.0, 1.0);
        Ok(GaitTask {
            crawler,
            courses,
            course: Course::from_roof(Roof::open()),
            loss: view.loss(),
            view,
            reward: CrawlReward::from_config(config, 0.05, tallest_arch(&robot)?)?,
            effects,
            profile_samples,
            space,
            last_back: 0.0,
            last_front: 0.0,
            phase: 0,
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
        let c = &self.crawler;
        let limits = c.robot().limits;
        let n = c.voltages().len();
        for (o, &v) in obs.iter_mut().zip(c.voltages()) {
            *o = action_of(&limits, v) as f32;
        }
        write_profile(c, self.profile_samples, &mut obs[n..n + self.profile_samples]);
        let mut i = n + self.profile_samples;
        obs[i] = (100.0 * self.last_back) as f32;
        obs[i + 1] = (100.0 * self.last_front) as f32;
        i += 2;
        self.view.observe(&self.course.roof, c.back_x(), c.robot().length(), &mut obs[i..i + self.view.samples])?;
        i += self.view.samples;
        let span = self.course.finish_x - self.course.start_x;
        obs[i] = if span > 0.0 { ((c.back_x() - self.course.start_x) / span) as f32 } else { 1.0 };
        self.space.clamp(obs);
        Ok(())
    }
}

/// Heights (cm) of the crawler's shape at `n` evenly spaced arc lengths into `out`.
pub(crate) fn write_profile(crawler: &Crawler, n: usize, out: &mut [f32]) {
    let shape = crawler.shape();
    let l = shape.length();
    for (k, o) in out.iter_mut().take(n).enumerate() {
        *o = (100.0 * shape.height(l * k as f64 / (n - 1) as f64)) as f32;
    }
}

impl Task for GaitTask {
    fn kind(&self) -> TaskKind {
        TaskKind::Gait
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
        self.last_back = 0.0;
        self.last_front = 0.0;
        self.phase = 0;
        self.observe(obs)
    }

    fn step(&mut self, voltages: &[f64], obs: &mut [f32]) -> Result<StepOutcome> {
        // Sub-steps of successive phases share the cross-cycle warm-start slots of a
        // five-phase gait, so a policy that settles into a gait is solved warm.
        let slot_phase = self.phase % 5;
        let mut peak = f64::NEG_INFINITY;
        let roof = Some((&self.course.roof, &self.loss));
        let p = self.crawler.move_to(voltages, None, roof, slot_phase, |_, shape| peak = peak.max(shape.peak().0))?;
        self.phase += 1;
        self.last_back = p.back;
        self.last_front = p.front;
        let d = 0.5 * (p.back + p.front);
        let success = self.crawler.back_x() >= self.course.finish_x;
        self.observe(obs)?;
        Ok(StepOutcome {
            reward: self.reward.reward(d, p.worst_delta, peak),
            terminated: p.collided || success,
            success: success && !p.collided,
            collided: p.collided,
            sim_unstable: false,
            displacement: d,
            delta_max: p.worst_delta.unwrap_or(f64::NAN),
            shape_error: f64::NAN,
        })
    }

    fn state(&self) -> TaskState {
        TaskState::Gait {
            crawler: self.crawler.state(),
            course: CourseState::of(&self.course),
            last: (self.last_back, self.last_front),
            phase: self.phase,
        }
    }

    fn restore(&mut self, state: &TaskState) -> Result<()> {
        let TaskState::Gait { crawler, course, last, phase } = state else {
            return Err(Error::invalid("snapshot", "is not of a Gait environment"));
        };
        self.crawler.restore(crawler)?;
        self.course = course.to_course()?;
        (self.last_back, self.last_front) = *last;
        self.phase = *phase;
        Ok(())
    }

    fn scene(&self) -> Scene {
        let c = &self.crawler;
        crawl_scene("Gait", c.shape(), c.back_x(), &self.course.roof, self.loss.margin)
    }
}
