//! What a rig knows of the controller driving it, so it can stop safely on its own when the
//! controller goes: a replay killed, its machine or network gone, or its process hung.
//!
//! Each controller ([`crate::ZenohRobot`]) declares a liveliness token on
//! [`controller_key`]`(rig, sender)` while it is connected; Zenoh withdraws it when the process
//! dies, closes its session or loses its link (a dropped network after the session's lease).
//! The rig takes the sender of the latest command as its driver and trips when, while it holds
//! non-zero voltages:
//! - the driver's token disappears ([`StopCause::ControllerGone`]), or
//! - no command came for the silence timeout since the last ramp ended
//!   ([`StopCause::ControllerSilent`]): this catches a hung controller, and a network that
//!   drops faster than the lease notices.
//!
//! The command stream is the heartbeat: a replay sends its next ramp as soon as the last one is
//! done (its policy and interlocks take milliseconds), so a separate heartbeat would only say
//! that the process lives, which the token already says.

use crate::keys::rig_key;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The silence after a ramp beyond which a rig stops (s): 20 frame periods of the paper's
/// 20 Hz camera. A replay's gap between ramps is its policy's and interlocks' compute
/// (milliseconds); a real rig's ramps themselves take 8 frames (0.4 s) and do not count.
pub const DEFAULT_CONTROLLER_TIMEOUT: Duration = Duration::from_secs(1);

/// The key of the liveliness token of controller `sender` of rig `id`
/// (`inchworm/v1/robot/<id>/controller/<sender as 16 hex digits>`).
pub fn controller_key(id: &str, sender: u64) -> String {
    rig_key(id, &format!("controller/{sender:016x}"))
}

/// The sender of a controller token's key (`None`: not a controller key).
pub fn sender_of_key(key: &str) -> Option<u64> {
    let (rest, hex) = key.rsplit_once('/')?;
    if !rest.ends_with("/controller") || hex.len() != 16 {
        return None;
    }
    u64::from_str_radix(hex, 16).ok()
}

/// Why a rig stopped on its own.
#[derive(Clone, Debug, PartialEq)]
pub enum StopCause {
    /// The driver's liveliness token disappeared.
    ControllerGone {
        /// The controller's sender id.
        sender: u64,
    },
    /// No command for longer than the timeout after a ramp.
    ControllerSilent {
        /// The controller's sender id.
        sender: u64,
        /// How long it was silent.
        silent: Duration,
    },
}

impl StopCause {
    /// The fault's field (`controller.liveliness` or `controller.commands`).
    pub fn field(&self) -> &'static str {
        match self {
            StopCause::ControllerGone { .. } => "controller.liveliness",
            StopCause::ControllerSilent { .. } => "controller.commands",
        }
    }
}

impl std::fmt::Display for StopCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopCause::ControllerGone { sender } => {
                write!(f, "controller {sender:016x} went away (its liveliness token disappeared)")
            }
            StopCause::ControllerSilent { sender, silent } => write!(
                f,
                "controller {sender:016x} sent no command for {:.2} s after a ramp (silent or hung)",
                silent.as_secs_f64()
            ),
        }
    }
}

#[derive(Debug)]
struct State {
    driver: Option<u64>,
    driver_gone: bool,
    /// A ramp is running: its own duration is no silence of the controller.
    busy: bool,
    driven: bool,
    last_heard: Instant,
}

/// The rig's watch on its controller (see the [module documentation](self)).
#[derive(Debug)]
pub struct ControllerWatch {
    timeout: Duration,
    state: Mutex<State>,
}

impl ControllerWatch {
    /// A watch tripping after `timeout` of silence.
    pub fn new(timeout: Duration) -> ControllerWatch {
        let state = State { driver: None, driver_gone: false, busy: false, driven: false, last_heard: Instant::now() };
        ControllerWatch { timeout, state: Mutex::new(state) }
    }

    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A command from `sender` arrived: it drives the rig now.
    pub fn command(&self, sender: u64) {
        let mut s = self.state();
        if s.driver != Some(sender) {
            s.driver = Some(sender);
            s.driver_gone = false;
        }
        s.busy = true;
        s.last_heard = Instant::now();
    }

    /// A ramp ended (or was refused) with the rig holding `driven` (some voltage non-zero).
    pub fn ramp_ended(&self, driven: bool) {
        let mut s = self.state();
        s.busy = false;
        s.driven = driven;
        s.last_heard = Instant::now();
    }

    /// The liveliness token of `sender` disappeared.
    pub fn token_gone(&self, sender: u64) {
        let mut s = self.state();
        if s.driver == Some(sender) {
            s.driver_gone = true;
        }
    }

    /// The rig was reset (0 V) or stopped: nobody drives it until the next command.
    pub fn released(&self) {
        let mut s = self.state();
        s.driver = None;
        s.driver_gone = false;
        s.busy = false;
        s.driven = false;
    }

    /// Why the rig must stop now, if it must.
    pub fn check(&self) -> Option<StopCause> {
        let s = self.state();
        let sender = s.driver?;
        if !s.driven {
            return None;
        }
        if s.driver_gone {
            return Some(StopCause::ControllerGone { sender });
        }
        let silent = s.last_heard.elapsed();
        (!s.busy && silent > self.timeout).then_some(StopCause::ControllerSilent { sender, silent })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_keys_round_trip() {
        let key = controller_key("bench", 0xabc);
        assert_eq!(key, "inchworm/v1/robot/bench/controller/0000000000000abc");
        assert_eq!(sender_of_key(&key), Some(0xabc));
        for bad in ["inchworm/v1/robot/bench/alive", "inchworm/v1/robot/bench/controller/xyz", "controller"] {
            assert_eq!(sender_of_key(bad), None, "{bad}");
        }
    }

    #[test]
    fn the_watch_trips_on_the_drivers_loss_or_silence_only_while_driven() {
        let watch = ControllerWatch::new(Duration::from_millis(30));
        assert_eq!(watch.check(), None, "nobody drives");
        watch.command(7);
        std::thread::sleep(Duration::from_millis(40));
        assert_eq!(watch.check(), None, "a running ramp is no silence");
        watch.ramp_ended(false);
        std::thread::sleep(Duration::from_millis(40));
        assert_eq!(watch.check(), None, "at 0 V there is nothing to stop");
        watch.command(7);
        watch.ramp_ended(true);
        watch.token_gone(8);
        assert_eq!(watch.check(), None, "another controller's token");
        watch.token_gone(7);
        assert_eq!(watch.check(), Some(StopCause::ControllerGone { sender: 7 }));
        watch.command(9);
        watch.ramp_ended(true);
        assert_eq!(watch.check(), None, "a new driver");
        std::thread::sleep(Duration::from_millis(40));
        assert!(matches!(watch.check(), Some(StopCause::ControllerSilent { sender: 9, .. })));
        watch.released();
        assert_eq!(watch.check(), None);
    }
}
