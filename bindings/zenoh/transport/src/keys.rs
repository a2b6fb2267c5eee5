//! Key expressions of the protocol, under the versioned namespace `inchworm/v1`:
//!
//! | key | what |
//! |---|---|
//! | `inchworm/v1/<server>/spec` | queryable: the server's spec |
//! | `inchworm/v1/<server>/make` | queryable: a new group |
//! | `inchworm/v1/<server>/group/<group>/<op>` | queryable: `reset`, `step`, `get_state`, `set_state`, `render`, `outcomes`, `close` |
//! | `inchworm/v1/<server>/alive` | liveliness token of a server |
//! | `inchworm/v1/clients/<client>` | liveliness token of a client (16 hex digits) |
//! | `inchworm/v1/robot/<rig>/…` | the robot rigs' keys (`inchworm-rig`): no server may take `robot` |

use crate::error::{RemoteError, RemoteResult};
use inchworm_wire::Kind;

/// The namespace, with the protocol's major version.
pub const NAMESPACE: &str = "inchworm/v1";

/// The chunk under which clients declare their liveliness tokens (no server may take it).
pub const CLIENTS_CHUNK: &str = "clients";

/// The chunk under which the robot rigs' keys lie (no server may take it: a server's
/// queryable `inchworm/v1/robot/**` would answer the rigs' queries).
pub const ROBOTS_CHUNK: &str = "robot";

/// Checks a server id: 1–64 ASCII letters, digits, `-` or `_`, not `clients` nor `robot`.
pub fn check_server_id(id: &str) -> RemoteResult<()> {
    let ok_chars = id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if id.is_empty() || id.len() > 64 || !ok_chars || id == CLIENTS_CHUNK || id == ROBOTS_CHUNK {
        return Err(RemoteError::config(
            "server id",
            format!(
                "'{id}' must be 1-64 letters, digits, '-' or '_' (and not '{CLIENTS_CHUNK}' nor '{ROBOTS_CHUNK}', \
                 reserved for clients and robot rigs)"
            ),
        ));
    }
    Ok(())
}

/// A default server id: the host name and process id, sanitised.
pub fn default_server_id() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_else(|_| "host".into());
    let host: String = host.trim().chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).take(40).collect();
    format!("{}-{}", if host.is_empty() { "host" } else { &host }, std::process::id())
}

/// The key of a server-level operation (`spec`, `make`).
pub fn server_key(server: &str, kind: Kind) -> String {
    format!("{NAMESPACE}/{server}/{}", kind.name())
}

/// The key of a group operation.
pub fn group_key(server: &str, group: u64, kind: Kind) -> String {
    format!("{NAMESPACE}/{server}/group/{group}/{}", kind.name())
}

/// Everything a server answers (its queryable's key expression).
pub fn server_queryable(server: &str) -> String {
    format!("{NAMESPACE}/{server}/**")
}

/// A server's liveliness token.
pub fn server_token(server: &str) -> String {
    format!("{NAMESPACE}/{server}/alive")
}

/// Every server's liveliness token.
pub fn all_server_tokens() -> String {
    format!("{NAMESPACE}/*/alive")
}

/// A client's liveliness token.
pub fn client_token(client: u64) -> String {
    format!("{NAMESPACE}/{CLIENTS_CHUNK}/{client:016x}")
}

/// Every client's liveliness token.
pub fn all_client_tokens() -> String {
    format!("{NAMESPACE}/{CLIENTS_CHUNK}/*")
}

/// The client id of a client token's key, if it is one.
pub fn client_of_token(key: &str) -> Option<u64> {
    let hex = key.strip_prefix(NAMESPACE)?.strip_prefix('/')?.strip_prefix(CLIENTS_CHUNK)?.strip_prefix('/')?;
    (hex.len() == 16).then(|| u64::from_str_radix(hex, 16).ok()).flatten()
}

/// The server id of a server token's key, if it is one.
pub fn server_of_token(key: &str) -> Option<&str> {
    let rest = key.strip_prefix(NAMESPACE)?.strip_prefix('/')?;
    let id = rest.strip_suffix("/alive")?;
    check_server_id(id).ok().map(|()| id)
}

/// What a key addressed to `server` asks for: the operation and, for group operations, the
/// group id. `None` for keys that are not the protocol's.
pub fn parse_request_key(server: &str, key: &str) -> Option<(Kind, Option<u64>)> {
    let rest = key.strip_prefix(NAMESPACE)?.strip_prefix('/')?.strip_prefix(server)?.strip_prefix('/')?;
    let parts: Vec<&str> = rest.split('/').collect();
    match parts.as_slice() {
        [op] => Kind::from_name(op).filter(|k| !k.is_group_op()).map(|k| (k, None)),
        ["group", id, op] => {
            let kind = Kind::from_name(op).filter(|k| k.is_group_op())?;
            let id = id.parse::<u64>().ok().filter(|&g| g != 0)?;
            Some((kind, Some(id)))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_back() {
        assert_eq!(parse_request_key("a", &server_key("a", Kind::Make)), Some((Kind::Make, None)));
        assert_eq!(parse_request_key("a", &group_key("a", 12, Kind::Step)), Some((Kind::Step, Some(12))));
        assert_eq!(parse_request_key("a", "inchworm/v1/a/group/12/make"), None);
        assert_eq!(parse_request_key("a", "inchworm/v1/a/step"), None);
        assert_eq!(parse_request_key("a", "inchworm/v1/b/spec"), None);
        assert_eq!(parse_request_key("a", "inchworm/v1/a/group/x/step"), None);
        assert_eq!(client_of_token(&client_token(0xabc)), Some(0xabc));
        assert_eq!(client_of_token("inchworm/v1/clients/xyz"), None);
        assert_eq!(server_of_token(&server_token("rig-1")), Some("rig-1"));
    }

    #[test]
    fn server_ids_are_checked() {
        assert!(check_server_id("rig_1-a").is_ok());
        assert!(check_server_id(&default_server_id()).is_ok());
        for bad in ["", "a/b", "*", "clients", "robot", "a b", &"x".repeat(65)] {
            assert!(check_server_id(bad).is_err(), "{bad}");
        }
    }
}
