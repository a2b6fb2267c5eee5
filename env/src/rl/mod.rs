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

pub(crate) mod action;
pub(crate) mod config;
mod crawl_world;
pub(crate) mod effects_option;
pub(crate) mod gait_task;
pub(crate) mod observation;
pub(crate) mod registry;
pub(crate) mod rollout;
pub(crate) mod roof_crawl;
pub(crate) mod roof_world;
pub(crate) mod single;
pub(crate) mod snapshot;
pub(crate) mod spaces;
pub(crate) mod target_shape;
pub(crate) mod task;
pub(crate) mod vector;

pub use action::{action_of, voltage_of, voltages_of};
pub use config::{CourseOption, EnvConfig, TargetSet};
pub use effects_option::EffectsOption;
pub use gait_task::GaitTask;
pub use observation::PROFILE_CLIP_CM;
pub use observation::{ObsField, ObservationLayout, Positions};
pub use registry::TaskKind;
pub use rollout::{rollouts, Rollouts};
pub use roof_crawl::{ActionMode, RoofCrawl};
pub use roof_world::{
    tallest_arch, tallest_arch_voltages, training_courses, CourseSource, CrawlReward, RoofView, ROOF_CLIP_CM,
};
pub use single::Env;
pub use snapshot::{fingerprint, TaskState, MAGIC as SNAPSHOT_MAGIC};
pub use spaces::BoxSpace;
pub use target_shape::{paper_targets, TargetShape, PAPER_VOLTAGES};
pub use task::{StepOutcome, Task};
pub use vector::{AutoresetMode, Batch, VecEnv};
