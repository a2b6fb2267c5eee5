//! # inchworm-zenoh
//!
//! inchworm's remote protocol over Zenoh, without the physics: the session settings with
//! safe defaults ([`settings`]: loopback only, no multicast scouting; TLS, user/password and
//! access control for multi-host deployments), the key expressions ([`keys`]) and a Rust
//! client ([`client`]) that drives environment groups on `inchworm-serve` servers. The
//! messages themselves are `inchworm-wire`'s.
//!
//! ```no_run
//! use inchworm_zenoh::{Client, ClientOptions};
//! use inchworm_wire::MakeRequest;
//! let client = Client::connect(&ClientOptions::endpoint("tcp/127.0.0.1:7447")).unwrap();
//! let server = client.only_server().unwrap();
//! let request = MakeRequest {
//!     task: "RoofCrawl".into(), num_envs: 16, options: serde_json::json!({"substeps": 4}),
//!     autoreset_mode: "NextStep".into(), max_episode_steps: Some(1000), seed: Some(0),
//! };
//! let group = client.make(&server, &request).unwrap();
//! let obs = group.reset(None, None).unwrap();
//! let step = group.step(&vec![0.3; 16 * group.action_len()], false).unwrap();
//! # let _ = (obs, step);
//! ```

pub mod client;
pub mod error;
pub mod keys;
pub mod settings;

pub use client::{Client, ClientOptions, RemoteGroup};
pub use error::{RemoteError, RemoteResult};
pub use settings::{NetworkSettings, Side};
/// The Zenoh crate this one is built on (so dependents use the same version).
pub use zenoh;
