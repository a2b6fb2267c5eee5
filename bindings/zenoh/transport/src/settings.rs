//! How a server or client session reaches the network, and the Zenoh configuration made
//! from it. The defaults are safe: a server listens on `tcp/127.0.0.1:7447` only, a client
//! listens nowhere and connects to that endpoint, multicast scouting and gossip are off (Zenoh's
//! own defaults listen on every interface and scout by multicast; they are never used).
//!
//! Settings come from a JSON5 file (the `network` object of the server's or client's file),
//! then `INCHWORM_*` environment variables, then command-line flags, each overriding the
//! last. A multi-host deployment sets `mode: "client"` and `connect` to a router, and adds
//! `tls`, `auth` and `access_control` (Zenoh's own ACL object, passed through as is).

use crate::error::{RemoteError, RemoteResult};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

/// The default endpoint of a server (and the one a client connects to).
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// Default lease (ms): a peer silent this long is considered gone (its groups reaped).
pub const DEFAULT_LEASE_MS: u64 = 5000;

/// Which side a session is on (their defaults differ).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// A server: listens.
    Server,
    /// A client: connects.
    Client,
}

/// Zenoh's session modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Talks directly to the peers it connects to or that connect to it (the default).
    Peer,
    /// Talks through the one router it connects to (multi-host deployments).
    Client,
    /// Routes for others (a router-mode session started by a test or a deployment).
    Router,
}

/// TLS files (PEM). A client needs `root_ca_certificate`; a server `listen_certificate` and
/// `listen_private_key`; mutual TLS adds `enable_mtls` and the `connect_*` pair on clients.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TlsSettings {
    /// The certificate authority that signed the peer's certificate.
    pub root_ca_certificate: Option<String>,
    /// A listener's certificate.
    pub listen_certificate: Option<String>,
    /// A listener's private key.
    pub listen_private_key: Option<String>,
    /// A connecting side's certificate (mutual TLS).
    pub connect_certificate: Option<String>,
    /// A connecting side's private key (mutual TLS).
    pub connect_private_key: Option<String>,
    /// Require certificates from connecting peers.
    pub enable_mtls: Option<bool>,
    /// Check that the certificate names the host connected to (default true).
    pub verify_name_on_connect: Option<bool>,
}

/// User/password authentication: the credentials this side presents, and (on a server or
/// router) the file of accepted `user:password` lines.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AuthSettings {
    /// User name presented.
    pub user: Option<String>,
    /// Password presented.
    pub password: Option<String>,
    /// Accepted credentials, one `user:password` a line.
    pub dictionary_file: Option<String>,
}

/// Network settings of one session.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSettings {
    /// Session mode (default `peer`).
    pub mode: Option<Mode>,
    /// Endpoints to listen on (server default `[tcp/127.0.0.1:7447]`, client default none).
    pub listen: Option<Vec<String>>,
    /// Endpoints to connect to (server default none, client default `[tcp/127.0.0.1:7447]`).
    pub connect: Option<Vec<String>>,
    /// Multicast scouting (default off; turning it on announces the session on the LAN).
    pub multicast_scouting: Option<bool>,
    /// Lease (ms) after which a silent peer is dropped (default 5000).
    pub lease_ms: Option<u64>,
    /// TLS (for `tls/…` endpoints).
    pub tls: Option<TlsSettings>,
    /// User/password authentication.
    pub auth: Option<AuthSettings>,
    /// Zenoh's `access_control` object, as documented by Zenoh.
    pub access_control: Option<Value>,
    /// Raw Zenoh settings, `"path/to/key": value`, applied last (an escape hatch).
    pub zenoh: Option<Map<String, Value>>,
}

impl NetworkSettings {
    /// Overrides from the environment: `INCHWORM_MODE`, `INCHWORM_LISTEN` and
    /// `INCHWORM_CONNECT` (comma-separated endpoints), `INCHWORM_USER`, `INCHWORM_PASSWORD`,
    /// `INCHWORM_TLS_ROOT_CA`, and `INCHWORM_ZENOH_OVERRIDE` (`path/key=json5;path2=json5`).
    pub fn apply_env(&mut self) -> RemoteResult<()> {
        self.apply_vars(|name| std::env::var(name).ok())
    }

