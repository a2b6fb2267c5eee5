//! The JSON parts of the environment protocol: the server's spec, a `make` request and the
//! description of a made group. JSON is used only here (and for errors), never on the step
//! path.

use serde::{Deserialize, Serialize};

/// A float32 box: what `gymnasium.spaces.Box` needs to be rebuilt.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxSpec {
    /// Lower bounds.
    pub low: Vec<f32>,
    /// Upper bounds.
    pub high: Vec<f32>,
    /// What each entry is (may be empty).
    #[serde(default)]
    pub labels: Vec<String>,
}

/// One environment option: its name, JSON type, meaning and the tasks it applies to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptionSpec {
    /// The keyword (`"substeps"`).
    pub name: String,
    /// The JSON type(s) it takes (`"integer"`, `"number"`, `"string"`, `"string or list of strings"`, …).
    #[serde(rename = "type")]
    pub kind: String,
    /// What it does.
    pub doc: String,
    /// The tasks that take it.
    pub tasks: Vec<String>,
}

/// One hosted task with its default spaces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskSpec {
    /// Task name (`"RoofCrawl"`).
    pub name: String,
    /// Observation box with the default options.
    pub observation_space: BoxSpec,
    /// Action box (one entry per actuator).
    pub action_space: BoxSpec,
}

/// The server's limits and timeouts (its configuration's `limits`, and what the spec reports
/// so clients can stay inside them). Missing keys take the defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LimitsSpec {
    /// Most groups one client may hold open.
    pub max_groups_per_client: usize,
    /// Most environments, over all groups of all clients.
    pub max_envs_per_server: usize,
    /// Most environments in one group.
    pub max_envs_per_group: usize,
    /// Largest frame accepted (bytes).
    pub max_frame_bytes: usize,
    /// A group unused this long is closed (s).
    pub idle_timeout_s: f64,
    /// A request waiting longer than this for its turn is answered with a timeout error (s).
    pub request_timeout_s: f64,
    /// Queued requests per group beyond which new ones are refused as busy.
    pub queue_per_group: usize,
    /// A group whose owner's liveliness token is not seen this long after it was made is
    /// closed (s): the owner died before the server heard of it.
    pub owner_grace_s: f64,
    /// A client whose liveliness token disappeared keeps its groups this long, and loses
    /// them only if the token has not come back (s): Zenoh re-establishes a dropped link
    /// within milliseconds, and a client is not dead because its link flapped.
    pub reconnect_grace_s: f64,
    /// A step that reaches an idle group whose last step took at most this long is run and
    /// answered in the network callback that brought it, without a hand-over to the group's
    /// thread (ms; 0: every request goes through the group's thread).
    pub inline_budget_ms: f64,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        LimitsSpec {
            max_groups_per_client: 8,
            max_envs_per_server: 1024,
            max_envs_per_group: 1024,
            max_frame_bytes: crate::DEFAULT_MAX_FRAME,
            idle_timeout_s: 600.0,
            request_timeout_s: 30.0,
            queue_per_group: 8,
            owner_grace_s: 10.0,
            reconnect_grace_s: 2.0,
            inline_budget_ms: 2.0,
        }
    }
}

/// Build information of the server binary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BuildSpec {
    /// `debug` or `release`.
    pub profile: String,
    /// Target triple family (`linux-x86_64`).
    pub target: String,
    /// The zenoh crate version it links.
    pub zenoh_version: String,
}

/// What the `spec` queryable answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServerSpec {
    /// The wire protocol version ([`crate::PROTOCOL_VERSION`]).
    pub protocol_version: u16,
    /// The server's crate version.
    pub server_version: String,
    /// The server's id (the key-expression chunk after the namespace).
    pub server_id: String,
    /// Build details.
    pub build: BuildSpec,
    /// Hosted tasks.
    pub tasks: Vec<TaskSpec>,
    /// Every environment option.
    pub options: Vec<OptionSpec>,
    /// Autoreset mode names (`NextStep`, `SameStep`, `Disabled`).
    pub autoreset_modes: Vec<String>,
    /// Frames per second of rendered episodes (gymnasium's `render_fps`).
    pub render_fps: u32,
    /// The server's limits.
    pub limits: LimitsSpec,
}

/// The body of a `make` request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MakeRequest {
    /// Task name.
    pub task: String,
    /// Number of environments.
    pub num_envs: u32,
    /// The task's keyword options (a JSON object, as `gymnasium.make` takes them).
    #[serde(default = "empty_object")]
    pub options: serde_json::Value,
    /// Autoreset mode name.
    #[serde(default = "next_step")]
    pub autoreset_mode: String,
    /// Step limit of an episode (None: none).
    #[serde(default)]
    pub max_episode_steps: Option<u64>,
    /// Seed of environment 0 at the first reset without seeds (environment i gets `seed + i`).
    #[serde(default)]
    pub seed: Option<u64>,
}

fn empty_object() -> serde_json::Value {
    serde_json::Value::Object(Default::default())
}

fn next_step() -> String {
    "NextStep".to_string()
}

/// What a `make` reply describes: the group the caller now owns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupInfo {
    /// The group's id (in the key expressions of its operations).
    pub group_id: u64,
    /// Task name.
    pub task: String,
    /// Number of environments.
    pub num_envs: u32,
    /// One environment's observation box.
    pub observation_space: BoxSpec,
    /// The observation's fields in order (name, start, len, unit, low, high, description,
    /// positions), as the core's `ObservationLayout::to_json`; empty from an older server.
    #[serde(default)]
    pub observation_layout: serde_json::Value,
    /// One environment's action box.
    pub action_space: BoxSpec,
    /// Autoreset mode name.
    pub autoreset_mode: String,
    /// Step limit.
    pub max_episode_steps: Option<u64>,
    /// gymnasium's `render_fps`.
    pub render_fps: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn make_requests_default_their_optional_keys_and_refuse_unknown_ones() {
        let m: MakeRequest = serde_json::from_str(r#"{"task": "Gait", "num_envs": 3}"#).unwrap();
        assert_eq!((m.autoreset_mode.as_str(), m.max_episode_steps, m.seed), ("NextStep", None, None));
        assert!(m.options.as_object().unwrap().is_empty());
        let e = serde_json::from_str::<MakeRequest>(r#"{"task": "Gait", "num_envs": 3, "sed": 1}"#).unwrap_err();
        assert!(e.to_string().contains("sed"), "{e}");
    }
}
