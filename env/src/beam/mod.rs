//! The quasi-static soft-body model: a small-slope Euler–Bernoulli beam with free
//! curvature, gravity, point loads and unilateral contact with a ground and a roof.
//!
//! Start with [`ShapeProblem`] (the data), [`ShapeSolver`] (the solve) and [`Shape`] (the
//! result).

pub mod active_set;
pub mod contact;
pub mod element;
pub mod events;
pub mod features;
pub mod mesh;
pub mod newton;
pub mod obstacle;
pub mod peel;
pub mod problem;
pub mod sensitivity;
pub mod shape;
pub mod solver;
pub mod structure;
pub mod system;
pub mod tolerances;

pub use contact::{Contact, ContactKind};
pub use mesh::Side;
pub use obstacle::ObstacleProfile;
pub use problem::{Cell, PointLoad, ShapeProblem, Support, SupportKind};
pub use sensitivity::{Perturbation, Sensitivity};
pub use shape::{Shape, SolveStats};
pub use solver::{ShapeSolver, SolverOptions};
