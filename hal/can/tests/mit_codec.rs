//! MIT-mode frames: golden bytes from the documented bit layout, clamping, special frames,
//! replies of both lengths, and fuzzing of the decoders.

use embedded_can::{ExtendedId, Frame, StandardId};
use hal::{MotorCommand, MotorMode};
use hal_can::mit::{self, MotorRanges, float_to_uint, uint_to_float};
use hal_can::{MemFrame, MitError};
use proptest::prelude::*;

fn frame(id: u16, data: &[u8]) -> MemFrame {
    MemFrame::new(StandardId::new(id).unwrap(), data).unwrap()
}

/// The layout written out independently: p16 | v12 | kp12 | kd12 | t12, big-endian.
fn reference_pack(p: u16, v: u16, kp: u16, kd: u16, t: u16) -> [u8; 8] {
    let bits: u64 =
        (p as u64) << 48 | (v as u64) << 36 | (kp as u64) << 24 | (kd as u64) << 12 | t as u64;
    bits.to_be_bytes()
}

#[test]
fn zero_command_for_an_ak80_9_is_the_well_known_frame() {
    // p = 0 on ±12.5 → 32767 (7FFF); v = 0 on ±50 → 2047 (7FF); t = 0 on ±18 → 2047.
    let f: MemFrame = mit::encode_command(
        1,
        &MotorRanges::AK80_9,
        &MotorCommand::servo(0.0, 0.0, 0.0, 0.0, 0.0),
    )
    .unwrap();
    assert_eq!(f.data(), &[0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF]);
    assert_eq!(
        f.id(),
        embedded_can::Id::Standard(StandardId::new(1).unwrap())
    );
}

#[test]
fn worked_command_matches_the_bit_layout() {
    // Ben Katz ranges: p = 1.0 rad → (13.5)·65535/25 = 35388.9 → 35388;
    // v = −2 rad/s → 43·4095/90 = 1956.5 → 1956; Kp = 40 → 40·4095/500 = 327.6 → 327;
    // Kd = 1.5 → 1.5·4095/5 = 1228.5 → 1228; τ = 3 N·m → 21·4095/36 = 2388.75 → 2388.
    let r = MotorRanges::BEN_KATZ;
    let cmd = MotorCommand::servo(1.0, -2.0, 3.0, 40.0, 1.5);
    let data = mit::pack_command(&r, &cmd).unwrap();
    assert_eq!(data, reference_pack(35388, 1956, 327, 1228, 2388));
    assert_eq!(
        [
            float_to_uint(1.0, -12.5, 12.5, 16),
            float_to_uint(-2.0, -45.0, 45.0, 12)
        ],
        [35388, 1956]
    );
    let back = mit::decode_command(&frame(5, &data), &r).unwrap();
    assert!((back.q - 1.0).abs() <= 25.0 / 65535.0);
    assert!((back.dq + 2.0).abs() <= 90.0 / 4095.0);
    assert!((back.kp - 40.0).abs() <= 500.0 / 4095.0);
    assert!((back.kd - 1.5).abs() <= 5.0 / 4095.0);
    assert!((back.tau - 3.0).abs() <= 36.0 / 4095.0);
}

#[test]
fn out_of_range_values_clamp_instead_of_spilling_into_neighbours() {
    let r = MotorRanges::AK80_9;
    let data = mit::pack_command(&r, &MotorCommand::servo(100.0, -900.0, -50.0, 1e5, 0.0)).unwrap();
    assert_eq!(data, reference_pack(65535, 0, 4095, 0, 0));
    let data =
        mit::pack_command(&r, &MotorCommand::servo(-100.0, 900.0, 50.0, -3.0, 99.0)).unwrap();
    assert_eq!(data, reference_pack(0, 4095, 0, 4095, 4095));
}

#[test]
fn a_command_never_looks_like_a_special_frame() {
    // Every field at its maximum packs to FF×8; with τ's low byte FC..FE it would read as
    // enter/exit/zero. The encoder gives up one Kd count instead.
    let r = MotorRanges::AK80_9;
    for t_low in [0xFCu16, 0xFD, 0xFE] {
        let t = uint_to_float(0xF00 | t_low, r.t_min, r.t_max, 12) + 1e-4;
        let data = mit::pack_command(&r, &MotorCommand::servo(12.5, 50.0, t, 500.0, 5.0)).unwrap();
        assert_ne!(&data[..7], &[0xFF; 7], "t_low {t_low:#x}: {data:02x?}");
        assert_eq!(data, reference_pack(65535, 4095, 4095, 4094, 0xF00 | t_low));
    }
}

