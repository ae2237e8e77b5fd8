//! Property/fuzz tests of every Unitree decoder: arbitrary bytes never panic, malformed packets
//! are rejected and counted, valid packets survive an encode/decode round trip, and any single
//! corrupted byte under the CRC is caught.

use hal::RobotState;
use hal_unitree::wire::{WireMotorCmd, WireMotorState};
use hal_unitree::{
    LowCmd, LowCmdReceiver, LowState, LowStateReceiver, Robot, crc, decode_low_cmd,
    decode_low_state, encode_low_cmd, encode_low_state,
};
use proptest::prelude::*;

fn robot() -> impl Strategy<Value = Robot> {
    prop_oneof![Just(Robot::Go1), Just(Robot::A1)]
}

/// Arbitrary datagrams, weighted towards the interesting lengths.
fn datagram() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..1000),
        proptest::collection::vec(any::<u8>(), 807),
        proptest::collection::vec(any::<u8>(), 771),
        proptest::collection::vec(any::<u8>(), 614),
        proptest::collection::vec(any::<u8>(), 610),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn arbitrary_bytes_never_panic_and_are_rejected_and_counted(r in robot(), bytes in datagram()) {
        let mut rx = LowStateReceiver::new(r);
        let mut out = RobotState::default();
        let accepted = rx.accept(&bytes, 0, &mut out).is_ok();
        // Random bytes pass the CRC with probability 2^-32; treat a pass as a finding.
        prop_assert!(!accepted);
        prop_assert_eq!(out, RobotState::default());
        prop_assert_eq!(rx.counters.rejected(), 1);
        prop_assert_eq!(rx.counters.accepted, 0);

        let mut cmd_rx = LowCmdReceiver::new(r);
        let mut packet = LowCmd::default();
        let mut command = hal::RobotCommand::default();
        prop_assert!(cmd_rx.accept(&bytes, &mut packet, &mut command).is_err());
        prop_assert_eq!(cmd_rx.counters.rejected(), 1);

        let mut s = LowState::default();
        prop_assert!(decode_low_state(r, &bytes, &mut s).is_err());
        let mut c = LowCmd::default();
        prop_assert!(decode_low_cmd(r, &bytes, &mut c).is_err());
    }

    /// Arbitrary bytes with a valid CRC appended: decoding must not panic, and whatever is
    /// accepted is finite (NaN-bearing packets are rejected and counted as such).
    #[test]
    fn crc_valid_garbage_never_panics_and_never_yields_nan(r in robot(), mut bytes in proptest::collection::vec(any::<u8>(), 807)) {
        bytes.truncate(r.low_state_len());
        crc::seal(&mut bytes);
        let mut rx = LowStateReceiver::new(r);
        let mut out = RobotState::default();
        match rx.accept(&bytes, 7, &mut out) {
            Ok(()) => prop_assert!(out.is_finite()),
            Err(_) => prop_assert_eq!(rx.counters.non_finite, 1),
        }
        let mut cmd = bytes.clone();
        cmd.truncate(r.low_cmd_len());
        crc::seal(&mut cmd);
        let mut c = LowCmd::default();
        let _ = decode_low_cmd(r, &cmd, &mut c);
    }
}

fn finite() -> impl Strategy<Value = f32> {
    -1e6f32..1e6
}

fn wire_motor_cmd() -> impl Strategy<Value = WireMotorCmd> {
    (
        any::<u8>(),
        finite(),
        finite(),
        any::<i16>(),
        0u16..32768,
        0u16..32768,
        any::<[u32; 3]>(),
    )
        .prop_map(|(mode, q, dq, tau, kp, kd, reserve)| WireMotorCmd {
            mode,
            q,
            dq,
            // Values on the wire's grid, so the round trip is exact.
            tau: tau as f32 / 256.0,
            kp: kp as f32 / 32.0,
            kd: kd as f32 / 16.0,
            reserve,
        })
}

fn wire_motor_state() -> impl Strategy<Value = WireMotorState> {
    (
        any::<u8>(),
        finite(),
        finite(),
        any::<i16>(),
        any::<i16>(),
        finite(),
        finite(),
        any::<i16>(),
        any::<i8>(),
        any::<[u32; 2]>(),
    )
        .prop_map(
            |(mode, q, dq, ddq, tau, q_raw, dq_raw, ddq_raw, temperature, reserve)| {
                WireMotorState {
                    mode,
                    q,
                    dq,
                    ddq: ddq as f32,
                    tau_est: tau as f32 / 256.0,
                    q_raw,
                    dq_raw,
                    ddq_raw: ddq_raw as f32,
                    temperature,
                    reserve,
                }
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn low_cmd_round_trips_and_any_covered_byte_flip_is_caught(
        r in robot(),
        motors in proptest::collection::vec(wire_motor_cmd(), 20),
        remote in any::<[u8; 40]>(),
        flip_at in any::<prop::sample::Index>(),
        flip in 1u8..=255,
    ) {
        let mut cmd = LowCmd { wireless_remote: remote, ..LowCmd::default() };
        cmd.motor_cmd.copy_from_slice(&motors);
        if r == Robot::A1 { cmd.head = [0; 2]; }
        let mut buf = [0u8; 614];
        let n = encode_low_cmd(r, &cmd, &mut buf).unwrap();
        let mut back = LowCmd::default();
        decode_low_cmd(r, &buf[..n], &mut back).unwrap();
        prop_assert_eq!(back, cmd);
        let at = flip_at.index(crc::covered_len(n));
        buf[at] ^= flip;
        let mut rx = LowCmdReceiver::new(r);
        let mut c = hal::RobotCommand::default();
        prop_assert!(rx.accept(&buf[..n], &mut back, &mut c).is_err());
        prop_assert_eq!(rx.counters.crc_errors, 1);
    }

    #[test]
    fn low_state_round_trips_and_any_covered_byte_flip_is_caught(
        r in robot(),
        motors in proptest::collection::vec(wire_motor_state(), 20),
        imu in proptest::collection::vec(finite(), 13),
        foot in any::<[i16; 4]>(),
        tick in any::<u32>(),
        flip_at in any::<prop::sample::Index>(),
        flip in 1u8..=255,
    ) {
        let mut s = LowState { foot_force: foot, tick, ..LowState::default() };
        s.motor_state.copy_from_slice(&motors);
        s.imu.quaternion.copy_from_slice(&imu[0..4]);
        s.imu.gyroscope.copy_from_slice(&imu[4..7]);
        s.imu.accelerometer.copy_from_slice(&imu[7..10]);
        s.imu.rpy.copy_from_slice(&imu[10..13]);
        if r == Robot::A1 { s.head = [0; 2]; }
        let mut buf = [0u8; 807];
        let n = encode_low_state(r, &s, &mut buf).unwrap();
        let mut back = LowState::default();
        decode_low_state(r, &buf[..n], &mut back).unwrap();
        prop_assert_eq!(back, s);
        let at = flip_at.index(crc::covered_len(n));
        buf[at] ^= flip;
        let mut rx = LowStateReceiver::new(r);
        let mut out = RobotState::default();
        prop_assert!(rx.accept(&buf[..n], 0, &mut out).is_err());
        prop_assert_eq!(rx.counters.crc_errors, 1);
    }
}
