//! Key expressions of the rig protocol, under `inchworm/v1/robot/<rig>/`:
//!
//! | key | who | what |
//! |---|---|---|
//! | `…/cmd` | replay → rig, put | a phase ramp to run ([`crate::protocol::RigCommand`]) |
//! | `…/ack` | rig → replay, put | a command accepted (or refused, with a typed error) |
//! | `…/vision` | rig → replay, put | one camera frame per sample of a ramp ([`crate::protocol::VisionFrame`]) |
//! | `…/done` | rig → replay, put | a ramp finished: its report (or the fault that stopped it) |
//! | `…/heartbeat` | rig → replay, put | the rig's clock and state, 10 times a second |
//! | `…/fault` | rig → replay, put | a fault of the rig (typed error, JSON) |
//! | `…/estop` | anyone → replay, put | press the e-stop (any payload) |
//! | `…/info` | replay → rig, query | capabilities (JSON) |
//! | `…/frame` | replay → rig, query | the newest frame |
//! | `…/reset` | replay → rig, query | start a session: robot flat at 0 V; replies the first frame |
//! | `…/alive` | rig | liveliness token (its loss is the rig's death) |
//! | `…/controller/<sender>` | replay | liveliness token of each connected controller (`sender`: its commands' id, 16 hex digits); the rig ramps to 0 V when its driver's goes ([`crate::controller`]) |

use inchworm_zenoh::{RemoteError, RemoteResult};

/// The namespace of robots: the env servers' namespace with the chunk no server may take
/// ([`inchworm_zenoh::keys::ROBOTS_CHUNK`]), so a rig's keys never meet a server's.
pub const ROBOTS: &str = "inchworm/v1/robot";

/// Checks a rig id: 1–64 ASCII letters, digits, `-` or `_`.
pub fn check_rig_id(id: &str) -> RemoteResult<()> {
    let ok_chars = id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if id.is_empty() || id.len() > 64 || !ok_chars {
        return Err(RemoteError::config("rig id", format!("'{id}' must be 1-64 letters, digits, '-' or '_'")));
    }
    Ok(())
}

/// The key of `topic` (`cmd`, `vision`, …) of rig `id`.
pub fn rig_key(id: &str, topic: &str) -> String {
    format!("{ROBOTS}/{id}/{topic}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rig_ids_are_checked_and_keys_built() {
        assert!(check_rig_id("bench-1").is_ok());
        for bad in ["", "a/b", "*", "a b", &"x".repeat(65)] {
            assert!(check_rig_id(bad).is_err(), "{bad}");
        }
        assert_eq!(rig_key("bench-1", "cmd"), "inchworm/v1/robot/bench-1/cmd");
        use inchworm_zenoh::keys::{check_server_id, NAMESPACE, ROBOTS_CHUNK};
        assert_eq!(ROBOTS, format!("{NAMESPACE}/{ROBOTS_CHUNK}"));
        assert!(check_server_id(ROBOTS_CHUNK).is_err(), "a server named 'robot' would answer the rigs' queries");
    }
}
