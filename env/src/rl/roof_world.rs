//! What the crawling tasks (`RoofCrawl`, `Gait`) share: the course the robot crawls under,
//! how it is observed, and the reward built from the displacement and the paper's roof loss.
//!
//! ## Reward
//! With `d` the forward displacement of the step (of the back end per cycle for `RoofCrawl`, of
//! the body's middle per phase for `Gait`) and the paper's roof loss of the step's closest
//! approach to the safety line (the roof lowered by `margin_mm`), `Δy_max`, checked at every
//! sub-step:
//!
//! - clear of the safety line: `r = d/d₀ − w · max(d, 0)/d₀ · min(L, L_cap)/L_cap`, where
//!   `L = min(−Δy_max, max(0, h_reach − h_peak))` is the **usable** headroom left unused —
//!   room under the safety line the robot could have filled with a taller arch (`h_reach`,
//!   the peak of its tallest arch at the voltage limits) but did not (`h_peak`, the step's
//!   highest peak). With no roof over the body `L = 0`. Wasted headroom costs a share `w` of
//!   the stride at most, so the reward of a clear step is never below `(1 − w)·d/d₀` for
//!   `d ≥ 0`, and standing still earns 0: ending an episode early never pays;
//! - touching or crossing it anywhere in the step (a collision, `Δy_max > 0`):
//!   `r = −P − Δy_max / L₀`, and the episode terminates.
//!
//! Defaults: `d₀ = 0.25 cm` per cycle (the paper's forward gait) or `0.05 cm` per phase,
//! `w = 0.5`, `L_cap = 0.5 cm`, `L₀ = 0.1 cm`, `P = 10`. A taller arch is a longer stride, so
//! the displacement term already rewards using the room; the loss term sharpens that signal
//! where the stride barely changes, and charges nothing for headroom no arch could fill.

use super::config::{count, non_negative, positive, CourseOption, EnvConfig};
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::robot::VoltageLimits;
use crate::sim::course::{Course, CourseSpec};
use crate::sim::roof::{Roof, RoofLoss};
use std::path::Path;

pub use super::observation::ROOF_CLIP_CM;

/// The training courses of the crawling environments: the generator's families and heights,
/// with shorter roofs than [`CourseSpec::default`] so that episodes stay a few hundred steps
/// long: 0.1–0.4 m of roof starting from 0.2 m behind the back end (already overhead) to
/// 0.7 m ahead of it (beyond the front end of a 0.5 m robot, so that the roof is first seen
/// in the lookahead and must be anticipated), ending at least 0.15 m ahead.
pub fn training_courses() -> CourseSpec {
    CourseSpec { length_m: (0.1, 0.4), start_gap_m: (-0.2, 0.7), min_travel_m: 0.15, ..CourseSpec::default() }
}

/// Where each episode's course comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum CourseSource {
    /// Drawn from the generator at every reset.
    Procedural(CourseSpec),
    /// The same course every episode.
    Fixed(Course),
}

impl CourseSource {
    /// The source an option names; `default` when the option is not set.
    pub fn from_option(option: Option<&CourseOption>, default: CourseSource) -> Result<CourseSource> {
        let source = match option {
            None => default,
            Some(CourseOption::Spec(spec)) => CourseSource::Procedural(spec.clone()),
            Some(CourseOption::Name(name)) => match name.as_str() {
                "procedural" => CourseSource::Procedural(training_courses()),
                "open" => CourseSource::Fixed(Course::from_roof(Roof::open())),
                "paper_step" => CourseSource::Fixed(Course::from_roof(Roof::step(0.55, 0.95, 1.6, 0.014, 0.009)?)),
                path => {
                    CourseSource::Fixed(Course::from_roof(Roof::from_file(Path::new(path)).map_err(|e| match e {
                        // A file that is not there is the file's error (FileNotFoundError in Python).
                        Error::Io { .. } if looks_like_a_path(path) => e,
                        e => Error::invalid(
                            "option 'course'",
                            format!("'{path}' is not procedural, open, paper_step or a readable roof file: {e}"),
                        ),
                    })?))
                }
            },
        };
        if let CourseSource::Procedural(spec) = &source {
            spec.validate().map_err(|e| Error::invalid("option 'course'", e))?;
        }
        Ok(source)
    }

    /// The course of a new episode.
    pub fn next(&self, rng: &mut Rng) -> Course {
        match self {
            CourseSource::Procedural(spec) => spec.generate(rng),
            CourseSource::Fixed(course) => course.clone(),
        }
    }
}

/// True if a `course` value names a file rather than a course: it has a directory or an
/// extension.
fn looks_like_a_path(value: &str) -> bool {
    value.contains('/') || value.contains('\\') || Path::new(value).extension().is_some()
}

