//! The robots the project knows, by kind: one name for each everywhere (configuration files,
//! scenario files, the simulator, the planners).

use crate::Model;

/// A built-in Unitree robot. Its lower-case name (`a1`, `go1`, `aliengo`) is how files and
/// flags spell it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum RobotKind {
    /// Unitree A1.
    A1,
    /// Unitree Go1.
    Go1,
    /// Unitree Aliengo.
    Aliengo,
}

impl RobotKind {
    /// Every kind.
    pub const ALL: [RobotKind; 3] = [RobotKind::A1, RobotKind::Go1, RobotKind::Aliengo];

    /// Lower-case name, as files and flags spell it.
    pub fn name(self) -> &'static str {
        match self {
            RobotKind::A1 => "a1",
            RobotKind::Go1 => "go1",
            RobotKind::Aliengo => "aliengo",
        }
    }

    /// The kind named `name` (exactly as [`RobotKind::name`] spells it), `None` for any other.
    pub fn from_name(name: &str) -> Option<RobotKind> {
        RobotKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The built-in model of this robot (what a controller or planner believes it drives).
    pub fn model(self) -> Model {
        match self {
            RobotKind::A1 => Model::a1(),
            RobotKind::Go1 => Model::go1(),
            RobotKind::Aliengo => Model::aliengo(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_the_built_in_descriptions() {
        for kind in RobotKind::ALL {
            assert_eq!(RobotKind::from_name(kind.name()), Some(kind));
            assert!(Model::built_in_description(kind.name()).is_some());
        }
        assert_eq!(RobotKind::from_name("Go1"), None);
        assert_eq!(RobotKind::from_name(""), None);
    }
}
