//! Pictures of the robot: SVG profiles for reports and the CLI, RGB frames for the
//! environments.

pub mod camera;
pub(crate) mod chart;
mod clip;
pub mod raster;
pub mod robot_scene;
pub mod scene;
pub mod svg;