#[test]
fn special_frames_are_ff_times_seven_then_fc_fd_fe() {
    let enter: MemFrame = mit::enter_motor_mode(3).unwrap();
    let exit: MemFrame = mit::exit_motor_mode(3).unwrap();
    let zero: MemFrame = mit::set_zero_position(3).unwrap();
    assert_eq!(
        enter.data(),
        &[0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC]
    );
    assert_eq!(
        exit.data(),
        &[0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFD]
    );
    assert_eq!(
        zero.data(),
        &[0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFE]
    );
    assert_eq!(mit::decode_command(&enter, &MotorRanges::AK80_9), None);
    assert_eq!(
        mit::enter_motor_mode::<MemFrame>(0x800).unwrap_err(),
        MitError::InvalidId(0x800)
    );
}

#[test]
fn damping_is_kp_zero_torque_zero() {
    let r = MotorRanges::AK80_9;
    let data = mit::pack_command(
        &r,
        &MotorCommand {
            mode: MotorMode::Damping,
            q: 3.0,
            dq: 1.0,
            tau: 5.0,
            kp: 50.0,
            kd: 2.0,
        },
    )
    .unwrap();
    assert_eq!(
        data,
        reference_pack(32767, 2047, 0, float_to_uint(2.0, 0.0, 5.0, 12), 2047)
    );
}

#[test]
fn non_finite_commands_are_refused() {
    for bad in [f32::NAN, f32::INFINITY] {
        let r = mit::pack_command(
            &MotorRanges::AK80_9,
            &MotorCommand::servo(0.0, 0.0, bad, 0.0, 0.0),
        );
        assert_eq!(r, Err(MitError::NonFinite));
    }
}

#[test]
fn six_byte_ben_katz_reply_decodes() {
    // id 2, p = 0x8000, v = 0x123, t = 0x456.
    let f = frame(0, &[0x02, 0x80, 0x00, 0x12, 0x34, 0x56]);
    let r = MotorRanges::BEN_KATZ;
    let reply = mit::decode_reply(&f, &r).unwrap();
    assert_eq!(reply.id, 2);
    assert_eq!(reply.position, uint_to_float(0x8000, -12.5, 12.5, 16));
    assert_eq!(reply.velocity, uint_to_float(0x123, -45.0, 45.0, 12));
    assert_eq!(reply.torque, uint_to_float(0x456, -18.0, 18.0, 12));
    assert_eq!((reply.temperature_c, reply.error), (None, None));
}

#[test]
fn eight_byte_ak_reply_carries_temperature_and_error() {
    let f = frame(0, &[0x07, 0x7F, 0xFF, 0x7F, 0xF7, 0xFF, 41, 1]);
    let reply = mit::decode_reply(&f, &MotorRanges::AK80_9).unwrap();
    assert_eq!(reply.id, 7);
    assert!(
        reply.position.abs() < 1e-3 && reply.velocity.abs() < 0.02 && reply.torque.abs() < 0.01
    );
    assert_eq!((reply.temperature_c, reply.error), (Some(41), Some(1))); // 1 = over-temperature
}

#[test]
fn malformed_replies_are_rejected() {
    let r = MotorRanges::AK80_9;
    assert_eq!(
        mit::decode_reply(&frame(0, &[1, 2, 3, 4, 5]), &r),
        Err(MitError::Format)
    );
    assert_eq!(
        mit::decode_reply(&frame(0, &[1, 2, 3, 4, 5, 6, 7]), &r),
        Err(MitError::Format)
    );
    let ext = MemFrame::new(ExtendedId::new(1).unwrap(), &[1, 2, 3, 4, 5, 6]).unwrap();
    assert_eq!(mit::decode_reply(&ext, &r), Err(MitError::Format));
    let remote = MemFrame::new_remote(StandardId::new(1).unwrap(), 6).unwrap();
    assert_eq!(mit::decode_reply(&remote, &r), Err(MitError::Format));
}

