//! Serves simulated robots as Unitree MCUs over loopback UDP, for a firmware binary with the
//! Unitree backend pointed at 127.0.0.1.
//!
//! `cargo run --release -p sim --bin serve -- [--robot go1|a1] [--team] [--port 8007]
//! [--ticks N] [--timeout-s S]`: one robot standing on flat ground on `--port`, or with `--team`
//! two robots of that kind joined by the rod with the 10 kg payload, robot 0 on `--port` and
//! robot 1 on `--port + 1`. Lockstep: one 800 Hz tick per command from every host. Ends after
//! `--ticks` ticks (default: until the hosts stop sending for `--timeout-s`, default 5 s) and
//! prints one JSON line with what was served and the final ground truth.

use hal_unitree::Robot;
use sim::udp::{UdpRobotServer, serve_all};
use sim::{ForceSpec, RobotKind, Scenario, TeamSpec, World};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::time::Duration;

fn usage() -> ! {
    eprintln!("usage: serve [--robot go1|a1] [--team] [--port P] [--ticks N] [--timeout-s S]");
    std::process::exit(2)
}

fn main() {
    let mut wire = Robot::Go1;
    let mut team = false;
    let mut port: u16 = 8007;
    let mut ticks = u64::MAX;
    let mut timeout_s = 5.0;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut k = 0;
    while k < args.len() {
        let next = args.get(k + 1).map(String::as_str);
        match (args[k].as_str(), next) {
            ("--team", _) => {
                team = true;
                k += 1;
                continue;
            }
            ("--robot", Some("go1")) => wire = Robot::Go1,
            ("--robot", Some("a1")) => wire = Robot::A1,
            ("--port", Some(v)) => port = v.parse().unwrap_or_else(|_| usage()),
            ("--ticks", Some(v)) => ticks = v.parse().unwrap_or_else(|_| usage()),
            ("--timeout-s", Some(v)) => timeout_s = v.parse().unwrap_or_else(|_| usage()),
            _ => usage(),
        }
        k += 2;
    }
    let kind = match wire {
        Robot::Go1 => RobotKind::Go1,
        Robot::A1 => RobotKind::A1,
    };
    let scenario = if team {
        Scenario::team([kind, kind], 0.3, TeamSpec::paper(ForceSpec::paper(0.5)))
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
        let addr = SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port + i as u16));
        match UdpRobotServer::bind(addr, wire, i) {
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
    let served = match serve_all(
        &mut servers,
        &mut world,
        ticks,
        Duration::from_secs_f64(timeout_s),
    ) {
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
    println!(
        "{}",
        serde_json::json!({
            "bench": "sim_serve",
            "ticks_served": served,
            "sim_time_s": world.time_s(),
            "base_positions": bases,
            "rod_length_error_m": world.rod_length_error_m(),
            "rejected_datagrams": rejected,
        })
    );
}
