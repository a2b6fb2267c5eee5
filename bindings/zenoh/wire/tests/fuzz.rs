//! Property test of the decoders: over a million random and mutated payloads (a seeded
//! mutator, reproducible), neither the request nor the reply decoder panics; every payload
//! either decodes or yields a typed error; whatever decodes re-encodes to a frame that
//! decodes to the same message (the decoders accept nothing they cannot represent).

use inchworm_wire::frame::{FLAG_ERROR, FLAG_OUTCOMES, FLAG_REPLY, HEADER_LEN};
use inchworm_wire::{
    decode_reply, decode_request, encode_error, ErrorCode, Header, Kind, MakeRequest, Outcomes, Reply, Request,
    StepReply, WireError, DEFAULT_MAX_FRAME,
};

/// xorshift64*: small, seeded, good enough to drive a mutator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn f32(&mut self) -> f32 {
        match self.below(12) {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => -0.0,
            _ => (self.next() as i64 as f64 / i64::MAX as f64) as f32,
        }
    }
}

fn valid_request(rng: &mut Rng) -> (Header, Request) {
    let n = 1 + rng.below(6) as u32;
    let a = 1 + rng.below(6) as u32;
    let header = Header::request(0, rng.next(), rng.next() % 5, rng.next() % 3, n);
    let request = match rng.below(9) {
        0 => Request::Spec,
        1 => Request::Make(MakeRequest {
            task: ["RoofCrawl", "Gait", "x"][rng.below(3)].into(),
            num_envs: n,
            options: serde_json::json!({"substeps": rng.below(9)}),
            autoreset_mode: "SameStep".into(),
            max_episode_steps: Some(rng.next() % 9),
            seed: Some(rng.next()),
        }),
        2 => Request::Reset {
            seeds: (rng.below(2) == 0).then(|| (0..n).map(|_| (rng.below(2) == 0).then(|| rng.next())).collect()),
            mask: (rng.below(2) == 0).then(|| (0..n).map(|_| rng.below(2) == 0).collect()),
        },
        3 | 4 => Request::Step {
            actions: (0..n * a).map(|_| rng.f32().clamp(-1.0, 1.0)).collect(),
            action_len: a,
            want_outcomes: rng.below(2) == 0,
        },
        5 => Request::GetState { index: rng.next() % 4 },
        6 => Request::SetState {
            index: rng.next() % 4,
            state: (0..1 + rng.below(40)).map(|_| rng.next() as u8).collect(),
        },
        7 => Request::Render { indices: (0..1 + rng.below(3)).map(|_| rng.next() % 4).collect(), width: 8, height: 4 },
        _ => [Request::Outcomes, Request::Close][rng.below(2)].clone(),
    };
    (header, request)
}

fn outcomes(rng: &mut Rng, n: usize) -> Outcomes {
    let bools = |rng: &mut Rng| (0..n).map(|_| rng.below(2) == 0).collect::<Vec<_>>();
    let floats = |rng: &mut Rng| (0..n).map(|_| f64::from(rng.f32())).collect::<Vec<_>>();
    Outcomes {
        success: bools(rng),
        collided: bools(rng),
        sim_unstable: bools(rng),
        displacement_cm: floats(rng),
        clearance_cm: floats(rng),
        shape_error_cm2: floats(rng),
        max_slope_rad: floats(rng),
        exact_model: bools(rng),
    }
}

fn valid_reply(rng: &mut Rng) -> (Kind, Header, Vec<u8>) {
    let n = 1 + rng.below(5);
    let d = 1 + rng.below(7) as u32;
    let request = Header::request(0, rng.next(), 3, 1, n as u32);
    let (kind, reply) = match rng.below(6) {
        0 => (Kind::Reset, Reply::Obs { obs: (0..n * d as usize).map(|_| rng.f32()).collect(), obs_len: d }),
        1 | 2 => {
            let same_step = rng.below(2) == 0;
            let rows = |rng: &mut Rng| (0..n * d as usize).map(|_| rng.f32()).collect::<Vec<_>>();
            let step = StepReply {
                obs: rows(rng),
                obs_len: d,
                rewards: (0..n).map(|_| f64::from(rng.f32())).collect(),
                terminated: (0..n).map(|_| rng.below(2) == 0).collect(),
                truncated: (0..n).map(|_| rng.below(2) == 0).collect(),
                final_obs: same_step.then(|| ((0..n).map(|_| rng.below(2) == 0).collect(), rows(rng))),
                outcomes: (rng.below(2) == 0).then(|| outcomes(rng, n)),
            };
            (Kind::Step, Reply::Step(Box::new(step)))
        }
        3 => (Kind::GetState, Reply::State((0..rng.below(30)).map(|_| rng.next() as u8).collect())),
        4 => (Kind::Render, Reply::Frames { data: vec![7; 2 * 3 * 2 * 3], count: 2, height: 3, width: 2 }),
        _ => {
            let e = WireError::new(ErrorCode::BadShape, "actions", "wrong");
            return (Kind::Step, request, encode_error(&Header { kind: Kind::Step as u8, ..request }, &e));
        }
    };
    let request = Header { kind: kind as u8, ..request };
    (kind, request, reply.encode(&request))
}

const INTERESTING: [u8; 8] = [0, 1, 2, 3, 0x7f, 0x80, 0xfe, 0xff];

