//! Same seed, same run: bit-identical state hashes within one process and across processes.
// Joint/leg/robot indices address several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use hal::{Hal, MotorCommand, RobotCommand};
use sim::{ForceSpec, RobotKind, Scenario, TeamSpec, World};

const TICKS: usize = 800;

fn run(seed: u64) -> u64 {
    let team = TeamSpec::paper(ForceSpec::paper(0.05));
    let mut scn = Scenario::team([RobotKind::Aliengo, RobotKind::Go1], 0.35, team);
    scn.seed = seed;
    scn.sensors.q_std = 0.002;
    scn.sensors.gyro_std = 0.01;
    let q0 = [scn.robots[0].joint_positions, scn.robots[1].joint_positions];
    let mut world = World::new(scn).unwrap();
    let mut state = hal::RobotState::default();
    for _ in 0..TICKS {
        for i in 0..2 {
            let _ = world.robot(i).read_state(&mut state);
            // Feed measured (noisy) angles back so the noise stream influences the physics.
            let mut c = RobotCommand::default();
            for j in 0..12 {
                let q = q0[i][j] as f32;
                c.motors[j] =
                    MotorCommand::servo(q, 0.0, 5.0 * (q - state.motors[j].q), 100.0, 2.5);
            }
            world.robot(i).write_command(&c).unwrap();
        }
        world.step();
    }
    world.state_hash()
}

#[test]
fn same_seed_gives_a_bit_identical_run_in_process_and_across_processes() {
    let a = run(42);
    let b = run(42);
    assert_eq!(a, b, "two runs in one process differ");
    assert_ne!(a, run(43), "the seed has no effect");
    if std::env::var_os("SIM_DETERMINISM_CHILD").is_some() {
        println!("HASH {a:016x}");
        return;
    }
    // Run this same test in a fresh process and compare its hash.
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new(exe)
        .args([
            "--exact",
            "same_seed_gives_a_bit_identical_run_in_process_and_across_processes",
            "--nocapture",
        ])
        .env("SIM_DETERMINISM_CHILD", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "child failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("HASH "))
        .unwrap_or_else(|| panic!("no hash in {text}"));
    assert_eq!(
        line,
        format!("HASH {a:016x}"),
        "another process computed another state"
    );
}
