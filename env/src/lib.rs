//! # inchworm
//!
//! The physics core of the inchworm project: a quasi-static soft-body model of a
//! five-actuator piezoelectric strip ([`beam`], [`robot`]), and the crawl simulator built on
//! it ([`sim`]), and the reinforcement-learning environments on top ([`rl`]). Units are SI
//! throughout.
//!
//! ```
//! use inchworm::robot::Robot;
//! let robot = Robot::default_robot();
//! let shape = robot.solve_shape(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
//! let (peak, _) = shape.peak();
//! assert!((peak - 0.014129).abs() < 5e-5);
//! ```

// Index loops over banded matrices and node arrays read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is the NaN-rejecting comparison, on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

pub mod beam;
// The background calibration α(x)ᵀV: one representation for the controller and the
// diagnostics (both depend on it; it depends on neither), public through `control`.
mod calibration;
pub mod control;
pub mod diagnose;
pub mod effects;
pub mod elastica;
pub mod error;
pub mod hardware;
pub mod math;
pub mod measure;
pub mod plant;
pub mod render;
pub mod rl;
pub mod robot;
pub mod sim;
pub mod summary;

pub use error::{Error, Result};