/// The reward of the crawling tasks (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrawlReward {
    /// `d₀` (m).
    pub displacement_scale: f64,
    /// `w`: the largest share of a stride that wasted headroom costs.
    pub loss_weight: f64,
    /// `L₀` (m): the collision depth that costs 1.
    pub loss_scale: f64,
    /// `L_cap` (m): unused headroom that costs the full share `w`.
    pub loss_cap: f64,
    /// `P`.
    pub collision_penalty: f64,
    /// `h_reach` (m): the peak of the robot's tallest arch.
    pub reach: f64,
}

impl CrawlReward {
    /// The reward options of `config`, with `d₀ = displacement_scale_cm` defaulting to
    /// `default_scale_cm`, for a robot whose tallest arch peaks at `reach` (m, see
    /// [`tallest_arch`]).
    pub fn from_config(config: &EnvConfig, default_scale_cm: f64, reach: f64) -> Result<CrawlReward> {
        let loss_weight = non_negative("loss_weight", config.loss_weight, 0.5)?;
        if loss_weight > 1.0 {
            return Err(Error::invalid(
                "option 'loss_weight'",
                format!(
                    "{loss_weight} is more than 1 (a share of the stride; more would make moving worse than standing)"
                ),
            ));
        }
        Ok(CrawlReward {
            displacement_scale: 0.01
                * positive("displacement_scale_cm", config.displacement_scale_cm, default_scale_cm)?,
            loss_weight,
            loss_scale: 0.01 * positive("loss_scale_cm", config.loss_scale_cm, 0.1)?,
            loss_cap: 0.01 * positive("loss_cap_cm", config.loss_cap_cm, 0.5)?,
            collision_penalty: non_negative("collision_penalty", config.collision_penalty, 10.0)?,
            reach,
        })
    }

    /// The usable headroom left unused, `L` (m), of a step whose closest approach to the
    /// safety line was `delta_max` (`None`: no roof over the body) and whose highest peak was
    /// `peak` (m).
    pub fn unused_headroom(&self, delta_max: Option<f64>, peak: f64) -> f64 {
        match delta_max {
            Some(d) if d <= 0.0 => (-d).min((self.reach - peak).max(0.0)),
            _ => 0.0,
        }
    }

    /// The reward of a step that moved `displacement` (m), came within `delta_max` (m,
    /// `Δy_max`; `None` when no roof was over the body) of the safety line and peaked at
    /// `peak` (m).
    pub fn reward(&self, displacement: f64, delta_max: Option<f64>, peak: f64) -> f64 {
        let stride = displacement / self.displacement_scale;
        match delta_max {
            Some(d) if d > 0.0 => -self.collision_penalty - d / self.loss_scale,
            _ => {
                let wasted = (self.unused_headroom(delta_max, peak) / self.loss_cap).min(1.0);
                stride - self.loss_weight * stride.max(0.0) * wasted
            }
        }
    }
}

/// The voltages of the tallest forward arch of a robot with `actuators` actuators and these
/// command `limits`: the outer actuators at the highest and the middle one(s) at the lowest
/// command voltage (the forward gait's arch at the limits).
pub fn tallest_arch_voltages(actuators: usize, limits: VoltageLimits) -> Vec<f64> {
    let n = actuators;
    let middle = |k: usize| 2 * k + 1 == n || 2 * k + 2 == n || 2 * k == n;
    (0..n).map(|k| if n > 2 && middle(k) { limits.min } else { limits.max }).collect()
}

/// The peak height (m) of `robot`'s tallest arch ([`tallest_arch_voltages`]) on flat ground.
pub fn tallest_arch(robot: &crate::robot::Robot) -> Result<f64> {
    Ok(robot.solve_shape(&tallest_arch_voltages(robot.actuator_count(), robot.limits))?.peak().0)
}

/// How the roof enters the observation: the safety line at evenly spaced points from the back
/// end to `lookahead` robot lengths ahead of the front end — each sample the lowest height of
/// its cell between the neighbouring half-way points, so no notch hides between samples — as
/// heights above the ground in cm, clipped to [0, [`ROOF_CLIP_CM`]] ("no roof" reads as the
/// clip).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoofView {
    /// Number of samples.
    pub samples: usize,
    /// Distance ahead of the front end (robot lengths).
    pub lookahead: f64,
    /// Safety margin (m).
    pub margin: f64,
}

impl RoofView {
    /// The view options of `config`.
    pub fn from_config(config: &EnvConfig) -> Result<RoofView> {
        let lookahead = non_negative("lookahead", config.lookahead, 0.5)?;
        if lookahead > 5.0 {
            return Err(Error::invalid("option 'lookahead'", format!("{lookahead} robot lengths is more than 5")));
        }
        Ok(RoofView {
            samples: count("roof_samples", config.roof_samples, 24, 2, 256)?,
            lookahead,
            margin: 1e-3 * non_negative("margin_mm", config.margin_mm, 1.0)?,
        })
    }

