//! What the crawling tasks (`RoofCrawl`, `Gait`) share, written against the plant: the course
//! of the episode, how the roof is observed, the reward, domain randomisation, the picture.

use super::config::{count, EnvConfig};
use super::effects_option::EffectsOption;
use super::observation::{ObservationLayout, Positions, ROOF_CLIP_CM};
use super::roof_world::{CourseSource, CrawlReward, RoofView};
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::plant::{Plant, Profile};
use crate::render::robot_scene::{self, PROFILE_POINTS};
use crate::render::scene::Scene;
use crate::robot::Robot;
use crate::sim::course::Course;
use crate::sim::crawl::{CrawlOptions, Crawler, PhaseSteps};
use crate::sim::roof::{Roof, RoofLoss};
use crate::sim::Fidelity;

/// The world of a crawling task.
#[derive(Clone, Debug)]
pub(crate) struct CrawlWorld {
    /// Where each episode's course comes from.
    pub courses: CourseSource,
    /// The current course.
    pub course: Course,
    /// How the roof is observed.
    pub view: RoofView,
    /// The roof loss (its margin is the view's).
    pub loss: RoofLoss,
    /// The reward.
    pub reward: CrawlReward,
    /// Physical effects acting (fixed or drawn at every reset).
    pub effects: EffectsOption,
}

impl CrawlWorld {
    /// The world of `config`'s options: courses from the option `course` (else
    /// `default_courses`), rewards with `d₀ = default_scale_cm` for a robot whose tallest arch
    /// peaks at `reach` (m), and the effects, whose fixed values `plant` takes now.
    pub fn new(
        config: &EnvConfig,
        default_courses: CourseSource,
        (default_scale_cm, reach): (f64, f64),
        plant: &mut dyn Plant,
    ) -> Result<CrawlWorld> {
        let view = RoofView::from_config(config)?;
        let effects = EffectsOption::parse(config.effects.as_deref().unwrap_or(&[]))?;
        if !effects.is_empty() {
            plant.set_effects(effects.fixed())?;
        }
        Ok(CrawlWorld {
            courses: CourseSource::from_option(config.course.as_ref(), default_courses)?,
            course: Course::from_roof(Roof::open()),
            loss: view.loss(),
            view,
            reward: CrawlReward::from_config(config, default_scale_cm, reach)?,
            effects,
        })
    }

    /// A new episode: the next course, the episode's effects drawn when some are ranged, and
    /// the robot lying flat at the course's start.
    pub fn start_episode(&mut self, plant: &mut dyn Plant, rng: &mut Rng) -> Result<()> {
        self.course = self.courses.next(rng);
        if self.effects.is_random() {
            plant.set_effects(self.effects.draw(rng))?;
        }
        plant.reset(self.course.start_x)
    }

    /// The roof to check, with the loss.
    pub fn roof(&self) -> Option<(&Roof, &RoofLoss)> {
        Some((&self.course.roof, &self.loss))
    }

    /// Appends the roof field to `layout` for a robot of arc length `length` (m).
    pub fn describe_roof(&self, layout: &mut ObservationLayout, length: f64) {
        let positions = self.view.positions(length);
        layout
            .vector(
                "safety_line_cm",
                self.view.samples,
                (0.0, ROOF_CLIP_CM),
                "cm",
                "height of the roof's safety line above the floor, the lowest of each sample's cell; the clip = no roof",
            )
            .at(Positions::FloorX(positions));
    }

    /// Writes the roof samples for a robot of `length` with its back end at `back_x`.
    pub fn observe_roof(&self, back_x: f64, length: f64, out: &mut [f32]) -> Result<()> {
        self.view.observe(&self.course.roof, back_x, length, out)
    }

    /// Progress along the course: 0 at the start, 1 at the finish.
    pub fn progress(&self, back_x: f64) -> f32 {
        let span = self.course.finish_x - self.course.start_x;
        if span > 0.0 {
            ((back_x - self.course.start_x) / span) as f32
        } else {
            1.0
        }
    }

    /// True once the back end has passed the finish.
    pub fn finished(&self, back_x: f64) -> bool {
        back_x >= self.course.finish_x
    }

    /// A picture of `profile` with its back end at `back_x` under the course's roof.
    pub fn scene(&self, title: &str, profile: &dyn Profile, back_x: f64) -> Scene {
        let length = profile.length();
        let scene = Scene::new(title).with_ground(0.0).with_curve("robot", profile.polyline(back_x, PROFILE_POINTS));
        robot_scene::with_roof(scene, &self.course.roof, self.loss.margin)
            .with_x_range(back_x - 0.1 * length, back_x + 1.6 * length)
    }
}

/// The crawling tasks' fidelity when the option `fidelity` is not set (README "Fidelity at
/// large slopes" states why, what it costs and what error it admits).
pub const DEFAULT_FIDELITY: Fidelity = Fidelity::SmallSlope;

/// The simulator for `robot` with `config`'s phase steps, tie threshold and fidelity.
pub(crate) fn simulator_for(robot: &Robot, config: &EnvConfig) -> Result<Crawler> {
    let defaults = CrawlOptions::default();
    let phase_steps = match (config.substeps, config.phase_tolerance_um) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid("option 'phase_tolerance_um'", "adaptive steps exclude 'substeps': set one"))
        }
        (Some(_), None) => PhaseSteps::Fixed,
        (None, Some(t)) if t.is_finite() && t > 0.0 => PhaseSteps::Adaptive { tolerance: t * 1e-6 },
        (None, Some(t)) => {
            return Err(Error::invalid("option 'phase_tolerance_um'", format!("{t} must be a positive number")))
        }
        (None, None) => defaults.phase_steps,
    };
    let options = CrawlOptions {
        phase_steps,
        substeps: count("substeps", config.substeps, defaults.substeps, 1, 64)?,
        tie: super::config::non_negative("tie", config.tie, defaults.tie)?,
        fidelity: config.fidelity.unwrap_or(DEFAULT_FIDELITY),
        ..defaults
    };
    Crawler::new(robot.clone(), options, 0.0)
}
