//! Golden tests from Unitree's own SDK: packets that legged_sdk v3.8 produced and read (see
//! `tests/data/sdk-v3.8/README.md`). Every LowCmd spec is encoded with this crate's codec and
//! compared byte for byte with what the SDK sent; where a spec's value is outside a 16-bit
//! field's range the SDK wraps it and this crate clamps, and both are asserted. The SDK's reading
//! of a LowState is compared field by field with this crate's decoding of the same datagram.

use hal_unitree::wire::{
    KD_MAX, KD_SCALE, KP_MAX, KP_SCALE, LowCmd, LowState, MOTOR_SLOTS, Robot, TAU_MAX, TAU_MIN,
    TAU_SCALE, WireMotorCmd,
};
use hal_unitree::{crc, decode_low_cmd, decode_low_state, encode_low_cmd, encode_low_state};

/// The captures, relative to the crate root.
const DATA: &str = "tests/data/sdk-v3.8";

fn hex_bytes(text: &str) -> Vec<u8> {
    let text = text.trim();
    assert_eq!(text.len() % 2, 0);
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&text[i..i + 2], 16).unwrap())
        .collect()
}

fn capture(name: &str) -> Vec<u8> {
    let path = format!("{}/{DATA}/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn capture_text(name: &str) -> String {
    String::from_utf8(capture(name)).unwrap()
}

/// A `.spec` file read into the SDK's `LowCmd` fields (token order of the README).
fn parse_spec(text: &str) -> LowCmd {
    let t: Vec<u32> = text
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    assert_eq!(
        t.len(),
        4 + 5 + MOTOR_SLOTS * 9 + 4 + 40 + 1,
        "spec token count"
    );
    let byte = |i: usize| u8::try_from(t[i]).unwrap();
    let float = |i: usize| f32::from_bits(t[i]);
    let mut cmd = LowCmd {
        head: [byte(0), byte(1)],
        level_flag: byte(2),
        frame_reserve: byte(3),
        sn: [t[4], t[5]],
        version: [t[6], t[7]],
        band_width: u16::try_from(t[8]).unwrap(),
        ..LowCmd::default()
    };
    for (slot, m) in cmd.motor_cmd.iter_mut().enumerate() {
        let at = 9 + 9 * slot;
        *m = WireMotorCmd {
            mode: byte(at),
            q: float(at + 1),
            dq: float(at + 2),
            tau: float(at + 3),
            kp: float(at + 4),
            kd: float(at + 5),
            reserve: [t[at + 6], t[at + 7], t[at + 8]],
        };
    }
    let at = 9 + 9 * MOTOR_SLOTS;
    cmd.bms = [byte(at), byte(at + 1), byte(at + 2), byte(at + 3)];
    for (i, b) in cmd.wireless_remote.iter_mut().enumerate() {
        *b = byte(at + 4 + i);
    }
    cmd.reserve = t[at + 44];
    cmd
}

/// Where the Go1 LowCmd's motor records are (legged_sdk 3.8 `comm.h`): 20 × 27 bytes from 22;
/// within a record τ, Kp and Kd are 16-bit fields at 9, 11 and 13.
const MOTORS_AT: usize = 22;
const RECORD_LEN: usize = 27;
const TAU_AT: usize = 9;
const KP_AT: usize = 11;
const KD_AT: usize = 13;

/// A 16-bit field of the motor command record (τ, Kp or Kd) and its value in the spec.
struct Field {
    name: &'static str,
    at: usize,
    value: f32,
    scale: f32,
    lo: f32,
    hi: f32,
}

fn fields(m: &WireMotorCmd) -> [Field; 3] {
    [
        Field {
            name: "tau",
            at: TAU_AT,
            value: m.tau,
            scale: TAU_SCALE,
            lo: TAU_MIN,
            hi: TAU_MAX,
        },
        Field {
            name: "kp",
            at: KP_AT,
            value: m.kp,
            scale: KP_SCALE,
            lo: 0.0,
            hi: KP_MAX,
        },
        Field {
            name: "kd",
            at: KD_AT,
            value: m.kd,
            scale: KD_SCALE,
            lo: 0.0,
            hi: KD_MAX,
        },
    ]
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

/// What the SDK sends for `x` (captures' README): `trunc(x · scale)` as a 32-bit integer, of
/// which the low 16 bits go on the wire, so a value outside the field wraps.
fn sdk_wrapped(x: f32, scale: f32) -> u16 {
    (x * scale).trunc() as i32 as u16
}

/// Encodes `NAME.spec` and checks it against `NAME.sdk.hex`: every in-range field byte for byte;
/// every out-of-range field clamped by us and wrapped by the SDK. Returns how many fields were
/// out of range.
fn check_against_sdk(name: &str) -> usize {
    let cmd = parse_spec(&capture_text(&format!("{name}.spec")));
    let sdk = hex_bytes(&capture_text(&format!("{name}.sdk.hex")));
    assert_eq!(sdk.len(), Robot::Go1.low_cmd_len(), "{name}");
    let mut ours = [0u8; 614];
    assert_eq!(encode_low_cmd(Robot::Go1, &cmd, &mut ours).unwrap(), 614);

    let motors_end = MOTORS_AT + MOTOR_SLOTS * RECORD_LEN;
    assert_eq!(ours[..MOTORS_AT], sdk[..MOTORS_AT], "{name}: header");
    assert_eq!(
        ours[motors_end..610],
        sdk[motors_end..610],
        "{name}: bms, remote, reserve"
    );
    let mut out_of_range = 0;
    for (slot, m) in cmd.motor_cmd.iter().enumerate() {
        let at = MOTORS_AT + slot * RECORD_LEN;
        let (ours, sdk) = (&ours[at..at + RECORD_LEN], &sdk[at..at + RECORD_LEN]);
        assert_eq!(
            ours[..TAU_AT],
            sdk[..TAU_AT],
            "{name} slot {slot}: mode, q, dq"
        );
        assert_eq!(ours[15..], sdk[15..], "{name} slot {slot}: reserve");
        for f in fields(m) {
            let (o, s) = (u16_at(ours, f.at), u16_at(sdk, f.at));
            if (f.lo..=f.hi).contains(&f.value) {
                assert_eq!(o, s, "{name} slot {slot} {}: {}", f.name, f.value);
                continue;
            }
            out_of_range += 1;
            let clamped = if f.value > f.hi {
                i16::MAX
            } else if f.lo == 0.0 {
                0
            } else {
                i16::MIN
            };
            assert_eq!(o, clamped as u16, "{name} slot {slot} {}: we clamp", f.name);
            assert_eq!(
                s,
                sdk_wrapped(f.value, f.scale),
                "{name} slot {slot} {}: SDK wraps",
                f.name
            );
        }
    }
    // The SDK seals with the CRC this crate computes, also when its fields wrapped.
    assert_eq!(
        crc::stored_crc(&sdk),
        Some(crc::packet_crc(&sdk)),
        "{name}: SDK CRC"
    );
    if out_of_range == 0 {
        assert_eq!(ours[610..], sdk[610..], "{name}: CRC");
    }
    out_of_range
}

#[test]
fn go1_low_cmd_worked_example_matches_the_sdk() {
    assert_eq!(check_against_sdk("golden"), 0);
}

#[test]
fn go1_low_cmd_with_every_field_set_matches_the_sdk() {
    assert_eq!(check_against_sdk("full"), 0);
}

#[test]
fn go1_low_cmd_out_of_range_rows_are_clamped_where_the_sdk_wraps() {
    // Slots 4..9 and 11 hold τ ±200, Kp 1500, Kd 3000, negative gains, and Kp 1024 / Kd 2048 (one
    // count past the 16-bit field): eight fields; the other rows (edges inside the ranges) agree.
    assert_eq!(check_against_sdk("edge"), 8);
    // The README's example: τ = 200 N·m reaches the motor as −56 N·m from the SDK; we send the
    // largest torque the field holds.
    let sdk = hex_bytes(&capture_text("edge.sdk.hex"));
    let at = MOTORS_AT + 4 * RECORD_LEN + TAU_AT;
    assert_eq!(u16_at(&sdk, at) as i16 as f32 / TAU_SCALE, -56.0);
}

#[test]
fn go1_low_cmd_sent_by_the_sdk_decodes_to_the_spec_values() {
    for name in ["golden", "full"] {
        let spec = parse_spec(&capture_text(&format!("{name}.spec")));
        let sdk = hex_bytes(&capture_text(&format!("{name}.sdk.hex")));
        let mut back = LowCmd::default();
        decode_low_cmd(Robot::Go1, &sdk, &mut back).unwrap();
        let quantised = |x: f32, scale: f32| (x * scale).trunc() / scale;
        for (slot, (b, s)) in back.motor_cmd.iter().zip(spec.motor_cmd.iter()).enumerate() {
            assert_eq!(
                (b.mode, b.q.to_bits(), b.dq.to_bits(), b.reserve),
                (s.mode, s.q.to_bits(), s.dq.to_bits(), s.reserve),
                "{name} slot {slot}"
            );
            assert_eq!(b.tau, quantised(s.tau, TAU_SCALE), "{name} slot {slot}");
            assert_eq!(b.kp, quantised(s.kp, KP_SCALE), "{name} slot {slot}");
            assert_eq!(b.kd, quantised(s.kd, KD_SCALE), "{name} slot {slot}");
        }
        assert_eq!(
            (
                back.head,
                back.level_flag,
                back.frame_reserve,
                back.sn,
                back.version
            ),
            (
                spec.head,
                spec.level_flag,
                spec.frame_reserve,
                spec.sn,
                spec.version
            ),
            "{name}"
        );
        assert_eq!(
            (
                back.band_width,
                back.bms,
                back.wireless_remote,
                back.reserve
            ),
            (
                spec.band_width,
                spec.bms,
                spec.wireless_remote,
                spec.reserve
            ),
            "{name}"
        );
    }
}

#[test]
fn default_low_cmd_is_the_sdks_init_cmd_data() {
    let sdk = hex_bytes(&capture_text("initcmd.sdk.hex"));
    let mut ours = [0u8; 614];
    encode_low_cmd(Robot::Go1, &LowCmd::default(), &mut ours).unwrap();
    assert_eq!(ours[..], sdk[..]);
}

/// `state.sdk.txt`: one record per line, each value after its label.
struct SdkReading {
    lines: Vec<Vec<String>>,
}

impl SdkReading {
    /// The `n` tokens after `key` on the line whose first tokens are `line`.
    fn get(&self, line: &[&str], key: &str, n: usize) -> Vec<String> {
        let l = self
            .lines
            .iter()
            .find(|l| l.len() >= line.len() && l.iter().zip(line).all(|(a, b)| a == b))
            .unwrap_or_else(|| panic!("no line {line:?}"));
        let at = l[line.len() - 1..]
            .iter()
            .position(|t| t == key)
            .unwrap_or_else(|| panic!("no {key} on {line:?}"))
            + line.len()
            - 1;
        l[at + 1..at + 1 + n].to_vec()
    }
    fn ints<T: std::str::FromStr>(&self, line: &[&str], key: &str, n: usize) -> Vec<T>
    where
        T::Err: std::fmt::Debug,
    {
        self.get(line, key, n)
            .iter()
            .map(|t| t.parse().unwrap())
            .collect()
    }
    fn int<T: std::str::FromStr>(&self, line: &[&str], key: &str) -> T
    where
        T::Err: std::fmt::Debug,
    {
        self.ints(line, key, 1).remove(0)
    }
    /// Floats, given as hex bit patterns.
    fn float_bits(&self, line: &[&str], key: &str, n: usize) -> Vec<u32> {
        self.get(line, key, n)
            .iter()
            .map(|t| u32::from_str_radix(t, 16).unwrap())
            .collect()
    }
}

fn bits(values: &[f32]) -> Vec<u32> {
    values.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn go1_low_state_decodes_as_the_sdk_reads_it() {
    let packet = capture("state.bin");
    let sdk = SdkReading {
        lines: capture_text("state.sdk.txt")
            .lines()
            .map(|l| l.split_whitespace().map(String::from).collect())
            .collect(),
    };
    let mut s = LowState::default();
    decode_low_state(Robot::Go1, &packet, &mut s).unwrap();

    assert_eq!(s.head.to_vec(), sdk.ints::<u8>(&["head"], "head", 2));
    assert_eq!(s.level_flag, sdk.int::<u8>(&["head"], "level"));
    assert_eq!(s.frame_reserve, sdk.int::<u8>(&["head"], "frameReserve"));
    assert_eq!(s.sn.to_vec(), sdk.ints::<u32>(&["SN"], "SN", 2));
    assert_eq!(s.version.to_vec(), sdk.ints::<u32>(&["SN"], "version", 2));
    assert_eq!(s.band_width, sdk.int::<u16>(&["SN"], "bandWidth"));

    // The IMU block as it is on the wire (quaternion in the SDK's w, x, y, z order).
    let imu = &s.imu;
    assert_eq!(
        bits(&imu.quaternion),
        sdk.float_bits(&["imu", "quat"], "quat", 4)
    );
    assert_eq!(
        bits(&imu.gyroscope),
        sdk.float_bits(&["imu", "gyro"], "gyro", 3)
    );
    assert_eq!(
        bits(&imu.accelerometer),
        sdk.float_bits(&["imu", "acc"], "acc", 3)
    );
    assert_eq!(bits(&imu.rpy), sdk.float_bits(&["imu", "rpy"], "rpy", 3));
    assert_eq!(imu.temperature, sdk.int::<i8>(&["imu", "temp"], "temp"));

    for (i, m) in s.motor_state.iter().enumerate() {
        let index = i.to_string();
        let line = ["motor", index.as_str()];
        let f = |key| sdk.float_bits(&line, key, 1)[0];
        assert_eq!(m.mode, sdk.int::<u8>(&line, "mode"), "motor {i}");
        assert_eq!(
            bits(&[m.q, m.dq, m.ddq, m.tau_est, m.q_raw, m.dq_raw, m.ddq_raw]),
            ["q", "dq", "ddq", "tauEst", "q_raw", "dq_raw", "ddq_raw"].map(f),
            "motor {i}"
        );
        assert_eq!(m.temperature, sdk.int::<i8>(&line, "temp"), "motor {i}");
        assert_eq!(
            m.reserve.to_vec(),
            sdk.ints::<u32>(&line, "res", 2),
            "motor {i}"
        );
    }

    let b = &s.bms;
    let ver = ["bms", "ver"];
    assert_eq!(
        vec![b.version_h, b.version_l],
        sdk.ints::<u8>(&ver, "ver", 2)
    );
    assert_eq!(b.status, sdk.int::<u8>(&ver, "status"));
    assert_eq!(b.soc, sdk.int::<u8>(&ver, "SOC"));
    assert_eq!(b.current_ma, sdk.int::<i32>(&ver, "current"));
    assert_eq!(b.cycle, sdk.int::<u16>(&ver, "cycle"));
    assert_eq!(b.bq_ntc.to_vec(), sdk.ints::<i8>(&ver, "BQ", 2));
    assert_eq!(b.mcu_ntc.to_vec(), sdk.ints::<i8>(&ver, "MCU", 2));
    assert_eq!(
        b.cell_voltage_mv.to_vec(),
        sdk.ints::<u16>(&["bms", "cell"], "cell", 10)
    );

    assert_eq!(
        s.foot_force.to_vec(),
        sdk.ints::<i16>(&["footForce"], "footForce", 4)
    );
    assert_eq!(
        s.foot_force_est.to_vec(),
        sdk.ints::<i16>(&["footForce"], "est", 4)
    );
    assert_eq!(s.tick, sdk.int::<u32>(&["tick"], "tick"));
    assert_eq!(
        s.wireless_remote.to_vec(),
        sdk.ints::<u8>(&["wr"], "wr", 40)
    );
    assert_eq!(s.reserve, sdk.int::<u32>(&["reserve"], "reserve"));

    // A simulated robot encoding what was read sends the SDK's datagram again.
    let mut out = [0u8; 807];
    encode_low_state(Robot::Go1, &s, &mut out).unwrap();
    assert_eq!(out[..], packet[..]);
}
