//! Model-based control: the design paper's controllers on this project's model, as a library
//! any plant (the simulator, a server, the robot) can drive.
//!
//! - `target_shape`: the voltages whose shape best matches a target profile, by bounded
//!   Gauss–Newton on the solver's sensitivities (`gauss_newton`, [`ShapeModel`]) or by
//!   Bayesian optimisation as the paper does (`bayes`, `gp`).
//! - [`Calibration`]: the paper's background calibration `ŷ = ỹ + α(x)ᵀV`, prior (batch least
//!   squares) and online (normalised LMS).
//! - [`RoofPlanner`]: the roof-crawl planner — each cycle's arch chosen by the paper's roof loss over
//!   every sub-step of the gait cycle — and [`RoofPolicy`], its SB3-style policy on
//!   `RoofCrawl` observations, which is also the safety shield of another policy
//!   ([`RoofPolicy::shield`], [`Shielded`]).
//! - [`command_target_shape`]: the target-shape controller on any [`crate::plant::Plant`],
//!   with online calibration from what the plant shows.
//! - [`run_episode`]: any [`Policy`] on any task, through the plant boundary
//!   ([`crate::plant::Plant`] behind [`crate::rl::RoofCrawl::with_plant`]).
//!
//! Everything works in SI units (m, V); errors name the offending input.

mod bayes;
mod bounds;
mod episode;
mod gauss_newton;
mod gp;
mod roof;
mod roof_policy;
mod shape_model;
mod shape_on_plant;
mod target_shape;

pub use crate::calibration::{Calibration, CalibrationShot, NlmsOptions, DEFAULT_BINS};
pub use bayes::{BayesOptions, BayesOutcome};
pub use bounds::Bounds;
pub use episode::{run_episode, EpisodeReport, Policy, Shielded};
pub use gauss_newton::{minimize as gauss_newton, GaussNewtonOptions, GaussNewtonOutcome, LeastSquares};
pub use roof::{roof_shifted, ArchFamily, CyclePrediction, Plan, PlannerMethod, RoofPlanner, RoofPlannerOptions};
pub use roof::{MAX_HORIZON_BRANCHES, MAX_HORIZON_CYCLES};
pub use roof_policy::{RoofObservation, RoofPolicy};
pub use shape_model::ShapeModel;
pub use shape_on_plant::{command_target_shape, heights_at_x, ShapeCommand};
pub use target_shape::{Method, ShapeSolution, Target, TargetResiduals, TargetShapeController};
