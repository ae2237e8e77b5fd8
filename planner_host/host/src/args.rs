#![doc = concat!(
    "The command line of the `planner_host` binary, parsed and validated before anything ",
    "starts. `planner_host --help` prints [`USAGE`] and [`HELP`]:\n\n```text\n",
    include_str!("help.txt"),
    "```"
)]

use quad_model::RobotKind;

/// What each flag does and its default (`--help`; also this module's docs).
pub const HELP: &str = include_str!("help.txt");

/// Usage line.
pub const USAGE: &str = "usage: planner_host [--robot go1|a1|aliengo] [--robots N] [--first-robot K] [--duration-s S] \
[--rate-hz HZ] [--gait-period-s S] [--duty D] \
[--team [--goal X,Y,YAW] [--global-rate-hz HZ] [--payload-kg KG] [--rod-length-m L] [--rod-kg KG] \
[--mount-height-m H]]";

/// What a team of two joined by the rod adds (`--team`).
#[derive(Clone, Debug, PartialEq)]
pub struct TeamArgs {
    /// Where the rod midpoint goes: world x, y (m) and the payload's yaw (rad); `None`: where
    /// the team is first seen (it trots in place).
    pub goal: Option<[f64; 3]>,
    /// Global MPC rate, Hz (default 100).
    pub global_rate_hz: f64,
    /// Payload mass the planners assume, kg (default 5).
    pub payload_kg: f64,
    /// Rod length between its ends, m (default 1).
    pub rod_length_m: f64,
    /// Rod mass, kg (default 1).
    pub rod_kg: f64,
    /// Height of each rod end above its robot's base, m (default 0.057).
    pub mount_height_m: f64,
}

impl Default for TeamArgs {
    fn default() -> Self {
        TeamArgs {
            goal: None,
            global_rate_hz: 100.0,
            payload_kg: 5.0,
            rod_length_m: 1.0,
            rod_kg: 1.0,
            mount_height_m: 0.057,
        }
    }
}

impl TeamArgs {
    /// The mass each robot carries at its rod end, kg: half of the payload and of the rod.
    pub fn carried_kg(&self) -> f64 {
        0.5 * (self.payload_kg + self.rod_kg)
    }
}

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
    /// A team of two joined by the rod (`--team`), or robots alone.
    pub team: Option<TeamArgs>,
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
            team: None,
        };
        let mut team_flags = Vec::new();
        let mut robots_given = false;
        let mut k = 0;
        while k < args.len() {
            let flag = args[k].as_str();
            if flag == "--team" {
                a.team.get_or_insert_with(TeamArgs::default);
                k += 1;
                continue;
            }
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
                    robots_given = true;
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
                "--goal" | "--global-rate-hz" | "--payload-kg" | "--rod-length-m" | "--rod-kg"
                | "--mount-height-m" => team_flags.push((flag, v.as_str())),
                _ => return Err(format!("unknown flag {flag}")),
            }
            k += 2;
        }
        match &mut a.team {
            Some(team) => {
                if robots_given && a.robots != 2 {
                    return Err(format!("--team --robots {}: a team is 2 robots", a.robots));
                }
                a.robots = 2;
                for (flag, v) in team_flags {
                    team.set(flag, v)?;
                }
            }
            None => {
                if let Some((flag, _)) = team_flags.first() {
                    return Err(format!("{flag}: only with --team"));
                }
            }
        }
        Ok(a)
    }
}

impl TeamArgs {
    fn set(&mut self, flag: &str, v: &str) -> Result<(), String> {
        let positive = |v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| format!("{flag} {v}: expected a positive number"))
        };
        match flag {
            "--goal" => {
                let xs: Vec<f64> = v
                    .split(',')
                    .map(|x| x.parse::<f64>().ok().filter(|x| x.is_finite()))
                    .collect::<Option<_>>()
                    .ok_or_else(|| format!("--goal {v}: expected X,Y,YAW"))?;
                let goal: [f64; 3] = xs
                    .try_into()
                    .map_err(|_| format!("--goal {v}: expected X,Y,YAW"))?;
                self.goal = Some(goal);
            }
            "--global-rate-hz" => {
                self.global_rate_hz = positive(v)?;
                if self.global_rate_hz > 1000.0 {
                    return Err(format!("--global-rate-hz {v}: at most 1000"));
                }
            }
            "--payload-kg" => self.payload_kg = positive(v)?,
            "--rod-length-m" => self.rod_length_m = positive(v)?,
            "--rod-kg" => self.rod_kg = positive(v)?,
            _ => {
                self.mount_height_m = v
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && x.abs() < 1.0)
                    .ok_or_else(|| format!("{flag} {v}: expected a height in m"))?
            }
        }
        Ok(())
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
        let t = HostArgs::parse(&v(
            "--team --first-robot 4 --goal 1,-0.5,0.3 --payload-kg 3",
        ))
        .unwrap();
        assert_eq!((t.robots, t.first_robot), (2, 4));
        let team = t.team.unwrap();
        assert_eq!(team.goal, Some([1.0, -0.5, 0.3]));
        assert_eq!((team.payload_kg, team.global_rate_hz), (3.0, 100.0));
        assert_eq!(team.carried_kg(), 2.0);
        assert_eq!(HostArgs::parse(&v("--robots 2")).unwrap().team, None);
        // Every flag of the usage line is explained in the help.
        for flag in USAGE.split(['[', ']', ' ']).filter(|w| w.starts_with("--")) {
            assert!(
                HELP.contains(&format!("  {flag} ")),
                "{flag} not in the help"
            );
        }
        for bad in [
            "--goal 1,2,3",
            "--team --goal 1,2",
            "--team --goal 1,x,0",
            "--team --robots 3",
            "--team --payload-kg 0",
            "--team --global-rate-hz 5000",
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
