//! The quasi-static soft-body model: a small-slope Euler–Bernoulli beam with free
//! curvature, gravity, point loads and unilateral contact with a ground and a roof.
//!
//! Start with [`ShapeProblem`] (the data), [`ShapeSolver`] (the solve) and [`Shape`] (the
//! result).

pub(crate) mod active_set;
pub(crate) mod contact;
pub(crate) mod continuation;
pub(crate) mod element;
pub(crate) mod events;
pub(crate) mod features;
pub(crate) mod mesh;
pub(crate) mod newton;
pub(crate) mod obstacle;
pub(crate) mod peel;
pub(crate) mod placed;
pub(crate) mod problem;
pub(crate) mod sensitivity;
pub(crate) mod shape;
pub(crate) mod solver;
pub(crate) mod structure;
pub(crate) mod system;
pub(crate) mod tolerances;

pub use contact::{Contact, ContactKind};
pub use mesh::Side;
pub use obstacle::ObstacleProfile;
pub use problem::{Cell, PointLoad, ShapeProblem, Support, SupportKind};
pub use sensitivity::{Perturbation, Sensitivity};
pub use shape::{Shape, SolveStats};
pub use solver::{ShapeSolver, SolverOptions};