/// One random mutation of `bytes`.
fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>) {
    let len = bytes.len();
    match rng.below(9) {
        0 if len > 0 => bytes[rng.below(len)] ^= 1 << rng.below(8),
        1 if len > 0 => bytes[rng.below(len)] = INTERESTING[rng.below(8)],
        2 => bytes.truncate(rng.below(len + 1)),
        3 => (0..1 + rng.below(16)).for_each(|_| bytes.push(rng.next() as u8)),
        4 if len > 0 => {
            let at = rng.below(len);
            bytes.insert(at, rng.next() as u8);
        }
        5 if len > 0 => {
            bytes.remove(rng.below(len));
        }
        6 if len >= 4 => {
            // A 32-bit field (a dimension, a count) set to an extreme.
            let at = rng.below(len - 3);
            let v = [0u32, 1, 2, 0xffff, u32::MAX, 1 << 31][rng.below(6)];
            bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
        }
        7 if len >= HEADER_LEN => {
            // The header's kind, flags or section count.
            let field = [6usize, 7, 36][rng.below(3)];
            bytes[field] = match field {
                7 => [0, FLAG_REPLY, FLAG_ERROR, FLAG_OUTCOMES, 0xff][rng.below(5)],
                _ => rng.below(30) as u8,
            };
        }
        _ if len > 8 => {
            // Splice a chunk of the frame onto itself.
            let (a, b) = (rng.below(len), rng.below(len));
            let chunk: Vec<u8> = bytes[a.min(b)..a.max(b)].to_vec();
            let at = rng.below(len);
            bytes.splice(at..at, chunk);
        }
        _ => bytes.push(0),
    }
}

fn check_request(bytes: &[u8], stats: &mut Stats) {
    match decode_request(bytes, DEFAULT_MAX_FRAME) {
        Ok((header, request)) => {
            stats.accepted += 1;
            let again = request.encode(&header);
            let (h2, r2) = decode_request(&again, DEFAULT_MAX_FRAME).expect("a re-encoded request decodes");
            assert_eq!((h2.request_id, h2.group_id, &r2), (header.request_id, header.group_id, &request));
        }
        Err(rejected) => {
            stats.rejected += 1;
            assert!(!rejected.error.message.is_empty());
        }
    }
}

fn check_reply(bytes: &[u8], kind: Kind, request: &Header, stats: &mut Stats) {
    match decode_reply(bytes, kind, request.request_id, DEFAULT_MAX_FRAME) {
        Ok(Ok(reply)) => {
            stats.accepted += 1;
            let again = reply.encode(request);
            let decoded = decode_reply(&again, kind, request.request_id, DEFAULT_MAX_FRAME);
            // NaN payloads compare unequal: compare the bytes of the re-encoding instead.
            let twice = decoded.expect("re-encoded").expect("not an error").encode(request);
            assert_eq!(twice, again);
        }
        Ok(Err(e)) => {
            stats.accepted += 1;
            assert!(!e.message.is_empty());
        }
        Err(e) => {
            stats.rejected += 1;
            assert!(!e.message.is_empty());
        }
    }
}

#[derive(Default)]
struct Stats {
    accepted: usize,
    rejected: usize,
}

#[test]
fn a_million_random_and_mutated_payloads_never_panic() {
    let mut rng = Rng(0x1f2e_3d4c_5b6a_7988);
    let (mut requests, mut replies) = (Stats::default(), Stats::default());
    let total = 1_050_000;
    for i in 0..total {
        if i % 2 == 0 {
            let (header, request) = valid_request(&mut rng);
            let mut bytes = request.encode(&header);
            for _ in 0..rng.below(4) {
                mutate(&mut rng, &mut bytes);
            }
            if i % 50 == 0 {
                bytes = (0..rng.below(200)).map(|_| rng.next() as u8).collect();
            }
            check_request(&bytes, &mut requests);
        } else {
            let (kind, request, mut bytes) = valid_reply(&mut rng);
            for _ in 0..rng.below(4) {
                mutate(&mut rng, &mut bytes);
            }
            let kind = if i % 7 == 0 { Kind::ALL[rng.below(Kind::ALL.len())] } else { kind };
            check_reply(&bytes, kind, &request, &mut replies);
        }
    }
    assert_eq!(requests.accepted + requests.rejected + replies.accepted + replies.rejected, total);
    // The mutator must exercise both paths of both decoders, or the test proves nothing.
    for (name, s) in [("requests", &requests), ("replies", &replies)] {
        assert!(
            s.accepted > total / 20 && s.rejected > total / 20,
            "{name}: {} accepted, {} rejected",
            s.accepted,
            s.rejected
        );
    }
}

#[test]
fn valid_messages_round_trip() {
    let mut rng = Rng(99);
    for _ in 0..2000 {
        let (header, request) = valid_request(&mut rng);
        let bytes = request.encode(&header);
        let (h, decoded) = match decode_request(&bytes, DEFAULT_MAX_FRAME) {
            Ok(ok) => ok,
            Err(r) => {
                // Only a non-finite action may be refused.
                assert!(matches!(r.error.code, ErrorCode::NonFinite), "{request:?}: {}", r.error);
                continue;
            }
        };
        assert_eq!((h.request_id, h.client_id, h.num_envs), (header.request_id, header.client_id, header.num_envs));
        assert_eq!(decoded, request);
    }
}