    /// [`NetworkSettings::apply_env`] with variables from `var` (testable without the process env).
    pub fn apply_vars(&mut self, var: impl Fn(&str) -> Option<String>) -> RemoteResult<()> {
        let list = |v: String| v.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
        if let Some(m) = var("INCHWORM_MODE") {
            self.mode =
                Some(serde_json::from_value(Value::String(m.clone())).map_err(|_| {
                    RemoteError::config("INCHWORM_MODE", format!("'{m}' is not peer, client or router"))
                })?);
        }
        if let Some(v) = var("INCHWORM_LISTEN") {
            self.listen = Some(list(v));
        }
        if let Some(v) = var("INCHWORM_CONNECT") {
            self.connect = Some(list(v));
        }
        let auth = |s: &mut Self| s.auth.get_or_insert_with(AuthSettings::default).clone();
        if let Some(u) = var("INCHWORM_USER") {
            self.auth = Some(AuthSettings { user: Some(u), ..auth(self) });
        }
        if let Some(p) = var("INCHWORM_PASSWORD") {
            self.auth = Some(AuthSettings { password: Some(p), ..auth(self) });
        }
        if let Some(ca) = var("INCHWORM_TLS_ROOT_CA") {
            self.tls.get_or_insert_with(TlsSettings::default).root_ca_certificate = Some(ca);
        }
        if let Some(text) = var("INCHWORM_ZENOH_OVERRIDE") {
            let raw = self.zenoh.get_or_insert_with(Map::new);
            for item in text.split(';').map(str::trim).filter(|s| !s.is_empty()) {
                let (key, value) = item.split_once('=').ok_or_else(|| {
                    RemoteError::config("INCHWORM_ZENOH_OVERRIDE", format!("'{item}' is not key=value"))
                })?;
                let value: Value = json5::from_str(value).map_err(|e| {
                    RemoteError::config("INCHWORM_ZENOH_OVERRIDE", format!("value of '{key}' is not JSON5: {e}"))
                })?;
                raw.insert(key.trim().to_string(), value);
            }
        }
        Ok(())
    }

    /// The endpoints this side will listen on (a session in client mode listens nowhere).
    pub fn listen_endpoints(&self, side: Side) -> Vec<String> {
        self.listen.clone().unwrap_or_else(|| match (side, self.mode) {
            (Side::Server, None | Some(Mode::Peer | Mode::Router)) => vec![DEFAULT_ENDPOINT.to_string()],
            _ => Vec::new(),
        })
    }

    /// The endpoints this side will connect to.
    pub fn connect_endpoints(&self, side: Side) -> Vec<String> {
        self.connect.clone().unwrap_or_else(|| match side {
            Side::Server => Vec::new(),
            Side::Client => vec![DEFAULT_ENDPOINT.to_string()],
        })
    }

    /// The Zenoh configuration as JSON (what [`NetworkSettings::zenoh_config`] loads).
    pub fn zenoh_json(&self, side: Side) -> Value {
        let mode = self.mode.unwrap_or(Mode::Peer);
        let mut link = json!({ "tx": { "lease": self.lease_ms.unwrap_or(DEFAULT_LEASE_MS), "keep_alive": 4 } });
        if let Some(tls) = &self.tls {
            link["tls"] = strip_nulls(serde_json::to_value(tls).expect("TLS settings serialise"));
        }
        let mut config = json!({
            "mode": mode,
            "listen": { "endpoints": self.listen_endpoints(side) },
            "connect": {
                "endpoints": self.connect_endpoints(side),
                "retry": { "period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2 },
            },
            "scouting": {
                "multicast": { "enabled": self.multicast_scouting.unwrap_or(false) },
                "gossip": { "enabled": false },
            },
            "transport": { "link": link },
        });
        if let Some(auth) = &self.auth {
            config["transport"]["auth"] =
                json!({ "usrpwd": strip_nulls(serde_json::to_value(auth).expect("auth settings serialise")) });
        }
        if let Some(acl) = &self.access_control {
            config["access_control"] = acl.clone();
        }
        config
    }

    /// The Zenoh configuration of this side.
    pub fn zenoh_config(&self, side: Side) -> RemoteResult<zenoh::Config> {
        if let Some(a) = &self.auth {
            if a.user.is_some() != a.password.is_some() {
                return Err(RemoteError::config("auth", "user and password go together: give both or neither"));
            }
        }
        let text = self.zenoh_json(side).to_string();
        let mut config = zenoh::Config::from_json5(&text)
            .map_err(|e| RemoteError::config("network settings", format!("Zenoh refuses them: {e}")))?;
        for (key, value) in self.zenoh.iter().flatten() {
            config
                .insert_json5(key, &value.to_string())
                .map_err(|e| RemoteError::config(format!("zenoh setting '{key}'"), e.to_string()))?;
        }
        Ok(config)
    }
}

/// Drops `null` members so Zenoh keeps its defaults for them.
fn strip_nulls(mut v: Value) -> Value {
    if let Value::Object(map) = &mut v {
        map.retain(|_, x| !x.is_null());
    }
    v
}

/// True if `endpoint` (`proto/host:port[#…]`) names a loopback address.
pub fn is_loopback_endpoint(endpoint: &str) -> bool {
    let Some((_, addr)) = endpoint.split_once('/') else { return false };
    let addr = addr.split(['#', '?']).next().unwrap_or(addr);
    let host = match addr.rsplit_once(':') {
        Some((h, _)) => h.trim_start_matches('[').trim_end_matches(']'),
        None => addr,
    };
    host == "localhost"
        || host.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_loopback())
        || endpoint.starts_with("unixsock-stream/")
}

