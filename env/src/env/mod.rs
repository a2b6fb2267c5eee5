//! Reinforcement-learning environments over the crawl simulator: three tasks with
//! gymnasium's `reset`/`step` contract ([`single::Env`]) and a natively parallel vector
//! environment with gymnasium's autoreset modes ([`vector::VecEnv`]). No Python here: the
//! bindings in `bindings/python` wrap these types.
//!
//! | task | one step | action | reward |
//! |---|---|---|---|
//! | [`roof_crawl::RoofCrawl`] | a gait cycle under a roof course | the cycle's arch voltages | displacement, roof loss |
//! | [`gait_task::GaitTask`] | a quasi-static phase | the next five voltages | displacement, roof loss |
//! | [`target_shape::TargetShape`] | a shape | the five voltages | minus the error to a target |
//!
//! Every module documents its spaces, reward, termination and truncation.

pub mod action;
pub mod config;
pub mod effects_option;
pub mod gait_task;
pub mod rollout;
pub mod roof_crawl;
pub mod roof_world;
pub mod single;
pub mod snapshot;
pub mod spaces;
pub mod target_shape;
pub mod task;
pub mod vector;

pub use config::{EnvConfig, TaskKind};
pub use effects_option::EffectsOption;
pub use single::Env;
pub use task::{StepOutcome, Task};
pub use vector::{AutoresetMode, Batch, VecEnv};
