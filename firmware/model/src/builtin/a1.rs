//! Built-in a1 parameters: Unitree's numbers, one record per URDF link/joint.
//!
//! Source: example-robot-data 6.0.0 (pip), robots/a1_description/urdf/a1.urdf, upstream unitreerobotics/unitree_ros, MPL-2.0; copied verbatim to firmware/model/urdf/a1.urdf.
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
        inertial: o([0.0, 0.0041, -0.0005], [0.0, 0.0, 0.0]),
        mass: 6.0,
        inertia: [
            0.0158533, -3.66e-05, -6.11e-05, 0.0377999, -2.75e-05, 0.0456542,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Box {
                size: [0.267, 0.194, 0.114],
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
        inertia: [0.0001, 0.0, 0.0, 0.0001, 0.0, 0.0001],
        collision: &[],
    },
    LinkRecord {
        name: "FR_hip",
        body: 1,
        chain: &[],
        inertial: o([-0.003311, -0.000635, 3.1e-05], [0.0, 0.0, 0.0]),
        mass: 0.696,
        inertia: [
            0.000469246,
            9.409e-06,
            -3.42e-07,
            0.00080749,
            4.66e-07,
            0.000552929,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "FR_thigh_shoulder",
        body: 1,
        chain: &[o([0.0, -0.081, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.0,
        inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.041,
                length: 0.032,
            },
        }],
    },
    LinkRecord {
        name: "FR_thigh",
        body: 2,
        chain: &[],
        inertial: o([-0.003237, 0.022327, -0.027326], [0.0, 0.0, 0.0]),
        mass: 1.013,
        inertia: [
            0.005529065,
            -4.825e-06,
            0.000343869,
            0.005139339,
            -2.2448e-05,
            0.001367788,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "FR_calf",
        body: 3,
        chain: &[],
        inertial: o([0.006435, 0.0, -0.107388], [0.0, 0.0, 0.0]),
        mass: 0.166,
        inertia: [0.002997972, 0.0, -0.000141163, 0.003014022, 0.0, 3.2426e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "FR_foot",
        body: 3,
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            9.600000000000001e-06,
            0.0,
            0.0,
            9.600000000000001e-06,
            0.0,
            9.600000000000001e-06,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.02 },
        }],
    },
    LinkRecord {
        name: "FL_hip",
        body: 4,
        chain: &[],
        inertial: o([-0.003311, 0.000635, 3.1e-05], [0.0, 0.0, 0.0]),
        mass: 0.696,
        inertia: [
            0.000469246,
            -9.409e-06,
            -3.42e-07,
            0.00080749,
            -4.66e-07,
            0.000552929,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "FL_thigh_shoulder",
        body: 4,
        chain: &[o([0.0, 0.081, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.0,
        inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.041,
                length: 0.032,
            },
        }],
    },
    LinkRecord {
        name: "FL_thigh",
        body: 5,
        chain: &[],
        inertial: o([-0.003237, -0.022327, -0.027326], [0.0, 0.0, 0.0]),
        mass: 1.013,
        inertia: [
            0.005529065,
            4.825e-06,
            0.000343869,
            0.005139339,
            2.2448e-05,
            0.001367788,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "FL_calf",
        body: 6,
        chain: &[],
        inertial: o([0.006435, 0.0, -0.107388], [0.0, 0.0, 0.0]),
        mass: 0.166,
        inertia: [0.002997972, 0.0, -0.000141163, 0.003014022, 0.0, 3.2426e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "FL_foot",
        body: 6,
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            9.600000000000001e-06,
            0.0,
            0.0,
            9.600000000000001e-06,
            0.0,
            9.600000000000001e-06,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.02 },
        }],
    },
    LinkRecord {
        name: "RR_hip",
        body: 7,
        chain: &[],
        inertial: o([0.003311, -0.000635, 3.1e-05], [0.0, 0.0, 0.0]),
        mass: 0.696,
        inertia: [
            0.000469246,
            -9.409e-06,
            3.42e-07,
            0.00080749,
            4.66e-07,
            0.000552929,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "RR_thigh_shoulder",
        body: 7,
        chain: &[o([0.0, -0.081, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.0,
        inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.041,
                length: 0.032,
            },
        }],
    },
    LinkRecord {
        name: "RR_thigh",
        body: 8,
        chain: &[],
        inertial: o([-0.003237, 0.022327, -0.027326], [0.0, 0.0, 0.0]),
        mass: 1.013,
        inertia: [
            0.005529065,
            -4.825e-06,
            0.000343869,
            0.005139339,
            -2.2448e-05,
            0.001367788,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "RR_calf",
        body: 9,
        chain: &[],
        inertial: o([0.006435, 0.0, -0.107388], [0.0, 0.0, 0.0]),
        mass: 0.166,
        inertia: [0.002997972, 0.0, -0.000141163, 0.003014022, 0.0, 3.2426e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "RR_foot",
        body: 9,
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            9.600000000000001e-06,
            0.0,
            0.0,
            9.600000000000001e-06,
            0.0,
            9.600000000000001e-06,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.02 },
        }],
    },
    LinkRecord {
        name: "RL_hip",
        body: 10,
        chain: &[],
        inertial: o([0.003311, 0.000635, 3.1e-05], [0.0, 0.0, 0.0]),
        mass: 0.696,
        inertia: [
            0.000469246,
            9.409e-06,
            3.42e-07,
            0.00080749,
            -4.66e-07,
            0.000552929,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "RL_thigh_shoulder",
        body: 10,
        chain: &[o([0.0, 0.081, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.0,
        inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.041,
                length: 0.032,
            },
        }],
    },
    LinkRecord {
        name: "RL_thigh",
        body: 11,
        chain: &[],
        inertial: o([-0.003237, -0.022327, -0.027326], [0.0, 0.0, 0.0]),
        mass: 1.013,
        inertia: [
            0.005529065,
            4.825e-06,
            0.000343869,
            0.005139339,
            2.2448e-05,
            0.001367788,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "RL_calf",
        body: 12,
        chain: &[],
        inertial: o([0.006435, 0.0, -0.107388], [0.0, 0.0, 0.0]),
        mass: 0.166,
        inertia: [0.002997972, 0.0, -0.000141163, 0.003014022, 0.0, 3.2426e-05],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.2, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "RL_foot",
        body: 12,
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.06,
        inertia: [
            9.600000000000001e-06,
            0.0,
            0.0,
            9.600000000000001e-06,
            0.0,
            9.600000000000001e-06,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Sphere { radius: 0.02 },
        }],
    },
];

/// The twelve actuated joints in Unitree order, with the URDF's limits.
static JOINTS: [JointRecord; 12] = [
    JointRecord {
        name: "FR_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.1805, -0.047, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.8028514559173915,
        upper: 0.8028514559173915,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "FR_thigh_joint",
        chain: &[o([0.0, -0.0838, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -1.0471975511965976,
        upper: 4.1887902047863905,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "FR_calf_joint",
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.6965336943312392,
        upper: -0.9162978572970231,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "FL_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.1805, 0.047, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.8028514559173915,
        upper: 0.8028514559173915,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "FL_thigh_joint",
        chain: &[o([0.0, 0.0838, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -1.0471975511965976,
        upper: 4.1887902047863905,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "FL_calf_joint",
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.6965336943312392,
        upper: -0.9162978572970231,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "RR_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.1805, -0.047, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.8028514559173915,
        upper: 0.8028514559173915,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "RR_thigh_joint",
        chain: &[o([0.0, -0.0838, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -1.0471975511965976,
        upper: 4.1887902047863905,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "RR_calf_joint",
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.6965336943312392,
        upper: -0.9162978572970231,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "RL_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.1805, 0.047, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.8028514559173915,
        upper: 0.8028514559173915,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "RL_thigh_joint",
        chain: &[o([0.0, 0.0838, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -1.0471975511965976,
        upper: 4.1887902047863905,
        effort: 33.5,
        velocity: 21.0,
    },
    JointRecord {
        name: "RL_calf_joint",
        chain: &[o([0.0, 0.0, -0.2], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.6965336943312392,
        upper: -0.9162978572970231,
        effort: 33.5,
        velocity: 21.0,
    },
];

/// The whole description: links, joints, foot points (the foot link's origin in the calf frame).
pub(crate) static DESCRIPTION: RobotDescription = RobotDescription {
    name: "a1",
    links: LINKS,
    joints: &JOINTS,
    foot_in_calf: [
        [0.0, 0.0, -0.2],
        [0.0, 0.0, -0.2],
        [0.0, 0.0, -0.2],
        [0.0, 0.0, -0.2],
    ],
    foot_radius: 0.02,
};
