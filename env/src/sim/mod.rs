//! The crawl simulator: gaits as sequences of quasi-static phases, friction anchoring,
//! roofs and the roof loss of the design paper, procedural courses for training.

pub(crate) mod anchoring;
pub(crate) mod clearance;
pub(crate) mod course;
pub(crate) mod crawl;
pub(crate) mod cycle_memory;
pub(crate) mod exact_clearance;
pub(crate) mod fidelity;
pub(crate) mod gait;
pub(crate) mod report;
pub(crate) mod roof;
pub(crate) mod voltage_path;

pub use clearance::shape_clearance;
pub use course::{Course, CourseSpec, RoofFamily};
pub use crawl::{CrawlCounters, CrawlOptions, Crawler, CrawlerState, CycleReport, PhaseReport, PhaseSteps, StepRecord};
pub use exact_clearance::exact_clearance;
pub use fidelity::{CrawlShape, Fidelity, AUTO_SLOPE_THRESHOLD, CRAWL_ELASTICA_SEGMENTS};
pub use gait::{forward_states, Gait};
pub use roof::{
    Clearance, OpenSpec, PiecewiseSpec, Roof, RoofFile, RoofLoss, RoofSpec, SinusoidalSpec, SlantedSpec, StepSpec,
};
