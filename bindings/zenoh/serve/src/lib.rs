//! # inchworm-serve
//!
//! The environment server: hosts groups of the core's native vector environment
//! (`inchworm::rl::VecEnv`) behind Zenoh queryables, one query per batched operation, with
//! typed error replies, per-client isolation and limits, liveliness-based reaping, timeouts
//! and a graceful shutdown. The binary `inchworm-serve` wraps [`Server`]; clients are
//! `inchworm-zenoh`'s (Rust) and `inchworm.remote` (Python).

pub mod catalog;
pub mod config;
pub mod errors;
pub mod group;
pub mod mailbox;
pub mod server;
pub mod timing;

pub use config::{Limits, LimitsExt, ServerConfig};
pub use server::Server;
