//! The server's configuration: a JSON5 file (`--config`, or `INCHWORM_CONFIG`), then
//! `INCHWORM_*` environment variables, then command-line flags. Defaults are safe: listen on
//! `tcp/127.0.0.1:7447` only, multicast scouting off (see [`inchworm_zenoh::settings`]).
//!
//! ```json5
//! {
//!   server_id: "rig-a",
//!   threads: 2,
//!   network: { listen: ["tcp/127.0.0.1:7447"] },
//!   limits: { max_groups_per_client: 8, max_envs_per_server: 1024, idle_timeout_s: 600 },
//! }
//! ```

use inchworm_wire::LimitsSpec;
use inchworm_zenoh::keys;
use inchworm_zenoh::settings::read_json5;
use inchworm_zenoh::{NetworkSettings, RemoteError, RemoteResult};
use serde::Deserialize;
use std::path::Path;
use std::time::Duration;

/// The server's limits and timeouts: one definition, the protocol's (reported by the spec).
pub type Limits = LimitsSpec;

/// What the server needs of its limits besides the values.
pub trait LimitsExt {
    /// Checks every limit is usable.
    fn check(&self) -> RemoteResult<()>;
    /// The idle timeout.
    fn idle_timeout(&self) -> Duration;
    /// The request timeout.
    fn request_timeout(&self) -> Duration;
    /// The owner grace.
    fn owner_grace(&self) -> Duration;
    /// The reconnect grace.
    fn reconnect_grace(&self) -> Duration;
    /// The inline budget of a step.
    fn inline_budget(&self) -> Duration;
}

impl LimitsExt for Limits {
    fn check(&self) -> RemoteResult<()> {
        let counts = [
            ("max_groups_per_client", self.max_groups_per_client),
            ("max_envs_per_server", self.max_envs_per_server),
            ("max_envs_per_group", self.max_envs_per_group),
            ("queue_per_group", self.queue_per_group),
        ];
        for (name, v) in counts {
            if v == 0 {
                return Err(RemoteError::config(format!("limit {name}"), "must be at least 1"));
            }
        }
        if self.max_frame_bytes < 4096 {
            return Err(RemoteError::config("limit max_frame_bytes", "must be at least 4096"));
        }
        for (name, v) in [
            ("idle_timeout_s", self.idle_timeout_s),
            ("request_timeout_s", self.request_timeout_s),
            ("owner_grace_s", self.owner_grace_s),
            ("reconnect_grace_s", self.reconnect_grace_s),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1e9) {
                return Err(RemoteError::config(
                    format!("limit {name}"),
                    format!("{v} must be a positive number of seconds"),
                ));
            }
        }
        let budget = self.inline_budget_ms;
        if !(budget.is_finite() && (0.0..1e6).contains(&budget)) {
            return Err(RemoteError::config(
                "limit inline_budget_ms",
                format!("{budget} must be a number of milliseconds, 0 or more"),
            ));
        }
        Ok(())
    }

    fn idle_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.idle_timeout_s)
    }

    fn request_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.request_timeout_s)
    }

    fn owner_grace(&self) -> Duration {
        Duration::from_secs_f64(self.owner_grace_s)
    }

    fn reconnect_grace(&self) -> Duration {
        Duration::from_secs_f64(self.reconnect_grace_s)
    }

    fn inline_budget(&self) -> Duration {
        Duration::from_secs_f64(self.inline_budget_ms / 1e3)
    }
}

/// Reads the `limits` object of a configuration file, refusing keys the limits do not have
/// (the protocol's type accepts them, for compatibility; a file must not).
fn strict_limits<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Limits, D::Error> {
    use serde::de::Error;
    let value = serde_json::Value::deserialize(d)?;
    let known = serde_json::to_value(Limits::default()).map_err(D::Error::custom)?;
    if let (Some(given), Some(known)) = (value.as_object(), known.as_object()) {
        if let Some(k) = given.keys().find(|k| !known.contains_key(*k)) {
            let names: Vec<&String> = known.keys().collect();
            return Err(D::Error::custom(format!("unknown limit '{k}' (limits are {names:?})")));
        }
    }
    serde_json::from_value(value).map_err(D::Error::custom)
}

/// Everything the server is configured with.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServerConfig {
    /// The server's id in key expressions (default: host name and process id).
    pub server_id: Option<String>,
    /// Simulator worker threads (default: one per core).
    pub threads: Option<usize>,
    /// Network settings.
    pub network: NetworkSettings,
    /// Limits and timeouts.
    #[serde(deserialize_with = "strict_limits")]
    pub limits: Limits,
}

impl ServerConfig {
    /// The configuration of a JSON5 file.
    pub fn from_file(path: &Path) -> RemoteResult<ServerConfig> {
        read_json5(path)
    }

