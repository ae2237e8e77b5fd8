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
