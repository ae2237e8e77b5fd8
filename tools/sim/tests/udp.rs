//! The unchanged Unitree UDP backend (hal_unitree's host side) drives a simulated robot served
//! over loopback with the same wire codec.
// Joint/leg/robot indices address several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use hal::{Hal, MotorCommand, RobotCommand, RobotState};
use hal_unitree::Robot;
use hal_unitree::udp::{UdpConfig, UnitreeUdp};
use sim::udp::{ServeError, UdpRobotServer};
use sim::{RobotKind, Scenario, World};
use std::net::SocketAddr;
use std::time::Duration;

const TICKS: u64 = 800;

#[test]
fn the_unitree_udp_backend_stands_a_simulated_go1_over_loopback() {
    let scn = Scenario::single(RobotKind::Go1, 0.3);
    let q0 = scn.robots[0].joint_positions;
    let h0 = scn.robots[0].base_position[2];
    let mut server = UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::Go1, 0).unwrap();
    let server_addr = server.local_addr().unwrap();
    let sim = std::thread::spawn(move || {
        let mut world = World::new(scn).unwrap();
        let served = server
            .serve(&mut world, TICKS, Duration::from_secs(5))
            .unwrap();
        (world, served, server.counters().rejected())
    });

    let config = UdpConfig::new(Robot::Go1)
        .with_robot_addr(server_addr)
        .with_local_addr("127.0.0.1:0".parse::<SocketAddr>().unwrap());
    let mut host = UnitreeUdp::open(config).unwrap();
    let mut cmd = RobotCommand::default();
    for j in 0..12 {
        cmd.motors[j] = MotorCommand::servo(q0[j] as f32, 0.0, 0.0, 200.0, 4.0);
    }
    let mut state = RobotState::default();
    let mut last_tick = 0;
    let mut received = 0;
    for _ in 0..TICKS {
        host.write_command(&cmd).unwrap();
        assert!(
            host.wait_readable(Duration::from_secs(5)).unwrap(),
            "simulator did not answer"
        );
        host.read_state(&mut state).unwrap();
        assert!(state.tick > last_tick || received == 0);
        last_tick = state.tick;
        received += 1;
    }
    let (mut world, served, rejected) = sim.join().unwrap();
    assert_eq!(served, TICKS);
    assert_eq!(rejected, 0);
    assert_eq!(received, TICKS);
    // The robot stood on the commands that crossed the wire.
    let (p, _) = world.base_pose(0);
    assert!((p[2] - h0).abs() < 0.03, "height {} vs {h0}", p[2]);
    // What the host decoded is what the simulator's sensors said (f32 passes the wire exactly).
    let truth = world.sensor_state(0);
    for j in 0..12 {
        assert_eq!(state.motors[j].q, truth.motors[j].q);
        assert_eq!(state.motors[j].dq, truth.motors[j].dq);
        assert!((state.motors[j].tau_est - truth.motors[j].tau_est).abs() <= 1.0 / 256.0);
    }
    assert_eq!(state.imu.quaternion_xyzw, truth.imu.quaternion_xyzw);
    for leg in 0..4 {
        assert!((state.foot_force[leg] - truth.foot_force[leg]).abs() <= 0.5);
    }
    // The world was stepped once per command: lockstep.
    assert_eq!(world.tick(), TICKS);
    let _ = world.min_obstacle_distance(1.0);
}

#[test]
fn the_server_refuses_non_loopback_addresses() {
    let r = UdpRobotServer::bind("0.0.0.0:0".parse().unwrap(), Robot::Go1, 0);
    assert!(matches!(r, Err(ServeError::NotLoopback(_))));
}

#[test]
fn garbage_datagrams_are_counted_and_skipped() {
    let mut world = World::new(Scenario::single(RobotKind::A1, 0.3)).unwrap();
    let mut server = UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::A1, 0).unwrap();
    let addr = server.local_addr().unwrap();
    let client = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    client.send_to(&[0u8; 17], addr).unwrap();
    let r = server.receive_command(&mut world, Duration::from_millis(300));
    assert!(matches!(r, Err(ServeError::Timeout)), "{r:?}");
    assert_eq!(server.counters().rejected(), 1);
}

