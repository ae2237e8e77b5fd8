//! Golden bytes the SDK captures (`sdk_captures.rs`) do not cover: the CRC against the catalogue
//! definition of CRC-32/MPEG-2 at every packet length, the A1 layout (legged_sdk 3.3, no
//! captures) built field by field from the documented offsets, the extreme clamps and the
//! wire-range constants, refusal of non-finite commands, and rejection of damaged packets.

use hal_unitree::wire::{self, KD_MAX, KP_MAX, LowCmd, LowState, Robot, TAU_MAX, TAU_MIN};
use hal_unitree::{crc, decode_low_cmd, decode_low_state, encode_low_cmd, encode_low_state};

/// Table-free, byte-oriented CRC-32/MPEG-2 (poly 0x04C11DB7, init 0xFFFFFFFF, no reflection, no
/// xorout), written from the catalogue definition rather than from the crate's word loop.
fn crc32_mpeg2(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= (b as u32) << 24;
        for _ in 0..8 {
            crc = if crc & 0x8000_0000 != 0 {
                (crc << 1) ^ 0x04C1_1DB7
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// The SDK's packet CRC expressed through MPEG-2: each little-endian word is fed MSB first,
/// i.e. its bytes in reverse order; `(len/4 − 1)` words.
fn sdk_crc_reference(packet: &[u8]) -> u32 {
    let words = packet.len() / 4 - 1;
    let mut swapped = Vec::with_capacity(words * 4);
    for w in packet[..words * 4].chunks_exact(4) {
        swapped.extend([w[3], w[2], w[1], w[0]]);
    }
    crc32_mpeg2(&swapped)
}

fn seal_reference(packet: &mut [u8]) {
    let crc = sdk_crc_reference(packet);
    let n = packet.len();
    packet[n - 4..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn reference_crc_matches_the_catalogue_check_value() {
    // CRC-32/MPEG-2 check value over ASCII "123456789" (CRC catalogue): 0x0376E6E7.
    assert_eq!(crc32_mpeg2(b"123456789"), 0x0376_E6E7);
}

#[test]
fn word_crc_equals_mpeg2_over_byte_swapped_words() {
    // "1234" "5678" as LE words fed MSB first = MPEG-2 over "4321" "8765".
    assert_eq!(crc::crc32_words(b"12345678"), crc32_mpeg2(b"43218765"));
    // Empty input leaves the initial register.
    assert_eq!(crc::crc32_words(&[]), 0xFFFF_FFFF);
    // A trailing partial word is ignored, as the SDK's word count does.
    assert_eq!(
        crc::crc32_words(b"12345678xyz"),
        crc::crc32_words(b"12345678")
    );
    let mut rng = 0x1234_5678u32;
    for len in [8usize, 64, 610, 614, 771, 807] {
        let mut p = vec![0u8; len];
        for b in p.iter_mut() {
            rng = rng.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            *b = (rng >> 24) as u8;
        }
        assert_eq!(crc::packet_crc(&p), sdk_crc_reference(&p), "len {len}");
        assert_eq!(
            crc::crc32_words(&p),
            crc::crc32_words_bitwise(&p),
            "len {len}"
        );
    }
}

#[test]
fn crc_covers_len_div_4_minus_1_words() {
    assert_eq!(crc::covered_len(614), 152 * 4); // Go1 LowCmd: 152 words (0x98 in refineCmd)
    assert_eq!(crc::covered_len(807), 200 * 4); // Go1 LowState
    assert_eq!(crc::covered_len(610), 151 * 4); // A1 LowCmd
    assert_eq!(crc::covered_len(771), 191 * 4); // A1 LowState
    let mut p = vec![0u8; 614];
    let base = crc::packet_crc(&p);
    p[608] = 0xAA; // between the last covered word and the CRC: not covered
    p[609] = 0x55;
    assert_eq!(crc::packet_crc(&p), base);
    p[607] = 1; // last covered byte
    assert_ne!(crc::packet_crc(&p), base);
}

/// One motor record's packed fields: (mode, q, dq, τ i16, Kp u16, Kd u16).
type PackedMotor = (u8, f32, f32, i16, u16, u16);

fn f32_le(x: f32) -> [u8; 4] {
    x.to_le_bytes()
}

/// The same record on the A1 wire: levelFlag FF @0, motors from @10, CRC @606.
fn a1_cmd_reference(motors: &[PackedMotor]) -> Vec<u8> {
    let mut p = vec![0u8; 610];
    p[0] = 0xFF;
    for (i, &(mode, q, dq, tau, kp, kd)) in motors.iter().enumerate() {
        let at = 10 + 27 * i;
        p[at] = mode;
        p[at + 1..at + 5].copy_from_slice(&f32_le(q));
        p[at + 5..at + 9].copy_from_slice(&f32_le(dq));
        p[at + 9..at + 11].copy_from_slice(&tau.to_le_bytes());
        p[at + 11..at + 13].copy_from_slice(&kp.to_le_bytes());
        p[at + 13..at + 15].copy_from_slice(&kd.to_le_bytes());
    }
    seal_reference(&mut p);
    p
}

/// Worked example in the spirit of legged_sdk's example_position/example_torque: FR hip servo
/// to q = 0.1 rad with Kp = 5, Kd = 1 and τ_ff = −0.65 N·m; FR thigh pure torque 2.5 N·m with
/// the PosStopF/VelStopF sentinels; FL calf damping Kd = 3.
fn worked_example() -> (LowCmd, Vec<PackedMotor>) {
    // Every slot not set below is zero here (not the SDK's InitCmdData defaults).
    let mut cmd = LowCmd {
        motor_cmd: [wire::WireMotorCmd::default(); wire::MOTOR_SLOTS],
        ..LowCmd::default()
    };
    cmd.motor_cmd[0] = wire::WireMotorCmd {
        mode: 0x0A,
        q: 0.1,
        dq: 0.0,
        tau: -0.65,
        kp: 5.0,
        kd: 1.0,
        reserve: [0; 3],
    };
    cmd.motor_cmd[1] = wire::WireMotorCmd {
        mode: 0x0A,
        q: wire::POS_STOP_F,
        dq: wire::VEL_STOP_F,
        tau: 2.5,
        kp: 0.0,
        kd: 0.0,
        reserve: [0; 3],
    };
    cmd.motor_cmd[5] = wire::WireMotorCmd {
        mode: 0x00,
        q: 0.0,
        dq: 0.0,
        tau: 0.0,
        kp: 0.0,
        kd: 3.0,
        reserve: [0; 3],
    };
    // Expected packed fields computed by hand: −0.65·256 = −166.4 → −166 (trunc toward 0);
    // Kp 5·32 = 160; Kd 1·16 = 16; τ 2.5·256 = 640; Kd 3·16 = 48.
    let mut motors = vec![(0u8, 0.0f32, 0.0f32, 0i16, 0u16, 0u16); 20];
    motors[0] = (0x0A, 0.1, 0.0, -166, 160, 16);
    motors[1] = (0x0A, 2.146e9, 16000.0, 640, 0, 0);
    motors[5] = (0x00, 0.0, 0.0, 0, 0, 48);
    (cmd, motors)
}

#[test]
fn a1_low_cmd_worked_example_is_byte_exact() {
    let (cmd, motors) = worked_example();
    let expected = a1_cmd_reference(&motors);
    let mut out = [0u8; 610];
    let n = encode_low_cmd(Robot::A1, &cmd, &mut out).unwrap();
    assert_eq!(n, 610);
    assert_eq!(&out[..], &expected[..]);
    let mut back = LowCmd::default();
    decode_low_cmd(Robot::A1, &out, &mut back).unwrap();
    assert_eq!(back.motor_cmd[0].q, 0.1);
}

#[test]
fn out_of_range_gains_and_torques_are_clamped_not_wrapped() {
    let mut cmd = LowCmd::default();
    cmd.motor_cmd[0].tau = 500.0; // 500·256 = 128000 would wrap a 16-bit field
    cmd.motor_cmd[0].kp = 5000.0;
    cmd.motor_cmd[0].kd = 9000.0;
    cmd.motor_cmd[1].tau = -500.0;
    cmd.motor_cmd[1].kp = -3.0;
    cmd.motor_cmd[1].kd = -1.0;
    let mut out = [0u8; 614];
    encode_low_cmd(Robot::Go1, &cmd, &mut out).unwrap();
    let at0 = 22;
    let at1 = 22 + 27;
    assert_eq!(i16::from_le_bytes([out[at0 + 9], out[at0 + 10]]), i16::MAX);
    assert_eq!(u16::from_le_bytes([out[at0 + 11], out[at0 + 12]]), 32767);
    assert_eq!(u16::from_le_bytes([out[at0 + 13], out[at0 + 14]]), 32767);
    assert_eq!(i16::from_le_bytes([out[at1 + 9], out[at1 + 10]]), i16::MIN);
    assert_eq!(u16::from_le_bytes([out[at1 + 11], out[at1 + 12]]), 0);
    assert_eq!(u16::from_le_bytes([out[at1 + 13], out[at1 + 14]]), 0);
    assert_eq!(TAU_MAX, 32767.0 / 256.0);
    assert_eq!(TAU_MIN, -128.0);
    assert_eq!(KP_MAX * 32.0, 32767.0);
    assert_eq!(KD_MAX * 16.0, 32767.0);
}

#[test]
fn non_finite_commands_are_refused_and_nothing_is_written() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut cmd = LowCmd::default();
        cmd.motor_cmd[7].dq = bad;
        let mut out = [0x77u8; 614];
        let e = encode_low_cmd(Robot::Go1, &cmd, &mut out).unwrap_err();
        assert_eq!(e, wire::CodecError::NonFinite { motor: Some(7) });
        assert!(out.iter().all(|&b| b == 0x77));
    }
}

#[test]
fn a1_low_state_decodes_fields_at_documented_offsets() {
    let mut p = vec![0u8; 771];
    p[0] = 0xFF;
    p[1..3].copy_from_slice(&7u16.to_le_bytes()); // commVersion
    p[3..5].copy_from_slice(&9u16.to_le_bytes()); // robotID
    p[5..9].copy_from_slice(&0xDEAD_BEEFu32.to_le_bytes()); // SN
    p[10..14].copy_from_slice(&f32_le(1.0)); // quaternion w @10
    p[63 + 32 * 2 + 1..63 + 32 * 2 + 5].copy_from_slice(&f32_le(-1.5)); // motor 2 q
    p[63 + 32 * 2 + 11..63 + 32 * 2 + 13].copy_from_slice(&512i16.to_le_bytes()); // tauEst 2 N·m
    p[703..705].copy_from_slice(&77i16.to_le_bytes()); // footForce[0]
    p[719..723].copy_from_slice(&99u32.to_le_bytes()); // tick
    seal_reference(&mut p);
    let mut s = LowState::default();
    decode_low_state(Robot::A1, &p, &mut s).unwrap();
    assert_eq!((s.comm_version, s.robot_id, s.sn[0]), (7, 9, 0xDEAD_BEEF));
    assert_eq!(s.imu.quaternion[0], 1.0);
    assert_eq!(s.motor_state[2].q, -1.5);
    assert_eq!(s.motor_state[2].tau_est, 2.0);
    assert_eq!(s.foot_force[0], 77);
    assert_eq!(s.tick, 99);
    let mut out = [0u8; 771];
    encode_low_state(Robot::A1, &s, &mut out).unwrap();
    assert_eq!(&out[..], &p[..]);
}

#[test]
fn wire_lengths_match_the_sdk() {
    assert_eq!(Robot::Go1.low_cmd_len(), 614);
    assert_eq!(Robot::Go1.low_state_len(), 807);
    assert_eq!(Robot::A1.low_cmd_len(), 610);
    assert_eq!(Robot::A1.low_state_len(), 771);
}

#[test]
fn corrupted_and_truncated_packets_are_rejected() {
    // A valid Go1 LowState: the one Unitree's SDK decoded in the captures.
    let p = include_bytes!("data/sdk-v3.8/state.bin").to_vec();
    let mut s = LowState::default();
    let mut bad = p.clone();
    bad[100] ^= 0x01;
    assert!(matches!(
        decode_low_state(Robot::Go1, &bad, &mut s),
        Err(wire::CodecError::Crc { .. })
    ));
    assert!(matches!(
        decode_low_state(Robot::Go1, &p[..806], &mut s),
        Err(wire::CodecError::Length {
            expected: 807,
            got: 806
        })
    ));
    assert!(matches!(
        decode_low_state(Robot::A1, &p, &mut s),
        Err(wire::CodecError::Length { .. })
    ));
    assert_eq!(s, LowState::default(), "output untouched on error");
    // A LowCmd with a valid CRC but a high-level flag (0xEE) is not a low-level command.
    let (cmd, _) = worked_example();
    let mut out = [0u8; 614];
    encode_low_cmd(
        Robot::Go1,
        &LowCmd {
            level_flag: 0xEE,
            ..cmd
        },
        &mut out,
    )
    .unwrap();
    let mut back = LowCmd::default();
    assert_eq!(
        decode_low_cmd(Robot::Go1, &out, &mut back),
        Err(wire::CodecError::Header)
    );
}