/// Reads a JSON5 file into `T`, naming the file in errors.
pub fn read_json5<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> RemoteResult<T> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RemoteError::config(format!("config file {}", path.display()), format!("cannot read: {e}")))?;
    json5::from_str(&text).map_err(|e| RemoteError::config(format!("config file {}", path.display()), e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_listen_and_connect_on_loopback_only_without_multicast() {
        let s = NetworkSettings::default();
        for side in [Side::Server, Side::Client] {
            let j = s.zenoh_json(side);
            let endpoints: Vec<&Value> =
                ["listen", "connect"].iter().flat_map(|k| j[k]["endpoints"].as_array().unwrap()).collect();
            assert!(endpoints.iter().all(|e| is_loopback_endpoint(e.as_str().unwrap())), "{side:?}: {j}");
            assert_eq!(j["scouting"]["multicast"]["enabled"], json!(false));
            assert_eq!(j["scouting"]["gossip"]["enabled"], json!(false));
            assert_eq!(j["mode"], json!("peer"));
        }
        assert_eq!(s.listen_endpoints(Side::Server), vec![DEFAULT_ENDPOINT]);
        assert!(s.listen_endpoints(Side::Client).is_empty());
        assert_eq!(s.connect_endpoints(Side::Client), vec![DEFAULT_ENDPOINT]);
        // Zenoh accepts the configuration, and reads back what was asked (not its own defaults).
        let c = s.zenoh_config(Side::Server).unwrap();
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert_eq!(c.get_json("listen/endpoints").unwrap(), format!("[\"{DEFAULT_ENDPOINT}\"]"));
        let c = s.zenoh_config(Side::Client).unwrap();
        assert_eq!(c.get_json("listen/endpoints").unwrap(), "[]");
    }

    #[test]
    fn loopback_endpoints_are_recognised() {
        for ep in ["tcp/127.0.0.1:7447", "tls/localhost:1", "tcp/[::1]:7447", "tcp/127.3.0.1:1#iface=lo"] {
            assert!(is_loopback_endpoint(ep), "{ep}");
        }
        for ep in ["tcp/0.0.0.0:7447", "tcp/[::]:0", "tcp/10.0.0.1:7447", "garbage"] {
            assert!(!is_loopback_endpoint(ep), "{ep}");
        }
    }

    #[test]
    fn environment_overrides_and_raw_settings_apply() {
        let mut s = NetworkSettings::default();
        let vars = |name: &str| match name {
            "INCHWORM_MODE" => Some("client".to_string()),
            "INCHWORM_CONNECT" => Some("tcp/10.0.0.1:7447, tcp/10.0.0.2:7447".to_string()),
            "INCHWORM_USER" => Some("trainer".to_string()),
            "INCHWORM_PASSWORD" => Some("s3cret".to_string()),
            "INCHWORM_ZENOH_OVERRIDE" => Some("queries_default_timeout=2500".to_string()),
            _ => None,
        };
        s.apply_vars(vars).unwrap();
        assert_eq!(s.mode, Some(Mode::Client));
        assert_eq!(s.connect_endpoints(Side::Client).len(), 2);
        assert_eq!(s.auth.as_ref().unwrap().user.as_deref(), Some("trainer"));
        let c = s.zenoh_config(Side::Client).unwrap();
        assert_eq!(c.get_json("queries_default_timeout").unwrap(), "2500");
        assert_eq!(c.get_json("transport/auth/usrpwd/user").unwrap(), "\"trainer\"");
        let mut half = NetworkSettings::default();
        half.apply_vars(|name| (name == "INCHWORM_USER").then(|| "trainer".to_string())).unwrap();
        assert!(half.zenoh_config(Side::Client).unwrap_err().to_string().contains("user and password"));
        let bad = |name: &str| (name == "INCHWORM_MODE").then(|| "hub".to_string());
        assert!(NetworkSettings::default().apply_vars(bad).unwrap_err().to_string().contains("INCHWORM_MODE"));
        let mut s = NetworkSettings {
            zenoh: Some(Map::from_iter([("no/such/key".to_string(), json!(1))])),
            ..Default::default()
        };
        s.lease_ms = Some(1000);
        assert!(s.zenoh_config(Side::Server).unwrap_err().to_string().contains("no/such/key"));
    }
}