#[test]
fn a_team_is_served_in_lockstep_one_socket_per_robot() {
    let team = sim::TeamSpec::paper(sim::ForceSpec::paper(0.5));
    let scn = Scenario::team([RobotKind::A1, RobotKind::A1], 0.3, team);
    let q0 = [scn.robots[0].joint_positions, scn.robots[1].joint_positions];
    let mut servers = Vec::new();
    for i in 0..2 {
        servers.push(UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::A1, i).unwrap());
    }
    let addrs: Vec<_> = servers.iter().map(|s| s.local_addr().unwrap()).collect();
    let sim = std::thread::spawn(move || {
        let mut world = World::new(scn).unwrap();
        let served =
            sim::udp::serve_all(&mut servers, &mut world, 400, Duration::from_secs(5)).unwrap();
        (world, served)
    });
    let mut hosts: Vec<_> = addrs
        .iter()
        .map(|a| {
            let config = UdpConfig::new(Robot::A1)
                .with_robot_addr(*a)
                .with_local_addr("127.0.0.1:0".parse::<SocketAddr>().unwrap());
            UnitreeUdp::open(config).unwrap()
        })
        .collect();
    let mut state = RobotState::default();
    for _ in 0..400 {
        for (i, host) in hosts.iter_mut().enumerate() {
            let mut cmd = RobotCommand::default();
            for j in 0..12 {
                cmd.motors[j] = MotorCommand::servo(q0[i][j] as f32, 0.0, 0.0, 200.0, 4.0);
            }
            host.write_command(&cmd).unwrap();
        }
        for host in hosts.iter_mut() {
            assert!(host.wait_readable(Duration::from_secs(5)).unwrap());
            host.read_state(&mut state).unwrap();
        }
    }
    let (world, served) = sim.join().unwrap();
    assert_eq!(served, 400);
    assert_eq!(world.tick(), 400);
    // Both robots stood under the rod and payload on commands that crossed the wire.
    for i in 0..2 {
        assert!(
            world.base_pose(i).0[2] > 0.2,
            "robot {i} fell: {:?}",
            world.base_pose(i)
        );
    }
    assert!(world.rod_length_error_m().unwrap() < 2e-3);
}

fn standing_command(q0: &[f64; 12]) -> RobotCommand {
    let mut cmd = RobotCommand::default();
    for j in 0..12 {
        cmd.motors[j] = MotorCommand::servo(q0[j] as f32, 0.0, 0.0, 200.0, 4.0);
    }
    cmd
}

/// A LowCmd datagram for `cmd`, as a host sends it.
fn low_cmd_bytes(wire: Robot, cmd: &RobotCommand) -> Vec<u8> {
    let mut tx = [0u8; hal_unitree::MAX_LOW_CMD_LEN];
    let n =
        hal_unitree::encode_low_cmd(wire, &hal_unitree::LowCmd::from_robot_command(cmd), &mut tx)
            .unwrap();
    tx[..n].to_vec()
}

/// Issue 13: `serve` took a valid command from any local port and sent that tick's state there.
/// It serves the first sender (or the configured peer) and refuses the others: not applied, not
/// answered, counted.
#[test]
fn issue_13_serve_refuses_a_second_peer() {
    let q0 = Scenario::single(RobotKind::Go1, 0.3).robots[0].joint_positions;
    let bytes = low_cmd_bytes(Robot::Go1, &standing_command(&q0));
    let first = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let second = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    second
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut world = World::new(Scenario::single(RobotKind::Go1, 0.3)).unwrap();

    let mut server = UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::Go1, 0).unwrap();
    let addr = server.local_addr().unwrap();
    first.send_to(&bytes, addr).unwrap();
    server
        .receive_command(&mut world, Duration::from_secs(2))
        .unwrap();
    assert_eq!(server.peer(), Some(first.local_addr().unwrap()));
    second.send_to(&bytes, addr).unwrap();
    let r = server.receive_command(&mut world, Duration::from_millis(300));
    assert!(matches!(r, Err(ServeError::Timeout)), "{r:?}");
    assert_eq!(server.refused_datagrams, 1);
    world.step();
    server.send_state(&world).unwrap();
    let mut buf = [0u8; 1024];
    assert!(
        second.recv_from(&mut buf).is_err(),
        "the second sender got a state"
    );
    first
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    assert_eq!(first.recv_from(&mut buf).unwrap().0, 807);

    // A configured peer is served from the start; the first sender is then refused.
    let mut server = UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::Go1, 0)
        .unwrap()
        .with_peer(second.local_addr().unwrap())
        .unwrap();
    let addr = server.local_addr().unwrap();
    first.send_to(&bytes, addr).unwrap();
    let r = server.receive_command(&mut world, Duration::from_millis(300));
    assert!(matches!(r, Err(ServeError::Timeout)), "{r:?}");
    assert_eq!(server.refused_datagrams, 1);
    second.send_to(&bytes, addr).unwrap();
    server
        .receive_command(&mut world, Duration::from_secs(2))
        .unwrap();
    assert!(
        UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::Go1, 0)
            .unwrap()
            .with_peer("10.0.0.1:8090".parse().unwrap())
            .is_err(),
        "a non-loopback peer is refused"
    );
}

