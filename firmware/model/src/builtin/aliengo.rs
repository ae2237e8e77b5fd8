//! Built-in aliengo parameters: Unitree's numbers, one record per URDF link/joint.
//!
//! Source: unitreerobotics/unitree_ros, robots/aliengo_description/urdf/aliengo.urdf at commit fc15975b28a8b166302696ebb12081f1df8dfbed (BSD-3-Clause, Unitree Robotics); numbers only, the URDF is not vendored.
//! Written by tools/pinocchio/gen_builtin.py; regenerate rather than edit by hand.
//! Bodies: 0 = base (free flyer), 1 + 3·leg + joint in Unitree order FR, FL, RR, RL.

// The URDF's literals verbatim (e.g. its 1.5707963267948966), not the std constants.
#![allow(clippy::approx_constant)]

use crate::description::{Collision, Geometry, JointRecord, LinkRecord, Origin, RobotDescription};

const fn o(xyz: [f64; 3], rpy: [f64; 3]) -> Origin {
    Origin { xyz, rpy }
}

/// Every link that carries mass or a collision shape, grouped by the moving body it rides on.
static LINKS: &[LinkRecord] = &[
    LinkRecord {
        name: "trunk",
        body: 0,
        chain: &[o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.008811, 0.003839, 0.000273], [0.0, 0.0, 0.0]),
        mass: 11.644,
        inertia: [
            0.051944892,
            0.001703617,
            0.000235941,
            0.24693924,
            0.000119783,
            0.270948307,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Box {
                size: [0.647, 0.15, 0.112],
            },
        }],
    },
    LinkRecord {
        name: "imu_link",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.001,
        inertia: [0.0001, 0.0, 0.0, 1e-06, 0.0, 0.0001],
        collision: &[],
    },
    LinkRecord {
        name: "FR_hip",
        body: 1,
        chain: &[],
        inertial: o([-0.022191, -0.015144, -1.5e-05], [0.0, 0.0, 0.0]),
        mass: 1.993,
        inertia: [
            0.002446735,
            0.00059805,
            1.945e-06,
            0.003925876,
            -1.284e-06,
            0.004148145,
        ],
        collision: &[Collision {
            origin: o([0.0, -0.083, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.0418,
            },
        }],
    },
    LinkRecord {
        name: "FR_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.139985, -0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [0.000138702, 0.0, 0.0, 8.3352e-05, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "FR_thigh",
        body: 2,
        chain: &[],
        inertial: o([-0.005607, 0.003877, -0.048199], [0.0, 0.0, 0.0]),
        mass: 0.639,
        inertia: [
            0.004173855,
            -1.0284e-05,
            -0.000318874,
            0.004343802,
            -0.000109233,
            0.000340136,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0374, 0.043],
            },
        }],
    },
    LinkRecord {
        name: "FR_thigh_rotor",
        body: 1,
        chain: &[o([0.0, -0.0298, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [8.3352e-05, 0.0, 0.0, 0.000138702, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "FR_calf",
        body: 3,
        chain: &[],
        inertial: o([0.002781, 6.3e-05, -0.142518], [0.0, 0.0, 0.0]),
        mass: 0.207,
        inertia: [
            0.002129279,
            3.9e-08,
            5.757e-06,
            0.002141463,
            -5.16e-07,
            3.7583e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0208, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "FR_calf_rotor",
        body: 2,
        chain: &[o([0.0, 0.0997, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.132,
        inertia: [0.000145463, 0.0, 0.0, 0.000133031, 0.0, 0.000145463],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "FR_foot",
        body: 3,
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            1.6853999999999998e-05,
            0.0,
            0.0,
            1.6853999999999998e-05,
            0.0,
            1.6853999999999998e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.0265 },
        }],
    },
    LinkRecord {
        name: "FL_hip",
        body: 4,
        chain: &[],
        inertial: o([-0.022191, 0.015144, -1.5e-05], [0.0, 0.0, 0.0]),
        mass: 1.993,
        inertia: [
            0.002446735,
            -0.00059805,
            1.945e-06,
            0.003925876,
            1.284e-06,
            0.004148145,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.083, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.0418,
            },
        }],
    },
    LinkRecord {
        name: "FL_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.139985, 0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [0.000138702, 0.0, 0.0, 8.3352e-05, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "FL_thigh",
        body: 5,
        chain: &[],
        inertial: o([-0.005607, -0.003877, -0.048199], [0.0, 0.0, 0.0]),
        mass: 0.639,
        inertia: [
            0.004173855,
            1.0284e-05,
            -0.000318874,
            0.004343802,
            0.000109233,
            0.000340136,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0374, 0.043],
            },
        }],
    },
    LinkRecord {
        name: "FL_thigh_rotor",
        body: 4,
        chain: &[o([0.0, 0.0298, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [8.3352e-05, 0.0, 0.0, 0.000138702, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "FL_calf",
        body: 6,
        chain: &[],
        inertial: o([0.002781, 6.3e-05, -0.142518], [0.0, 0.0, 0.0]),
        mass: 0.207,
        inertia: [
            0.002129279,
            3.9e-08,
            5.757e-06,
            0.002141463,
            -5.16e-07,
            3.7583e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0208, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "FL_calf_rotor",
        body: 5,
        chain: &[o([0.0, -0.0997, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.132,
        inertia: [0.000145463, 0.0, 0.0, 0.000133031, 0.0, 0.000145463],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "FL_foot",
        body: 6,
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            1.6853999999999998e-05,
            0.0,
            0.0,
            1.6853999999999998e-05,
            0.0,
            1.6853999999999998e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.0265 },
        }],
    },
    LinkRecord {
        name: "RR_hip",
        body: 7,
        chain: &[],
        inertial: o([0.022191, -0.015144, -1.5e-05], [0.0, 0.0, 0.0]),
        mass: 1.993,
        inertia: [
            0.002446735,
            -0.00059805,
            -1.945e-06,
            0.003925876,
            -1.284e-06,
            0.004148145,
        ],
        collision: &[Collision {
            origin: o([0.0, -0.083, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.0418,
            },
        }],
    },
    LinkRecord {
        name: "RR_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.139985, -0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [0.000138702, 0.0, 0.0, 8.3352e-05, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "RR_thigh",
        body: 8,
        chain: &[],
        inertial: o([-0.005607, 0.003877, -0.048199], [0.0, 0.0, 0.0]),
        mass: 0.639,
        inertia: [
            0.004173855,
            -1.0284e-05,
            -0.000318874,
            0.004343802,
            -0.000109233,
            0.000340136,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0374, 0.043],
            },
        }],
    },
    LinkRecord {
        name: "RR_thigh_rotor",
        body: 7,
        chain: &[o([0.0, -0.0298, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [8.3352e-05, 0.0, 0.0, 0.000138702, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "RR_calf",
        body: 9,
        chain: &[],
        inertial: o([0.002781, 6.3e-05, -0.142518], [0.0, 0.0, 0.0]),
        mass: 0.207,
        inertia: [
            0.002129279,
            3.9e-08,
            5.757e-06,
            0.002141463,
            -5.16e-07,
            3.7583e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0208, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "RR_calf_rotor",
        body: 8,
        chain: &[o([0.0, 0.0997, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.132,
        inertia: [0.000145463, 0.0, 0.0, 0.000133031, 0.0, 0.000145463],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "RR_foot",
        body: 9,
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            1.6853999999999998e-05,
            0.0,
            0.0,
            1.6853999999999998e-05,
            0.0,
            1.6853999999999998e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.0265 },
        }],
    },
    LinkRecord {
        name: "RL_hip",
        body: 10,
        chain: &[],
        inertial: o([0.022191, 0.015144, -1.5e-05], [0.0, 0.0, 0.0]),
        mass: 1.993,
        inertia: [
            0.002446735,
            0.00059805,
            -1.945e-06,
            0.003925876,
            1.284e-06,
            0.004148145,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.083, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.0418,
            },
        }],
    },
    LinkRecord {
        name: "RL_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.139985, 0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [0.000138702, 0.0, 0.0, 8.3352e-05, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "RL_thigh",
        body: 11,
        chain: &[],
        inertial: o([-0.005607, -0.003877, -0.048199], [0.0, 0.0, 0.0]),
        mass: 0.639,
        inertia: [
            0.004173855,
            1.0284e-05,
            -0.000318874,
            0.004343802,
            0.000109233,
            0.000340136,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0374, 0.043],
            },
        }],
    },
    LinkRecord {
        name: "RL_thigh_rotor",
        body: 10,
        chain: &[o([0.0, 0.0298, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.146,
        inertia: [8.3352e-05, 0.0, 0.0, 0.000138702, 0.0, 8.3352e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "RL_calf",
        body: 12,
        chain: &[],
        inertial: o([0.002781, 6.3e-05, -0.142518], [0.0, 0.0, 0.0]),
        mass: 0.207,
        inertia: [
            0.002129279,
            3.9e-08,
            5.757e-06,
            0.002141463,
            -5.16e-07,
            3.7583e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.125], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.25, 0.0208, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "RL_calf_rotor",
        body: 11,
        chain: &[o([0.0, -0.0997, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.132,
        inertia: [0.000145463, 0.0, 0.0, 0.000133031, 0.0, 0.000145463],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.035,
                length: 0.02,
            },
        }],
    },
    LinkRecord {
        name: "RL_foot",
        body: 12,
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            1.6853999999999998e-05,
            0.0,
            0.0,
            1.6853999999999998e-05,
            0.0,
            1.6853999999999998e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.0265 },
        }],
    },
];

/// The twelve actuated joints in Unitree order, with the URDF's limits.
static JOINTS: [JointRecord; 12] = [
    JointRecord {
        name: "FR_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.2407, -0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -1.2217304763960306,
        upper: 1.2217304763960306,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "FR_thigh_joint",
        chain: &[o([0.0, -0.0868, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "FR_calf_joint",
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.775073510670984,
        upper: -0.6457718232379019,
        effort: 44.4,
        velocity: 15.89,
    },
    JointRecord {
        name: "FL_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.2407, 0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -1.2217304763960306,
        upper: 1.2217304763960306,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "FL_thigh_joint",
        chain: &[o([0.0, 0.0868, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "FL_calf_joint",
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.775073510670984,
        upper: -0.6457718232379019,
        effort: 44.4,
        velocity: 15.89,
    },
    JointRecord {
        name: "RR_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.2407, -0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -1.2217304763960306,
        upper: 1.2217304763960306,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "RR_thigh_joint",
        chain: &[o([0.0, -0.0868, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "RR_calf_joint",
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.775073510670984,
        upper: -0.6457718232379019,
        effort: 44.4,
        velocity: 15.89,
    },
    JointRecord {
        name: "RL_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.2407, 0.051, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -1.2217304763960306,
        upper: 1.2217304763960306,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "RL_thigh_joint",
        chain: &[o([0.0, 0.0868, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        effort: 35.278,
        velocity: 20.0,
    },
    JointRecord {
        name: "RL_calf_joint",
        chain: &[o([0.0, 0.0, -0.25], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.775073510670984,
        upper: -0.6457718232379019,
        effort: 44.4,
        velocity: 15.89,
    },
];

/// The whole description: links, joints, foot points (the foot link's origin in the calf frame).
pub(crate) static DESCRIPTION: RobotDescription = RobotDescription {
    name: "aliengo",
    links: LINKS,
    joints: &JOINTS,
    foot_in_calf: [
        [0.0, 0.0, -0.25],
        [0.0, 0.0, -0.25],
        [0.0, 0.0, -0.25],
        [0.0, 0.0, -0.25],
    ],
    foot_radius: 0.0265,
};