    /// Writes the samples for a robot of `length` (m) with its back end at `back_x` into
    /// `out[..samples]`.
    pub fn observe(&self, roof: &Roof, back_x: f64, length: f64, out: &mut [f32]) -> Result<()> {
        let span = length * (1.0 + self.lookahead);
        let dx = span / (self.samples - 1) as f64;
        roof.sample_safety_cells(back_x, dx, self.samples, self.margin, out)?;
        for v in &mut out[..self.samples] {
            *v = (*v * 100.0).clamp(0.0, ROOF_CLIP_CM);
        }
        Ok(())
    }

    /// The samples' x (m) from the back end of a robot of `length`.
    pub fn positions(&self, length: f64) -> Vec<f64> {
        let dx = length * (1.0 + self.lookahead) / (self.samples - 1) as f64;
        (0..self.samples).map(|k| k as f64 * dx).collect()
    }

    /// The roof loss with this view's margin.
    pub fn loss(&self) -> RoofLoss {
        RoofLoss { margin: self.margin, ..RoofLoss::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_follows_the_documented_formula() {
        let r = CrawlReward::from_config(&EnvConfig::default(), 0.25, 0.0175).unwrap();
        // 0.25 cm forward in the open: 1.
        assert!((r.reward(0.0025, None, 0.0175) - 1.0).abs() < 1e-12);
        // 0.2 cm of usable headroom wasted costs 0.5 · 1 · 0.2 / 0.5 = 0.2 of the stride.
        assert!((r.reward(0.0025, Some(-0.002), 0.0155) - 0.8).abs() < 1e-12);
        // Headroom above the tallest arch is not usable: a full arch under a high roof pays 1.
        assert!((r.reward(0.0025, Some(-0.01), 0.0175) - 1.0).abs() < 1e-12);
        // Wasting more than the cap costs the full share w.
        assert!((r.reward(0.0025, Some(-0.01), 0.005) - 0.5).abs() < 1e-12);
        // Standing still earns nothing, whatever the headroom; going backwards costs in full.
        assert_eq!(r.reward(0.0, Some(-0.01), 0.0), 0.0);
        assert!((r.reward(-0.0025, Some(-0.01), 0.0) + 1.0).abs() < 1e-12);
        // A collision 1 mm deep: −10 − 1.
        assert!((r.reward(0.0025, Some(0.001), 0.0175) + 11.0).abs() < 1e-12);
        // A weight above 1 would make moving worse than standing.
        let bad = EnvConfig { loss_weight: Some(1.5), ..EnvConfig::default() };
        assert!(CrawlReward::from_config(&bad, 0.25, 0.0175).unwrap_err().to_string().contains("loss_weight"));
    }

    #[test]
    fn the_tallest_arch_of_the_default_robot_is_the_forward_gait_arch_at_the_limits() {
        let robot = crate::robot::Robot::default_robot();
        let h = tallest_arch(&robot).unwrap();
        let want = robot.solve_shape(&[500.0, 500.0, -1500.0, 500.0, 500.0]).unwrap().peak().0;
        assert_eq!(h, want);
        assert!(h > 0.015 && h < 0.0176, "{h}");
    }

    #[test]
    fn a_notch_between_samples_still_shows() {
        // Samples every 0.1 m; a 2 cm wide notch down to 0.5 cm at x = 0.15 between two.
        let roof =
            Roof::new("notch", vec![(0.0, 0.014), (0.14, 0.014), (0.15, 0.005), (0.16, 0.014), (0.5, 0.014)]).unwrap();
        let view = RoofView { samples: 6, lookahead: 0.0, margin: 0.001 };
        let mut out = [0.0f32; 6];
        view.observe(&roof, 0.0, 0.5, &mut out).unwrap();
        assert!((out[1] - 0.4).abs() < 1e-5 && (out[2] - 0.4).abs() < 1e-5, "{out:?}");
        assert!((out[0] - 1.3).abs() < 1e-5 && (out[4] - 1.3).abs() < 1e-5, "{out:?}");
    }

    #[test]
    fn roof_view_samples_heights_in_cm_and_clips_no_roof() {
        let view = RoofView { samples: 5, lookahead: 0.0, margin: 0.001 };
        let roof = Roof::step(0.0, 0.25, 0.4, 0.014, 0.009).unwrap();
        let mut out = [0.0f32; 5];
        view.observe(&roof, 0.0, 0.5, &mut out).unwrap();
        // x = 0, 0.125, 0.25 (the lower side of the step), 0.375, 0.5 (past the roof).
        let want = [1.3, 1.3, 0.8, 0.8, ROOF_CLIP_CM];
        for (o, w) in out.iter().zip(want) {
            assert!((o - w).abs() < 1e-5, "{out:?}");
        }
    }

    #[test]
    fn course_names_and_bad_files() {
        let open = CourseSource::from_option(
            Some(&CourseOption::Name("open".into())),
            CourseSource::Procedural(training_courses()),
        );
        assert!(matches!(open, Ok(CourseSource::Fixed(_))));
        let e = CourseSource::from_option(
            Some(&CourseOption::Name("nowhere.toml".into())),
            CourseSource::Procedural(training_courses()),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("nowhere.toml"), "{e}");
    }
}