/// Issue 13: a flood of valid commands ran the world 19 simulated s in 2 s and the robot fell.
/// Steps are rate limited to one per tick period of wall time, so 2 s of flooding advances at
/// most the wall time the serving took; the extra commands are coalesced (newest wins).
#[test]
fn issue_13_a_command_flood_advances_the_world_no_faster_than_real_time() {
    const FLOOD: Duration = Duration::from_secs(2);
    let scn = Scenario::single(RobotKind::Go1, 0.3);
    let bytes = low_cmd_bytes(
        Robot::Go1,
        &standing_command(&scn.robots[0].joint_positions),
    );
    let server = UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::Go1, 0).unwrap();
    let addr = server.local_addr().unwrap();
    let sim = std::thread::spawn(move || {
        let mut server = server;
        let mut world = World::new(scn).unwrap();
        let start = std::time::Instant::now();
        let served = server
            .serve(&mut world, u64::MAX, Duration::from_millis(200))
            .unwrap();
        (world, served, start.elapsed(), server.coalesced_commands)
    });
    let host = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let start = std::time::Instant::now();
    let mut sent = 0u64;
    // 20,000 commands/s, 16 times the tick rate (the unfixed server stepped once per command,
    // as fast as MuJoCo runs); paced so the flooder leaves the server a core. Bounded in time
    // and count: stops by itself.
    let mut ms = 0u64;
    while start.elapsed() < FLOOD && sent < 100_000 {
        for _ in 0..20 {
            if host.send_to(&bytes, addr).is_ok() {
                sent += 1;
            }
        }
        ms += 1;
        if let Some(wait) = Duration::from_millis(ms).checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
    }
    let (world, served, wall, coalesced) = sim.join().unwrap();
    let sim_s = world.time_s();
    eprintln!("flood: {sent} commands; {served} ticks, {sim_s:.3} s simulated in {wall:?}");
    assert!(
        sent > 2 * served,
        "the host did not flood ({sent} for {served} ticks)"
    );
    assert!(sim_s > 0.1, "the world hardly ran ({sim_s} s)");
    assert!(
        sim_s <= wall.as_secs_f64(),
        "{sim_s} s simulated in {wall:?} of wall time"
    );
    assert!(coalesced > 0);
}

