//! The command line of the `planner_host` binary, parsed and validated before anything starts.

use quad_model::RobotKind;

/// Usage line.
pub const USAGE: &str = "usage: planner_host [--robot go1|a1|aliengo] [--robots N] [--first-robot K] [--duration-s S] \
[--rate-hz HZ] [--gait-period-s S] [--duty D]";

/// What the planner host runs.
#[derive(Clone, Debug, PartialEq)]
pub struct HostArgs {
    /// Robot kind of every robot.
    pub kind: RobotKind,
    /// Robots `first_robot .. first_robot + robots`, one local MPC thread each.
    pub robots: u32,
    /// Index of the first robot planned (default 0).
    pub first_robot: u32,
    /// Stop after this long, s (default: until killed).
    pub duration_s: Option<f64>,
    /// Local MPC rate, Hz (default 200).
    pub rate_hz: f64,
    /// Gait period, s (default 0.5; the firmware's `[gait]` must match).
    pub gait_period_s: f64,
    /// Duty factor (default 0.6, trot).
    pub duty: f64,
}

impl HostArgs {
    /// Parses the arguments after the program name.
    pub fn parse(args: &[String]) -> Result<Self, String> {
        let mut a = HostArgs {
            kind: RobotKind::Go1,
            robots: 1,
            first_robot: 0,
            duration_s: None,
            rate_hz: 200.0,
            gait_period_s: 0.5,
            duty: 0.6,
        };
        let mut k = 0;
        while k < args.len() {
            let flag = args[k].as_str();
            let v = args
                .get(k + 1)
                .ok_or_else(|| format!("{flag}: missing value"))?;
            let num = |v: &str| -> Result<f64, String> {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .ok_or_else(|| format!("{flag} {v}: expected a positive number"))
            };
            match flag {
                "--robot" => {
                    a.kind = RobotKind::from_name(v)
                        .ok_or_else(|| format!("--robot {v}: expected go1, a1 or aliengo"))?
                }
                "--robots" => {
                    a.robots = v
                        .parse()
                        .ok()
                        .filter(|n| (1..=4).contains(n))
                        .ok_or_else(|| format!("--robots {v}: expected 1..=4"))?
                }
                "--first-robot" => {
                    a.first_robot = v
                        .parse()
                        .map_err(|_| format!("--first-robot {v}: expected an index"))?
                }
                "--duration-s" => a.duration_s = Some(num(v)?),
                "--rate-hz" => {
                    a.rate_hz = num(v)?;
                    if a.rate_hz > 1000.0 {
                        return Err(format!("--rate-hz {v}: at most 1000"));
                    }
                }
                "--gait-period-s" => a.gait_period_s = num(v)?,
                "--duty" => {
                    a.duty = num(v)?;
                    if a.duty > 1.0 {
                        return Err(format!("--duty {v}: at most 1"));
                    }
                }
                _ => return Err(format!("unknown flag {flag}")),
            }
            k += 2;
        }
        Ok(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planner_host_args_parse_and_refuse_bad_values() {
        let v = |s: &str| s.split_whitespace().map(String::from).collect::<Vec<_>>();
        let a = HostArgs::parse(&v("--robot a1 --robots 2 --duration-s 3")).unwrap();
        assert_eq!(
            (a.kind, a.robots, a.duration_s),
            (RobotKind::A1, 2, Some(3.0))
        );
        for bad in [
            "--robots 0",
            "--robot x",
            "--rate-hz -1",
            "--duty 2",
            "--x 1",
            "--robots",
        ] {
            assert!(HostArgs::parse(&v(bad)).is_err(), "{bad}");
        }
    }
}
