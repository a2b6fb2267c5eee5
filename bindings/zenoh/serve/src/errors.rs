//! The core's errors as typed protocol errors: the code says what kind of failure, the field
//! names what was wrong (the core's `what`).

use inchworm::Error;
use inchworm_wire::{ErrorCode, WireError};

/// The protocol error of a core error.
pub fn wire_error(e: &Error) -> WireError {
    match e {
        Error::InvalidInput { what, detail } if detail.contains("autoreset is disabled") => {
            WireError::new(ErrorCode::EpisodeEnded, what.clone(), detail.clone())
        }
        Error::InvalidInput { what, detail } => {
            WireError::new(ErrorCode::InvalidArgument, what.clone(), detail.clone())
        }
        Error::File { path, .. } | Error::Io { path, .. } => {
            WireError::new(ErrorCode::InvalidArgument, format!("file {path}"), e.to_string())
        }
        Error::Unsupported { what, .. } => WireError::new(ErrorCode::Unsupported, what.clone(), e.to_string()),
        Error::Timeout { what, .. } => WireError::new(ErrorCode::Timeout, what.clone(), e.to_string()),
        other => WireError::general(ErrorCode::Internal, other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inchworm::rl::{AutoresetMode, Batch, EnvConfig, TaskKind, VecEnv};

    #[test]
    fn invalid_inputs_name_their_field() {
        let e = wire_error(&Error::invalid("option 'substeps'", "99 must be in 1..=64"));
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidArgument, Some("option 'substeps'")));
        let e = wire_error(&Error::NonConvergence("x".into()));
        assert_eq!(e.code, ErrorCode::Internal);
    }

    /// The core's message for stepping an ended episode with autoreset disabled is what the
    /// mapping looks for (if the core rewords it, this fails).
    #[test]
    fn stepping_an_ended_episode_with_autoreset_disabled_is_episode_ended() {
        let config = EnvConfig::from_json(r#"{"substeps": 1, "targets": "paper"}"#).unwrap();
        let mut v = VecEnv::new(TaskKind::TargetShape, &config, 1, AutoresetMode::Disabled, Some(1), Some(1)).unwrap();
        let (d, a) = (v.obs_len(), v.action_len());
        let mut obs = vec![0.0; d];
        v.reset(Some(&[Some(1)]), None, &mut obs).unwrap();
        let (mut r, mut t, mut u) = ([0.0], [false], [false]);
        let mut step = |v: &mut VecEnv| {
            let batch = Batch { obs: &mut obs, rewards: &mut r, terminated: &mut t, truncated: &mut u };
            v.step(&vec![0.0; a], batch)
        };
        step(&mut v).unwrap();
        let e = wire_error(&step(&mut v).unwrap_err());
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::EpisodeEnded, Some("environment 0")));
    }
}