    /// Applies the environment: the network variables of [`NetworkSettings::apply_env`] and
    /// `INCHWORM_SERVER_ID`, `INCHWORM_THREADS`, `INCHWORM_IDLE_TIMEOUT_S`,
    /// `INCHWORM_REQUEST_TIMEOUT_S`, `INCHWORM_MAX_GROUPS_PER_CLIENT`, `INCHWORM_MAX_ENVS`,
    /// `INCHWORM_INLINE_BUDGET_MS`.
    pub fn apply_vars(&mut self, var: impl Fn(&str) -> Option<String>) -> RemoteResult<()> {
        self.network.apply_vars(&var)?;
        if let Some(id) = var("INCHWORM_SERVER_ID") {
            self.server_id = Some(id);
        }
        let number = |name: &str| -> RemoteResult<Option<f64>> {
            var(name)
                .map(|v| {
                    v.trim().parse::<f64>().map_err(|_| RemoteError::config(name, format!("'{v}' is not a number")))
                })
                .transpose()
        };
        if let Some(t) = number("INCHWORM_THREADS")? {
            self.threads = Some(t as usize);
        }
        if let Some(t) = number("INCHWORM_IDLE_TIMEOUT_S")? {
            self.limits.idle_timeout_s = t;
        }
        if let Some(t) = number("INCHWORM_REQUEST_TIMEOUT_S")? {
            self.limits.request_timeout_s = t;
        }
        if let Some(g) = number("INCHWORM_MAX_GROUPS_PER_CLIENT")? {
            self.limits.max_groups_per_client = g as usize;
        }
        if let Some(e) = number("INCHWORM_MAX_ENVS")? {
            self.limits.max_envs_per_server = e as usize;
        }
        if let Some(b) = number("INCHWORM_INLINE_BUDGET_MS")? {
            self.limits.inline_budget_ms = b;
        }
        Ok(())
    }

    /// The server id (the configured one, checked, or the default).
    pub fn resolved_id(&self) -> RemoteResult<String> {
        let id = self.server_id.clone().unwrap_or_else(keys::default_server_id);
        keys::check_server_id(&id)?;
        Ok(id)
    }

    /// Checks everything that can be checked before starting.
    pub fn check(&self) -> RemoteResult<()> {
        self.resolved_id()?;
        self.limits.check()?;
        if self.threads == Some(0) {
            return Err(RemoteError::config("threads", "must be at least 1"));
        }
        for ep in self.network.listen_endpoints(inchworm_zenoh::Side::Server) {
            if ep.split(['#', '?']).next().is_some_and(|e| e.ends_with(":0")) {
                return Err(RemoteError::config(
                    format!("listen endpoint {ep}"),
                    "port 0 is not supported: the ready line must name the real port",
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_and_variables_configure_the_server() {
        let dir = std::env::temp_dir().join(format!("inchworm-serve-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("server.json5");
        std::fs::write(&path, "{ server_id: 'rig-a', // a comment\n limits: { idle_timeout_s: 5 }, network: { listen: ['tcp/127.0.0.1:7500'] } }").unwrap();
        let mut c = ServerConfig::from_file(&path).unwrap();
        assert_eq!((c.resolved_id().unwrap().as_str(), c.limits.idle_timeout_s), ("rig-a", 5.0));
        assert_eq!(c.limits.max_groups_per_client, Limits::default().max_groups_per_client);
        c.apply_vars(|n| (n == "INCHWORM_REQUEST_TIMEOUT_S").then(|| "2.5".to_string())).unwrap();
        assert_eq!(c.limits.request_timeout_s, 2.5);
        c.check().unwrap();
        std::fs::write(&path, "{ limits: { idle_timeout: 5 } }").unwrap();
        assert!(ServerConfig::from_file(&path).unwrap_err().to_string().contains("idle_timeout"));
        let e = c.clone().apply_vars(|n| (n == "INCHWORM_MAX_ENVS").then(|| "many".into())).unwrap_err();
        assert!(e.to_string().contains("INCHWORM_MAX_ENVS"), "{e}");
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn bad_limits_and_endpoints_are_refused() {
        let mut c = ServerConfig::default();
        c.limits.request_timeout_s = f64::NAN;
        assert!(c.check().unwrap_err().to_string().contains("request_timeout_s"));
        let mut c = ServerConfig::default();
        c.network.listen = Some(vec!["tcp/127.0.0.1:0".into()]);
        assert!(c.check().unwrap_err().to_string().contains("port 0"));
        let mut c = ServerConfig::default();
        c.limits.inline_budget_ms = -1.0;
        assert!(c.check().unwrap_err().to_string().contains("inline_budget_ms"));
        c.limits.inline_budget_ms = 0.0;
        c.check().unwrap();
        let mut c = ServerConfig::default();
        c.network.listen = Some(vec!["tcp/127.0.0.1:0".into()]);
        assert!(c.check().unwrap_err().to_string().contains("port 0"));
        let c = ServerConfig { server_id: Some("a/b".into()), ..ServerConfig::default() };
        assert!(c.check().is_err());
    }
}