/// Issue 13 (fidelity with legged_sdk): `serve` reported imu.rpy as zeros, an empty battery, IMU
/// temperature 0, and counted `tick` in 1.25 ms steps where the SDK documents milliseconds.
#[test]
fn issue_13_serve_reports_rpy_battery_imu_temperature_and_a_millisecond_tick() {
    const N: u64 = 400;
    let scn = Scenario::single(RobotKind::Go1, 0.3);
    // Front legs crouched, rear legs standing: the base pitches, so rpy is not trivially zero.
    let mut q0 = scn.robots[0].joint_positions;
    for leg in 0..2 {
        q0[3 * leg + 1] += 0.35;
        q0[3 * leg + 2] -= 0.7;
    }
    let mut server = UdpRobotServer::bind("127.0.0.1:0".parse().unwrap(), Robot::Go1, 0).unwrap();
    let server_addr = server.local_addr().unwrap();
    let sim = std::thread::spawn(move || {
        let mut world = World::new(scn).unwrap();
        server.serve(&mut world, N, Duration::from_secs(5)).unwrap();
        world
    });
    let config = UdpConfig::new(Robot::Go1)
        .with_robot_addr(server_addr)
        .with_local_addr("127.0.0.1:0".parse::<SocketAddr>().unwrap());
    let mut host = UnitreeUdp::open(config).unwrap();
    let cmd = standing_command(&q0);
    let mut state = RobotState::default();
    for _ in 0..N {
        host.write_command(&cmd).unwrap();
        assert!(host.wait_readable(Duration::from_secs(5)).unwrap());
        host.read_state(&mut state).unwrap();
    }
    let world = sim.join().unwrap();
    let truth = world.sensor_state(0);
    // tick: milliseconds of the sample's time (400 ticks of 1.25 ms = 500 ms).
    assert_eq!(state.tick, truth.timestamp_ns / 1_000_000);
    assert_eq!(state.tick, 500);
    let packet = host.last_packet();
    // rpy: the same rotation as the quaternion (checked through the URDF rpy convention).
    let rpy = packet.imu.rpy.map(f64::from);
    assert!(rpy[1].abs() > 0.05, "the base should pitch: {rpy:?}");
    let r_rpy = quad_model::spatial::rpy_to_matrix(&rpy);
    let [x, y, z, w] = state.imu.quaternion_xyzw.map(f64::from);
    let r_q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
        .to_rotation_matrix();
    assert!((r_rpy - r_q.matrix()).abs().max() < 1e-5, "{rpy:?}");
    assert_eq!(packet.imu.temperature, sim::udp::IMU_TEMPERATURE_C);
    // Battery: a charged 6S pack discharging.
    let bms = packet.bms;
    assert!(bms.soc >= 90, "{bms:?}");
    assert!(bms.current_ma < 0, "{bms:?}");
    let cells = &bms.cell_voltage_mv[..sim::udp::BATTERY_CELLS];
    assert!(
        cells.iter().all(|&mv| (4000..=4200).contains(&mv)),
        "{bms:?}"
    );
    assert!(
        bms.bq_ntc
            .iter()
            .chain(&bms.mcu_ntc)
            .all(|&t| (15..=45).contains(&t))
    );
}

fn parse(args: &str) -> Result<sim::serve_args::ServeArgs, String> {
    let v: Vec<String> = args.split_whitespace().map(String::from).collect();
    sim::serve_args::ServeArgs::parse(&v)
}

/// Issue 13: `serve --timeout-s nan` (or -1, inf) panicked. Each is a clear error now.
#[test]
fn issue_13_serve_timeouts_nan_negative_and_inf_are_clear_errors() {
    for bad in ["nan", "-1", "inf", "0", "-inf", "x"] {
        let e = parse(&format!("--timeout-s {bad}")).unwrap_err();
        assert!(e.contains("--timeout-s"), "{bad}: {e}");
    }
    assert_eq!(
        parse("--timeout-s 0.25").unwrap().timeout,
        Duration::from_millis(250)
    );
    assert!(parse("--ticks").unwrap_err().contains("missing value"));
    assert!(parse("--robot b2").is_err());
}

/// Issue 13: `serve --team --port 65535` served robot 1 on port 0 (the `+ 1` wrapped).
#[test]
fn issue_13_team_port_65535_is_an_error_not_port_0() {
    let e = parse("--team --port 65535").unwrap_err();
    assert!(e.contains("65536"), "{e}");
    let a = parse("--team --port 65534").unwrap();
    assert_eq!(a.robot_addr(1).port(), 65535);
    assert_eq!(parse("--port 65535").unwrap().robot_addr(0).port(), 65535);
    // Peers: one per robot, loopback only.
    assert!(parse("--team --peer 127.0.0.1:9000").is_err());
    assert!(parse("--peer 192.168.123.5:9000").is_err());
    assert_eq!(
        parse("--team --peer 127.0.0.1:9000 --peer 127.0.0.1:9001")
            .unwrap()
            .peers
            .len(),
        2
    );
}
