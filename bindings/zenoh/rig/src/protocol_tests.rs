//! Unit tests of the rig protocol's codec: round trips, truncations, mutations, named fields.
use super::*;

fn frame() -> VisionFrame {
    VisionFrame {
        number: 12,
        command: 3,
        capture_s: 0.35,
        rig_now_s: 0.4,
        back_x: 0.012,
        front_x: 0.06,
        points: vec![(0.0, 0.0), (0.02, 0.004), (0.048, 0.0)],
        voltages: vec![100.0, -50.0, 0.0, 25.5, 1e-9],
        fraction: 0.5,
        phase: 2,
        clearance: Some([f64::NEG_INFINITY, f64::NAN, 0.0, 1.0]),
    }
}

fn messages() -> Vec<RigMessage> {
    let e = WireError::new(ErrorCode::NonFinite, "command.target[2]", "NaN");
    vec![
        RigMessage::Ack { seq: 4, result: Ok(()) },
        RigMessage::Ack { seq: 5, result: Err(e.clone()) },
        RigMessage::Frame(VisionFrame { clearance: Some([0.001, 0.3, 1.0, 0.011]), ..frame() }),
        RigMessage::Frame(VisionFrame { clearance: None, ..frame() }),
        RigMessage::Done {
            seq: 3,
            result: Ok(RampDone {
                seq: 3,
                back: 1e-4,
                front: 2e-4,
                worst_delta: None,
                collided: false,
                ambiguous: true,
                ambiguity: 1e-7,
                anchors: vec![0, 2, 1],
            }),
        },
        RigMessage::Done { seq: 9, result: Err(e.clone()) },
        RigMessage::Heartbeat(Heartbeat { count: 8, now_s: 1.5, frame_s: 1.45, last_done: 3, faulted: true }),
        RigMessage::Fault(e),
    ]
}

/// Equality with NaN entries compared as equal (a frame's "no x" clearance).
fn same(a: &RigMessage, b: &RigMessage) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn messages_and_commands_round_trip_bit_for_bit() {
    for m in messages() {
        let back = decode_message(&encode_message(&m)).unwrap();
        assert!(same(&back, &m), "{m:?} became {back:?}");
    }
    let c = RigCommand {
        seq: 9,
        sender: 77,
        target: vec![0.1, 0.2, 0.3, 0.4, 0.5],
        samples: Some(8),
        phase: 3,
        roof: Some(RoofGeometry { vertices: vec![(0.0, 0.02), (1.0, 0.009)], margin: 1e-3, collision_constant: 0.01 }),
    };
    assert_eq!(decode_command(&encode_command(&c)).unwrap(), c);
    let plain = RigCommand { samples: None, roof: None, ..c };
    assert_eq!(decode_command(&encode_command(&plain)).unwrap(), plain);
    assert_eq!(decode_reset(&encode_reset(0.25)).unwrap(), 0.25);
}

#[test]
fn every_truncation_and_byte_flip_is_a_typed_error_or_a_valid_message() {
    for m in messages() {
        let bytes = encode_message(&m);
        for n in 0..bytes.len() {
            assert!(decode_message(&bytes[..n]).is_err(), "{m:?} truncated to {n}");
        }
        // Seeded mutations: a decoder never panics.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..2000 {
            let mut b = bytes.clone();
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let at = (state as usize) % b.len();
            b[at] ^= (state >> 32) as u8 | 1;
            let _ = decode_message(&b);
            let _ = decode_command(&b);
            let _ = decode_frame(&b);
        }
    }
}

#[test]
fn bad_frames_name_the_field() {
    let mut f = frame();
    f.points[1].1 = f64::NAN;
    let e = decode_frame(&encode_frame(&f, 0)).unwrap_err();
    assert_eq!((e.code, e.field.as_deref()), (ErrorCode::NonFinite, Some("frame.points[3]")));
    let mut f = frame();
    f.points.truncate(1);
    assert_eq!(decode_frame(&encode_frame(&f, 0)).unwrap_err().code, ErrorCode::BadShape);
    let mut f = frame();
    f.fraction = 1.5;
    assert_eq!(decode_frame(&encode_frame(&f, 0)).unwrap_err().field.as_deref(), Some("frame.progress"));
    // A command where a message is expected, and the other way round.
    let c = RigCommand { seq: 1, sender: 1, target: vec![0.0; 5], samples: None, phase: 0, roof: None };
    assert_eq!(decode_message(&encode_command(&c)).unwrap_err().code, ErrorCode::BadKind);
    assert_eq!(decode_command(&encode_frame(&frame(), 0)).unwrap_err().code, ErrorCode::BadKind);
    let mut extra = FrameBuilder::new(&header(RigKind::Ack, FLAG_REPLY, 1, 0, 0), 64);
    extra.f64s(POSE, &[2], &[0.0, 0.0]);
    assert_eq!(decode_message(&extra.finish()).unwrap_err().code, ErrorCode::UnexpectedField);
}
