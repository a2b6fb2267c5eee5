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
//! - **Fidelity**: option `fidelity` and the reported slope as for `RoofCrawl`.

use super::action::action_of;
use super::config::{count, EnvConfig};
use super::crawl_world::{simulator_for, CrawlWorld};
use super::observation::{profile_positions, write_profile, ObservationLayout, Positions, PROFILE_CLIP_CM};
use super::registry::TaskKind;
use super::roof_world::{tallest_arch, CourseSource};
use super::snapshot::{check_plant_state, CourseState, TaskState};
use super::task::{StepOutcome, Task};
use crate::error::Result;
use crate::math::rng::Rng;
use crate::plant::{Plant, PlantState, Ramp};
use crate::render::scene::Scene;
use crate::robot::VoltageLimits;
use crate::sim::course::Course;
use crate::sim::crawl::Crawler;
use crate::sim::roof::Roof;
use serde::{Deserialize, Serialize};

/// The `Gait` task over a plant (the simulator unless built with [`GaitTask::with_plant`]).
#[derive(Clone, Debug)]
pub struct GaitTask<P: Plant = Crawler> {
    plant: P,
    world: CrawlWorld,
    profile_samples: usize,
    layout: ObservationLayout,
    last_back: f64,
    last_front: f64,
    phase: usize,
}

/// The dynamic state of a `Gait` task (in snapshots).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct GaitState {
    plant: PlantState,
    course: CourseState,
    last: (f64, f64),
    phase: usize,
}

impl GaitTask<Crawler> {
    /// A `Gait` task over the simulator with `config`'s options.
    pub fn new(config: &EnvConfig) -> Result<GaitTask> {
        let robot = config.load_robot()?;
        GaitTask::with_plant(config, simulator_for(&robot, config)?, tallest_arch(&robot)?)
    }

    /// The simulator.
    pub fn crawler(&self) -> &Crawler {
        &self.plant
    }
}

impl<P: Plant> GaitTask<P> {
    /// A `Gait` task over `plant`, whose tallest forward arch peaks at `reach` (m), with
    /// `config`'s options (those of the simulator belong to the plant and are ignored).
    pub fn with_plant(config: &EnvConfig, mut plant: P, reach: f64) -> Result<GaitTask<P>> {
        config.check_applies_to(TaskKind::Gait)?;
        let open = CourseSource::Fixed(Course::from_roof(Roof::open()));
        let world = CrawlWorld::new(config, open, (0.05, reach), &mut plant)?;
        let profile_samples = count("profile_samples", config.profile_samples, 11, 2, 256)?;
        let info = plant.info();
        let mut layout = ObservationLayout::new();
        layout
            .vector("voltage", info.actuators, (-1.0, 1.0), "action", "the voltages applied now, in action units")
            .vector(
                "height_cm",
                profile_samples,
                (0.0, PROFILE_CLIP_CM),
                "cm",
                "the profile's height above the floor at evenly spaced arc lengths",
            )
            .at(Positions::ArcLength(profile_positions(info.length, profile_samples)))
            .scalar("last_back_displacement_cm", (-1.0, 1.0), "cm", "the last phase's displacement of the back end")
            .scalar("last_front_displacement_cm", (-1.0, 1.0), "cm", "the last phase's displacement of the front end");
        world.describe_roof(&mut layout, info.length);
        layout.scalar("progress", (0.0, 1.0), "1", "the back end's progress along the course (0 start, 1 finish)");
        Ok(GaitTask { plant, world, profile_samples, layout, last_back: 0.0, last_front: 0.0, phase: 0 })
    }

    /// The current course.
    pub fn current_course(&self) -> &Course {
        &self.world.course
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    fn observe(&self, obs: &mut [f32]) -> Result<()> {
        let p = &self.plant;
        let info = p.info();
        for (o, &v) in obs[self.layout.range("voltage")].iter_mut().zip(p.voltages()) {
            *o = action_of(&info.limits, v) as f32;
        }
        write_profile(p.profile(), self.profile_samples, &mut obs[self.layout.range("height_cm")]);
        obs[self.layout.range("last_back_displacement_cm").start] = (100.0 * self.last_back) as f32;
        obs[self.layout.range("last_front_displacement_cm").start] = (100.0 * self.last_front) as f32;
        self.world.observe_roof(p.back_x(), info.length, &mut obs[self.layout.range("safety_line_cm")])?;
        obs[self.layout.range("progress").start] = self.world.progress(p.back_x());
        self.layout.space().clamp(obs);
        Ok(())
    }
}

impl<P: Plant> Task for GaitTask<P> {
    fn kind(&self) -> TaskKind {
        TaskKind::Gait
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
        self.last_back = 0.0;
        self.last_front = 0.0;
        self.phase = 0;
        self.observe(obs)
    }

    fn step(&mut self, voltages: &[f64], obs: &mut [f32]) -> Result<StepOutcome> {
        // Sub-steps of successive phases share the cross-cycle warm-start slots of a
        // five-phase gait, so a policy that settles into a gait is solved warm.
        let ramp = Ramp::to(voltages).phase(self.phase % 5).under(self.world.roof());
        let mut peak = f64::NEG_INFINITY;
        let p = self.plant.ramp(ramp, &mut |sample| peak = peak.max(sample.profile.peak().0))?;
        self.phase += 1;
        self.last_back = p.back;
        self.last_front = p.front;
        let d = 0.5 * (p.back + p.front);
        let success = self.world.finished(self.plant.back_x());
        self.observe(obs)?;
        Ok(StepOutcome {
            reward: self.world.reward.reward(d, p.worst_delta, peak),
            terminated: p.collided || success,
            success: success && !p.collided,
            collided: p.collided,
            sim_unstable: false,
            displacement: d,
            delta_max: p.worst_delta.unwrap_or(f64::NAN),
            shape_error: f64::NAN,
            max_slope: p.max_slope,
            fidelity: p.fidelity,
        })
    }

    fn course(&self) -> Option<(&Course, f64, f64)> {
        Some((&self.world.course, self.plant.back_x(), self.plant.front_x()))
    }

    fn state(&self) -> Result<TaskState> {
        TaskState::encode(
            TaskKind::Gait,
            &GaitState {
                plant: self.plant.snapshot()?,
                course: CourseState::of(&self.world.course),
                last: (self.last_back, self.last_front),
                phase: self.phase,
            },
        )
    }

    fn restore(&mut self, state: &TaskState) -> Result<()> {
        let s: GaitState = state.decode(TaskKind::Gait)?;
        check_plant_state(&s.plant)?;
        self.plant.restore(&s.plant)?;
        self.world.course = s.course.to_course()?;
        (self.last_back, self.last_front) = s.last;
        self.phase = s.phase;
        Ok(())
    }

    fn scene(&self) -> Scene {
        self.world.scene("Gait", self.plant.profile(), self.plant.back_x())
    }
}