fn ranges() -> impl Strategy<Value = MotorRanges> {
    prop_oneof![
        Just(MotorRanges::BEN_KATZ),
        Just(MotorRanges::AK80_9),
        Just(MotorRanges::AK10_9),
        Just(MotorRanges::AK60_6),
        Just(MotorRanges::AK70_10),
        Just(MotorRanges::AK80_6),
        Just(MotorRanges::AK80_64),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn arbitrary_frames_never_panic(r in ranges(), data in proptest::collection::vec(any::<u8>(), 0..=8), id in 0u16..0x800) {
        let f = frame(id, &data);
        let reply = mit::decode_reply(&f, &r);
        prop_assert_eq!(reply.is_ok(), data.len() == 6 || data.len() == 8);
        if let Ok(rep) = reply {
            prop_assert!(rep.position.is_finite() && rep.velocity.is_finite() && rep.torque.is_finite());
            prop_assert!(rep.position >= r.p_min - 1e-3 && rep.position <= r.p_max + 1e-3);
        }
        let _ = mit::decode_command(&f, &r);
    }

    #[test]
    fn commands_round_trip_within_one_quantum(
        r in ranges(),
        q in -20.0f32..20.0, dq in -200.0f32..200.0, tau in -200.0f32..200.0, kp in -10.0f32..600.0, kd in -1.0f32..6.0,
    ) {
        let f: MemFrame = mit::encode_command(9, &r, &MotorCommand::servo(q, dq, tau, kp, kd)).unwrap();
        let back = mit::decode_command(&f, &r).unwrap();
        let near = |x: f32, lo: f32, hi: f32, bits: u32, got: f32| {
            let want = x.clamp(lo, hi);
            (got - want).abs() <= 2.0 * (hi - lo) / ((1u32 << bits) - 1) as f32 + 1e-3
        };
        prop_assert!(near(q, r.p_min, r.p_max, 16, back.q));
        prop_assert!(near(dq, r.v_min, r.v_max, 12, back.dq));
        prop_assert!(near(tau, r.t_min, r.t_max, 12, back.tau));
        prop_assert!(near(kp, r.kp_min, r.kp_max, 12, back.kp));
        prop_assert!(near(kd, r.kd_min, r.kd_max, 12, back.kd));
    }

    #[test]
    fn replies_round_trip_within_half_a_quantum(r in ranges(), p in -12.5f32..12.5, v in -8.0f32..8.0, t in -12.0f32..12.0, temp in any::<u8>(), err in 0u8..7) {
        let f: MemFrame = mit::encode_reply(0, 4, &r, p, v, t, Some((temp, err))).unwrap();
        let rep = mit::decode_reply(&f, &r).unwrap();
        prop_assert_eq!((rep.id, rep.temperature_c, rep.error), (4, Some(temp), Some(err)));
        // Rounded to the nearest count: half a quantum, plus f32 rounding of the scaling, which
        // is a few ulps of the range (a fixed 1e-5 was below one ulp of the ±144 N·m range: a
        // torque of 5.697 N·m came back 1e-5 beyond its half quantum, seed in the regressions).
        let half = |lo: f32, hi: f32, bits: u32| {
            0.5 * (hi - lo) / ((1u32 << bits) - 1) as f32 + 8.0 * f32::EPSILON * (hi - lo)
        };
        prop_assert!((rep.position - p).abs() <= half(r.p_min, r.p_max, 16));
        prop_assert!((rep.velocity - v.clamp(r.v_min, r.v_max)).abs() <= half(r.v_min, r.v_max, 12));
        prop_assert!((rep.torque - t.clamp(r.t_min, r.t_max)).abs() <= half(r.t_min, r.t_max, 12));
    }
}

/// Issue 13 (the fuzz round trip's one-quantum allowance): `encode_reply` truncated, so a value
/// decoded from a reply, a hair below its count after the f32 scaling, re-encoded one count
/// lower. Rounded to the nearest count, every count of every field of every motor's ranges
/// re-encodes to itself, and a value 0.9 count above a count goes to the next one.
#[test]
fn issue_13_encode_reply_rounds_to_the_nearest_quantum_so_decoded_replies_re_encode_exactly() {
    let all = [
        MotorRanges::BEN_KATZ,
        MotorRanges::AK80_9,
        MotorRanges::AK10_9,
        MotorRanges::AK60_6,
        MotorRanges::AK70_10,
        MotorRanges::AK80_6,
        MotorRanges::AK80_64,
    ];
    for r in all {
        for p in 0..=u16::MAX {
            let x = uint_to_float(p, r.p_min, r.p_max, 16);
            let f: MemFrame = mit::encode_reply(0, 1, &r, x, r.v_min, r.t_min, None).unwrap();
            assert_eq!(u16::from_be_bytes([f.data()[1], f.data()[2]]), p, "{r:?}");
        }
        for c in 0..=0xFFFu16 {
            let (v, t) = (
                uint_to_float(c, r.v_min, r.v_max, 12),
                uint_to_float(c, r.t_min, r.t_max, 12),
            );
            let f: MemFrame = mit::encode_reply(0, 1, &r, r.p_min, v, t, None).unwrap();
            let d = f.data();
            assert_eq!(
                (d[3] as u16) << 4 | (d[4] >> 4) as u16,
                c,
                "velocity, {r:?}"
            );
            assert_eq!(
                ((d[4] & 0x0F) as u16) << 8 | d[5] as u16,
                c,
                "torque, {r:?}"
            );
        }
    }
    let r = MotorRanges::AK80_9;
    let quantum = (r.p_max - r.p_min) / 65535.0;
    let above = uint_to_float(1000, r.p_min, r.p_max, 16) + 0.9 * quantum;
    let f: MemFrame = mit::encode_reply(0, 1, &r, above, 0.0, 0.0, None).unwrap();
    assert_eq!(u16::from_be_bytes([f.data()[1], f.data()[2]]), 1001);
}
