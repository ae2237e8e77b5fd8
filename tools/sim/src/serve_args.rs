//! The `serve` binary's command line, parsed and validated in one place so that every bad value
//! is a clear error before anything is bound (and so the rules are tested without a process).

use hal_unitree::Robot;
use std::net::SocketAddr;
use std::time::Duration;

/// Usage line of the `serve` binary.
pub const USAGE: &str = "usage: serve [--robot go1|a1] [--team] [--payload-kg KG] [--force-n N] \
[--port P] [--peer ADDR]... [--ticks N] [--timeout-s S]";

/// What `serve` was asked to do.
#[derive(Clone, Debug, PartialEq)]
pub struct ServeArgs {
    /// Packet layout (and robot kind).
    pub wire: Robot,
    /// Two robots joined by the rod instead of one.
    pub team: bool,
    /// With `--team`: the payload's mass, kg (default 10, the paper's; a pair of Go1s walks
    /// the courses with 5).
    pub payload_kg: f64,
    /// With `--team`: bound of the random force on the payload, every component uniform in
    /// ±this, redrawn every 0.5 s, N (default 15, the paper's; 0 for none).
    pub force_n: f64,
    /// UDP port of robot 0; robot `i` is served on `port + i`.
    pub port: u16,
    /// The host address each robot serves, in robot order (empty: the first sender each).
    pub peers: Vec<SocketAddr>,
    /// Ticks to serve at most.
    pub ticks: u64,
    /// How long the hosts may stay silent before serving ends.
    pub timeout: Duration,
}

impl ServeArgs {
    /// Robots served: 2 with `--team`, else 1.
    pub fn num_robots(&self) -> usize {
        if self.team { 2 } else { 1 }
    }

    /// Parses the arguments after the program name. Errors name the offending argument.
    pub fn parse(args: &[String]) -> Result<ServeArgs, String> {
        let mut a = ServeArgs {
            wire: Robot::Go1,
            team: false,
            payload_kg: 10.0,
            force_n: 15.0,
            port: 8007,
            peers: Vec::new(),
            ticks: u64::MAX,
            timeout: Duration::from_secs(5),
        };
        let mut k = 0;
        while k < args.len() {
            let flag = args[k].as_str();
            if flag == "--team" {
                a.team = true;
                k += 1;
                continue;
            }
            let value = args
                .get(k + 1)
                .ok_or_else(|| format!("{flag}: missing value"))?;
            match flag {
                "--robot" => {
                    a.wire = match value.as_str() {
                        "go1" => Robot::Go1,
                        "a1" => Robot::A1,
                        _ => return Err(format!("--robot {value}: expected go1 or a1")),
                    }
                }
                "--payload-kg" | "--force-n" => {
                    let x: f64 = value
                        .parse()
                        .ok()
                        .filter(|x: &f64| x.is_finite() && *x >= 0.0)
                        .ok_or_else(|| format!("{flag} {value}: expected a number >= 0"))?;
                    if flag == "--payload-kg" {
                        if x == 0.0 {
                            return Err(format!("{flag} {value}: expected a mass > 0"));
                        }
                        a.payload_kg = x;
                    } else {
                        a.force_n = x;
                    }
                }
                "--port" => {
                    a.port = value
                        .parse()
                        .map_err(|_| format!("--port {value}: expected a port 0..=65535"))?
                }
                "--peer" => {
                    let peer: SocketAddr = value
                        .parse()
                        .map_err(|_| format!("--peer {value}: expected IP:PORT"))?;
                    if !peer.ip().is_loopback() {
                        return Err(format!("--peer {value}: not a loopback address"));
                    }
                    a.peers.push(peer);
                }
                "--ticks" => {
                    a.ticks = value
                        .parse()
                        .map_err(|_| format!("--ticks {value}: expected a whole number"))?
                }
                "--timeout-s" => {
                    let s: f64 = value
                        .parse()
                        .map_err(|_| format!("--timeout-s {value}: expected seconds"))?;
                    a.timeout = Duration::try_from_secs_f64(s)
                        .ok()
                        .filter(|d| !d.is_zero())
                        .ok_or_else(|| {
                            format!("--timeout-s {value}: expected a finite number of seconds > 0")
                        })?;
                }
                _ => return Err(format!("{flag}: unknown argument")),
            }
            k += 2;
        }
        let last = a.num_robots() as u16 - 1;
        if a.port.checked_add(last).is_none() {
            return Err(format!(
                "--port {}: robot {last} would need port {} (above 65535)",
                a.port,
                u32::from(a.port) + u32::from(last)
            ));
        }
        if !a.peers.is_empty() && a.peers.len() != a.num_robots() {
            return Err(format!(
                "--peer given {} times for {} robots (give one per robot, or none)",
                a.peers.len(),
                a.num_robots()
            ));
        }
        Ok(a)
    }

    /// The address robot `i` is served on (loopback, `port + i`; `parse` checked it fits).
    pub fn robot_addr(&self, i: usize) -> SocketAddr {
        SocketAddr::from(([127, 0, 0, 1], self.port.saturating_add(i as u16)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &str) -> Result<ServeArgs, String> {
        let v: Vec<String> = args.split_whitespace().map(String::from).collect();
        ServeArgs::parse(&v)
    }

    #[test]
    fn the_team_payload_and_force_default_to_the_papers_and_refuse_bad_values() {
        let a = parse("--team").unwrap();
        assert_eq!((a.payload_kg, a.force_n), (10.0, 15.0));
        let a = parse("--team --payload-kg 5 --force-n 0").unwrap();
        assert_eq!((a.payload_kg, a.force_n), (5.0, 0.0));
        for bad in [
            "--payload-kg 0",
            "--payload-kg -1",
            "--payload-kg nan",
            "--force-n -2",
            "--force-n inf",
            "--force-n",
        ] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains(bad.split(' ').next().unwrap()), "{bad}: {e}");
        }
    }
}
