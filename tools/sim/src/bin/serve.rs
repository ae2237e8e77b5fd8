//! Serves simulated robots as Unitree MCUs over loopback UDP, for a firmware binary with the
//! Unitree backend pointed at 127.0.0.1.
//!
//! `cargo run --release -p sim --bin serve -- [--robot go1|a1] [--team] [--payload-kg KG]
//! [--force-n N] [--port 8007] [--peer ADDR]... [--ticks N] [--timeout-s S]`: one robot standing
//! on flat ground on `--port`, or with `--team` two robots of that kind joined by the paper's 1 m
//! rod with its payload (`--payload-kg`, default the paper's 10 kg) under the random force
//! (`--force-n`, default the paper's ±15 N), robot 0 on `--port` and robot 1 on `--port + 1`. Each robot serves one host: the `--peer` given for it
//! (once per robot, in order) or else the first that sends a valid command. Lockstep: one
//! 800 Hz tick per command from every host, never faster than real time. Ends after
//! `--ticks` ticks (default: until the hosts stop sending for `--timeout-s`, default 5 s) and
//! prints one JSON line with what was served and the final ground truth (for a team also the
//! largest rod length error and the lowest payload height seen over the run).

use hal_unitree::Robot;
use sim::serve_args::{ServeArgs, USAGE};
use sim::udp::{UdpRobotServer, serve_all_observed};
use sim::{ForceSpec, PayloadSpec, RobotKind, Scenario, TeamSpec, World};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args = match ServeArgs::parse(&args) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("serve: {e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    let kind = match args.wire {
        Robot::Go1 => RobotKind::Go1,
        Robot::A1 => RobotKind::A1,
    };
    let scenario = if args.team {
        let team = TeamSpec {
            payload: PayloadSpec {
                mass_kg: args.payload_kg,
                ..PayloadSpec::PAPER
            },
            ..TeamSpec::paper(ForceSpec::symmetric(args.force_n, 0.5))
        };
        Scenario::team([kind, kind], 0.3, team)
    } else {
        Scenario::single(kind, 0.3)
    };
    let mut world = match World::new(scenario) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("world: {e}");
            std::process::exit(1);
        }
    };
    let mut servers = Vec::new();
    for i in 0..world.num_robots() {
        let addr = args.robot_addr(i);
        let server =
            UdpRobotServer::bind(addr, args.wire, i).and_then(|s| match args.peers.get(i) {
                Some(peer) => s.with_peer(*peer),
                None => Ok(s),
            });
        match server {
            Ok(s) => {
                eprintln!("robot {i} ({}) served on {addr}", kind.name());
                servers.push(s);
            }
            Err(e) => {
                eprintln!("bind {addr}: {e}");
                std::process::exit(1);
            }
        }
    }
    // The team's figures over the whole run, not only at its end.
    let mut rod_error_max_m: Option<f64> = None;
    let mut payload_z_min_m: Option<f64> = None;
    let observe = |world: &World| {
        if let Some(e) = world.rod_length_error_m() {
            rod_error_max_m = Some(rod_error_max_m.map_or(e, |m: f64| m.max(e)));
        }
        if let Some((p, _)) = world.payload_pose() {
            payload_z_min_m = Some(payload_z_min_m.map_or(p[2], |m: f64| m.min(p[2])));
        }
    };
    let served =
        match serve_all_observed(&mut servers, &mut world, args.ticks, args.timeout, observe) {
            Ok(n) => n,
            Err(e) => {
                eprintln!("serving failed: {e}");
                std::process::exit(1);
            }
        };
    let bases: Vec<_> = (0..world.num_robots())
        .map(|i| world.base_pose(i).0)
        .collect();
    let rejected: Vec<_> = servers.iter().map(|s| s.counters().rejected()).collect();
    let refused: Vec<_> = servers.iter().map(|s| s.refused_datagrams).collect();
    let coalesced: Vec<_> = servers.iter().map(|s| s.coalesced_commands).collect();
    println!(
        "{}",
        serde_json::json!({
            "bench": "sim_serve",
            "ticks_served": served,
            "sim_time_s": world.time_s(),
            "base_positions": bases,
            "rod_length_error_m": world.rod_length_error_m(),
            "rod_length_error_max_m": rod_error_max_m,
            "payload_position": world.payload_pose().map(|(p, _)| p),
            "payload_z_min_m": payload_z_min_m,
            "rejected_datagrams": rejected,
            "refused_datagrams": refused,
            "coalesced_commands": coalesced,
        })
    );
}
