//! The protocol across a real process boundary: remote rollouts equal in-process ones bit for
//! bit in every autoreset mode, and every malformed request gets its typed error while the
//! server keeps serving the other clients.

mod common;

use common::*;
use inchworm::rl::{AutoresetMode, Batch, EnvConfig, TaskKind, VecEnv};
use inchworm_wire::frame::{FrameBuilder, FLAG_REPLY};
use inchworm_wire::{decode_reply, ErrorCode, Kind, MakeRequest, Request, Role, WireError, DEFAULT_MAX_FRAME};
use inchworm_zenoh::keys::{group_key, server_key};

/// Seeded actions in [-0.8, 0.8] (xorshift; the same sequence on both sides).
fn actions(seed: u64, len: usize) -> Vec<f32> {
    let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..len)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0) * 0.8
        })
        .collect()
}

fn bits32(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn bits64(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Steps a remote group and an in-process vector env side by side; asserts every result is
/// bit-identical and returns how many episodes ended.
fn compare_rollouts(
    task: &str,
    mode: AutoresetMode,
    mode_name: &str,
    c: &inchworm_zenoh::Client,
    server: &str,
) -> usize {
    let n = 3u32;
    let request = make_request(task, n, mode_name, None);
    let group = c.make(server, &request).unwrap();
    let config = EnvConfig::from_json(&request.options.to_string()).unwrap();
    let kind = TaskKind::from_name(task).unwrap();
    let mut local = VecEnv::new(kind, &config, n as usize, mode, request.max_episode_steps, Some(1)).unwrap();
    let (d, a) = (local.obs_len(), local.action_len());
    let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(100 + i)).collect();
    let mut obs = vec![0.0; n as usize * d];
    local.reset(Some(&seeds), None, &mut obs).unwrap();
    assert_eq!(bits32(&group.reset(Some(&seeds), None).unwrap()), bits32(&obs), "{task} {mode_name}: reset");
    let (mut rew, mut term, mut trunc) = (vec![0.0; n as usize], vec![false; n as usize], vec![false; n as usize]);
    let mut ends = 0;
    for t in 0..40 {
        let act = actions(t, n as usize * a);
        local
            .step(&act, Batch { obs: &mut obs, rewards: &mut rew, terminated: &mut term, truncated: &mut trunc })
            .unwrap();
        let r = group.step(&act, t % 2 == 0).unwrap();
        let what = format!("{task} {mode_name} step {t}");
        assert_eq!((bits32(&r.obs), bits64(&r.rewards)), (bits32(&obs), bits64(&rew)), "{what}");
        assert_eq!((&r.terminated, &r.truncated), (&term, &trunc), "{what}");
        let (mask, fin) = local.final_observations();
        match &r.final_obs {
            Some((m, f)) => assert_eq!((m, bits32(f)), (&mask, bits32(fin)), "{what}: final obs"),
            None => assert_ne!(mode, AutoresetMode::SameStep, "{what}: SameStep replies carry final obs"),
        }
        let ended: Vec<bool> = term.iter().zip(&trunc).map(|(a, b)| *a || *b).collect();
        ends += ended.iter().filter(|&&e| e).count();
        if mode == AutoresetMode::Disabled && ended.iter().any(|&e| e) {
            local.reset(None, Some(&ended), &mut obs).unwrap();
            assert_eq!(bits32(&group.reset(None, Some(&ended)).unwrap()), bits32(&obs), "{what}: masked reset");
        }
    }
    let state = group.get_state(1).unwrap();
    assert_eq!(state, local.snapshot(1).unwrap(), "{task} {mode_name}: snapshots");
    assert_eq!(bits32(&group.set_state(0, &state).unwrap()), bits32(local.restore(0, &state).unwrap()));
    group.close().unwrap();
    ends
}

#[test]
fn remote_rollouts_are_bit_identical_to_in_process_ones_in_every_mode() {
    let server = ServerProcess::start("bits", &[]);
    let c = client(&server.endpoint);
    for (mode, name) in [
        (AutoresetMode::NextStep, "NextStep"),
        (AutoresetMode::SameStep, "SameStep"),
        (AutoresetMode::Disabled, "Disabled"),
    ] {
        for task in ["RoofCrawl", "TargetShape"] {
            let ends = compare_rollouts(task, mode, name, &c, "bits");
            assert!(ends >= 10, "{task} {name}: only {ends} episode ends in 40 steps");
        }
    }
}

#[test]
fn the_make_seed_seeds_the_first_reset() {
    let server = ServerProcess::start("seeded", &[]);
    let c = client(&server.endpoint);
    let seeded = c.make("seeded", &make_request("TargetShape", 2, "NextStep", Some(7))).unwrap();
    let explicit = c.make("seeded", &make_request("TargetShape", 2, "NextStep", None)).unwrap();
    let a = seeded.reset(None, None).unwrap();
    assert_eq!(bits32(&a), bits32(&explicit.reset(Some(&[Some(7), Some(8)]), None).unwrap()));
}

/// The typed error a request gets; checks the reply echoes the request's kind and id when
/// the request's header was readable (`rid` ≠ 0), and is a well-formed error frame otherwise.
fn expect_error(raw: &zenoh::Session, key: &str, payload: Vec<u8>, kind: Kind, rid: u64) -> WireError {
    let (is_error, bytes) = raw_query(raw, key, payload).unwrap_or_else(|| panic!("no reply on {key}"));
    assert!(is_error, "{key}: an error reply");
    if rid != 0 {
        return match decode_reply(&bytes, kind, rid, DEFAULT_MAX_FRAME) {
            Ok(Err(e)) => e,
            other => panic!("{key}: expected a typed error, got {other:?}"),
        };
    }
    let f = inchworm_wire::frame::decode(&bytes, DEFAULT_MAX_FRAME).expect("a well-formed error frame");
    assert!(f.header.is_error() && f.sections.len() == 1);
    serde_json::from_slice(f.sections[0].data).expect("a JSON error")
}

/// One hand-made request and the typed error it must get.
struct Case {
    name: &'static str,
    key: String,
    payload: Vec<u8>,
    kind: Kind,
    code: ErrorCode,
    field: Option<&'static str>,
}

fn case(
    name: &'static str,
    key: &str,
    payload: Vec<u8>,
    kind: Kind,
    code: ErrorCode,
    field: Option<&'static str>,
) -> Case {
    Case { name, key: key.to_string(), payload, kind, code, field }
}

/// The group the bad requests address, and its owner.
struct Target {
    group: u64,
    owner: u64,
    action_len: u32,
}

impl Target {
    fn key(&self, kind: Kind) -> String {
        group_key("proto", self.group, kind)
    }

    fn header(&self, kind: Kind, n: u32) -> inchworm_wire::Header {
        header(kind, 77, self.group, self.owner, n)
    }

    /// A step of `rows × cols` actions `value(k)` as `client` for `group`.
    fn step(&self, rows: u32, cols: u32, value: impl Fn(usize) -> f32, client: u64, group: u64) -> Vec<u8> {
        let actions = (0..(rows * cols) as usize).map(value).collect();
        Request::Step { actions, action_len: cols, want_outcomes: false }.encode(&header(
            Kind::Step,
            77,
            group,
            client,
            rows,
        ))
    }

    fn valid_step(&self) -> Vec<u8> {
        self.step(2, self.action_len, |_| 0.1, self.owner, self.group)
    }
}

/// Framing: the header and the frame itself.
fn framing_cases(t: &Target) -> Vec<Case> {
    let key = t.key(Kind::Step);
    let valid = t.valid_step();
    let patched = |at: usize, byte: u8| {
        let mut b = valid.clone();
        b[at] = byte;
        b
    };
    let outcomes = Request::Outcomes.encode(&t.header(Kind::Outcomes, 2));
    vec![
        case("empty payload", &key, vec![], Kind::Step, ErrorCode::Malformed, Some("header")),
        case("truncated", &key, valid[..valid.len() - 5].to_vec(), Kind::Step, ErrorCode::Malformed, None),
        case("wrong magic", &key, patched(0, b'X'), Kind::Step, ErrorCode::BadMagic, Some("header.magic")),
        case("wrong version", &key, patched(4, 9), Kind::Step, ErrorCode::UnsupportedVersion, Some("header.version")),
        case(
            "a reply as a request",
            &key,
            patched(7, FLAG_REPLY),
            Kind::Step,
            ErrorCode::BadKind,
            Some("header.flags"),
        ),
        case("kind differs from key", &key, outcomes, Kind::Outcomes, ErrorCode::BadKind, Some("header.kind")),
        case("too large", &key, vec![0; 70_000], Kind::Step, ErrorCode::PayloadTooLarge, Some("payload")),
        case("unknown key", "inchworm/v1/proto/nothing", valid, Kind::Step, ErrorCode::BadKind, Some("key")),
    ]
}

/// The actions: type, shape, finiteness.
fn action_cases(t: &Target) -> Vec<Case> {
    let (key, a) = (t.key(Kind::Step), t.action_len);
    let as_f64 = FrameBuilder::new(&t.header(Kind::Step, 2), 0)
        .f64s(Role::Actions as u8, &[2, a], &vec![0.1; 2 * a as usize])
        .finish();
    let nan = t.step(2, a, |k| if k == a as usize + 2 { f32::NAN } else { 0.1 }, t.owner, t.group);
    let inf = t.step(2, a, |k| if k == 0 { f32::INFINITY } else { 0.1 }, t.owner, t.group);
    vec![
        case("float64 actions", &key, as_f64, Kind::Step, ErrorCode::BadDtype, Some("actions")),
        case(
            "too many rows",
            &key,
            t.step(3, a, |_| 0.1, t.owner, t.group),
            Kind::Step,
            ErrorCode::BadShape,
            Some("header.num_envs"),
        ),
        case(
            "too many columns",
            &key,
            t.step(2, a + 1, |_| 0.1, t.owner, t.group),
            Kind::Step,
            ErrorCode::BadShape,
            Some("actions"),
        ),
        case("NaN action", &key, nan, Kind::Step, ErrorCode::NonFinite, Some("actions[1][2]")),
        case("infinite action", &key, inf, Kind::Step, ErrorCode::NonFinite, Some("actions[0][0]")),
    ]
}

/// Groups that do not exist or belong to someone else.
fn ownership_cases(t: &Target) -> Vec<Case> {
    let (a, stranger) = (t.action_len, group_key("proto", 12345, Kind::Step));
    vec![
        case(
            "unknown group",
            &stranger,
            t.step(2, a, |_| 0.1, t.owner, 12345),
            Kind::Step,
            ErrorCode::UnknownGroup,
            Some("header.group_id"),
        ),
        case(
            "group id differs from key",
            &stranger,
            t.valid_step(),
            Kind::Step,
            ErrorCode::InvalidArgument,
            Some("header.group_id"),
        ),
        case(
            "another client's group",
            &t.key(Kind::Step),
            t.step(2, a, |_| 0.1, t.owner ^ 1, t.group),
            Kind::Step,
            ErrorCode::NotOwner,
            Some("header.group_id"),
        ),
    ]
}

/// Values the environments refuse.
fn argument_cases(t: &Target) -> Vec<Case> {
    let make_key = server_key("proto", Kind::Make);
    let make = |task: &str, options: serde_json::Value, mode: &str| {
        let m = MakeRequest { options, ..make_request(task, 2, mode, None) };
        Request::Make(m).encode(&header(Kind::Make, 77, 0, t.owner, 2))
    };
    let fast = serde_json::json!({"substeps": 2});
    let get = Request::GetState { index: 9 }.encode(&t.header(Kind::GetState, 2));
    let set = Request::SetState { index: 0, state: b"IWSNAP03garbage".to_vec() }.encode(&t.header(Kind::SetState, 2));
    let mask = Request::Reset { seeds: None, mask: Some(vec![false, false]) }.encode(&t.header(Kind::Reset, 2));
    let huge = Request::Render { indices: vec![0, 1], width: 4096, height: 4096 }.encode(&t.header(Kind::Render, 2));
    vec![
        case(
            "unknown task",
            &make_key,
            make("Nope", fast.clone(), "NextStep"),
            Kind::Make,
            ErrorCode::UnknownTask,
            Some("task"),
        ),
        case(
            "option out of range",
            &make_key,
            make("RoofCrawl", serde_json::json!({"substeps": 999}), "NextStep"),
            Kind::Make,
            ErrorCode::InvalidArgument,
            Some("option 'substeps'"),
        ),
        case(
            "option of another task",
            &make_key,
            make("RoofCrawl", serde_json::json!({"targets": "paper"}), "NextStep"),
            Kind::Make,
            ErrorCode::InvalidArgument,
            Some("option 'targets'"),
        ),
        case(
            "unknown autoreset mode",
            &make_key,
            make("RoofCrawl", fast, "Sometimes"),
            Kind::Make,
            ErrorCode::InvalidArgument,
            Some("autoreset_mode"),
        ),
        case(
            "index out of range",
            &t.key(Kind::GetState),
            get,
            Kind::GetState,
            ErrorCode::InvalidArgument,
            Some("index"),
        ),
        case(
            "damaged snapshot",
            &t.key(Kind::SetState),
            set,
            Kind::SetState,
            ErrorCode::InvalidArgument,
            Some("snapshot"),
        ),
        case(
            "all-false reset mask",
            &t.key(Kind::Reset),
            mask,
            Kind::Reset,
            ErrorCode::InvalidArgument,
            Some("reset_mask"),
        ),
        case("huge frames", &t.key(Kind::Render), huge, Kind::Render, ErrorCode::InvalidArgument, Some("index")),
    ]
}

#[test]
fn every_malformed_request_gets_a_typed_error_and_the_server_keeps_serving() {
    let dir = std::env::temp_dir().join(format!("inchworm-proto-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("server.json5");
    std::fs::write(&config, "{ limits: { max_frame_bytes: 65536 } }").unwrap();
    let server = ServerProcess::start("proto", &["--config", config.to_str().unwrap()]);
    let good = client(&server.endpoint);
    let group = good.make("proto", &make_request("RoofCrawl", 2, "NextStep", Some(3))).unwrap();
    group.reset(None, None).unwrap();
    let other = client(&server.endpoint);
    let other_group = other.make("proto", &make_request("TargetShape", 1, "NextStep", Some(3))).unwrap();
    other_group.reset(None, None).unwrap();
    let raw = raw_session(&server.endpoint);
    let t = Target { group: group.info().group_id, owner: good.id(), action_len: group.action_len() as u32 };
    let cases: Vec<Case> =
        [framing_cases(&t), action_cases(&t), ownership_cases(&t), argument_cases(&t)].into_iter().flatten().collect();
    assert_eq!(cases.len(), 24);
    for c in cases {
        let rid = if ["empty payload", "too large", "wrong magic"].contains(&c.name) { 0 } else { 77 };
        let e = expect_error(&raw, &c.key, c.payload, c.kind, rid);
        assert_eq!(e.code, c.code, "{}: {e}", c.name);
        if let Some(f) = c.field {
            assert_eq!(e.field.as_deref(), Some(f), "{}: {e}", c.name);
        }
        assert!(!e.message.is_empty(), "{}", c.name);
        // The server keeps serving: both clients step between the bad requests.
        group.step(&[0.1; 10], false).unwrap_or_else(|e| panic!("after '{}': {e}", c.name));
        other_group.step(&[0.2; 5], false).unwrap_or_else(|e| panic!("after '{}': {e}", c.name));
    }
    // The typed error also reaches a client through its own API.
    let e = group.step(&[f32::NAN; 10], false).unwrap_err();
    assert_eq!(e.code(), Some(ErrorCode::NonFinite), "{e}");
    std::fs::remove_dir_all(dir).ok();
}
