//! The crawl simulator: gaits as sequences of quasi-static phases, friction anchoring,
//! roofs and the roof loss of the design paper, procedural courses for training.

pub mod anchoring;
pub mod clearance;
pub mod course;
pub mod crawl;
pub mod cycle_memory;
pub mod gait;
pub mod roof;
pub mod voltage_path;
