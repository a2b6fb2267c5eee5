//! # inchworm-rig
//!
//! The inchworm robot rig over Zenoh, sharing the wire layer (`inchworm-wire`) and the
//! session settings (`inchworm-zenoh`) with the environment server:
//!
//! - [`protocol`]: the rig's messages (commands, acknowledgements, frames, ramp reports,
//!   heartbeats, faults) and [`keys`]: where they travel (`inchworm/v1/robot/<id>/…`).
//! - [`ZenohRobot`]: a rig as a [`inchworm::plant::Plant`], so the core's interlocks, session
//!   log and tasks drive it like the in-process twin.
//! - [`RigSim`]: the core's twin behind the protocol (`inchworm-rig-sim`), so every test of
//!   the real path crosses a process boundary.
//! - [`controller`]: the rig's watch on its controller (a liveliness token per controller,
//!   a silence timeout): a rig whose controller goes ramps to 0 V on its own.
//! - [`pipe`]: the bridge `inchworm-robot-zenoh` runs for `inchworm replay --robot zenoh:<id>`
//!   (the core's CLI speaks its pipe protocol and never links Zenoh).

pub mod controller;
pub mod keys;
pub mod pipe;
pub mod protocol;
mod robot;
mod sections;
mod sim;

pub use robot::{RobotOptions, ZenohRobot};
pub use sim::{wire_error_of, RigSim, HEARTBEAT_PERIOD};

/// Where rigs listen by default (beside `inchworm-serve`'s 7447).
pub const DEFAULT_RIG_ENDPOINT: &str = "tcp/127.0.0.1:7448";
