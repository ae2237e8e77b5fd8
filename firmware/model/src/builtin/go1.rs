//! Built-in go1 parameters: Unitree's numbers, one record per URDF link/joint.
//!
//! Source: example-robot-data 6.0.0 (pip), robots/go1_description/urdf/go1.urdf, upstream unitreerobotics/unitree_ros, MPL-2.0; copied verbatim to firmware/model/urdf/go1.urdf.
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
        name: "base",
        body: 0,
        chain: &[],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-06,
        inertia: [1e-06, 1e-06, 1e-06, 1e-06, 1e-06, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "trunk",
        body: 0,
        chain: &[o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0223, 0.002, -0.0005], [0.0, 0.0, 0.0]),
        mass: 5.204,
        inertia: [
            0.0168128557,
            -0.0002296769,
            -0.0002945293,
            0.063009565,
            -4.18731e-05,
            0.0716547275,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Box {
                size: [0.3762, 0.0935, 0.114],
            },
        }],
    },
    LinkRecord {
        name: "imu_link",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.01592, -0.06659, -0.00617], [0.0, 0.0, 0.0]),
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
        inertial: o([-0.005657, 0.008752, -0.000102], [0.0, 0.0, 0.0]),
        mass: 0.591,
        inertia: [
            0.000334008405,
            1.0826066e-05,
            1.290732e-06,
            0.000619101213,
            -1.643194e-06,
            0.00040057614,
        ],
        collision: &[Collision {
            origin: o([0.0, -0.08, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "FR_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.11215, -0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [0.000111842, 0.0, 0.0, 5.9647e-05, 0.0, 5.9647e-05],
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
        inertial: o([-0.003342, 0.018054, -0.033451], [0.0, 0.0, 0.0]),
        mass: 0.92,
        inertia: [
            0.004431760472,
            -5.7496807e-05,
            -0.000218457134,
            0.004485671726,
            -0.000572001265,
            0.000740309489,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "FR_thigh_rotor",
        body: 1,
        chain: &[o([0.0, 0.00015, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        inertial: o([0.006197, 0.001408, -0.116695], [0.0, 0.0, 0.0]),
        mass: 0.135862,
        inertia: [
            0.001088793059,
            -2.55679e-07,
            7.117814e-06,
            0.001100428748,
            2.077264e-06,
            2.4787446e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "FR_calf_rotor",
        body: 2,
        chain: &[o([0.0, 0.03235, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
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
        inertial: o([-0.005657, -0.008752, -0.000102], [0.0, 0.0, 0.0]),
        mass: 0.591,
        inertia: [
            0.000334008405,
            -1.0826066e-05,
            1.290732e-06,
            0.000619101213,
            1.643194e-06,
            0.00040057614,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.08, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "FL_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.11215, 0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [0.000111842, 0.0, 0.0, 5.9647e-05, 0.0, 5.9647e-05],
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
        inertial: o([-0.003342, -0.018054, -0.033451], [0.0, 0.0, 0.0]),
        mass: 0.92,
        inertia: [
            0.004431760472,
            5.7496807e-05,
            -0.000218457134,
            0.004485671726,
            0.000572001265,
            0.000740309489,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "FL_thigh_rotor",
        body: 4,
        chain: &[o([0.0, -0.00015, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        inertial: o([0.006197, 0.001408, -0.116695], [0.0, 0.0, 0.0]),
        mass: 0.135862,
        inertia: [
            0.001088793059,
            -2.55679e-07,
            7.117814e-06,
            0.001100428748,
            2.077264e-06,
            2.4787446e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "FL_calf_rotor",
        body: 5,
        chain: &[o([0.0, -0.03235, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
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
        inertial: o([0.005657, 0.008752, -0.000102], [0.0, 0.0, 0.0]),
        mass: 0.591,
        inertia: [
            0.000334008405,
            -1.0826066e-05,
            -1.290732e-06,
            0.000619101213,
            -1.643194e-06,
            0.00040057614,
        ],
        collision: &[Collision {
            origin: o([0.0, -0.08, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "RR_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.11215, -0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [0.000111842, 0.0, 0.0, 5.9647e-05, 0.0, 5.9647e-05],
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
        inertial: o([-0.003342, 0.018054, -0.033451], [0.0, 0.0, 0.0]),
        mass: 0.92,
        inertia: [
            0.004431760472,
            -5.7496807e-05,
            -0.000218457134,
            0.004485671726,
            -0.000572001265,
            0.000740309489,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "RR_thigh_rotor",
        body: 7,
        chain: &[o([0.0, 0.00015, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        inertial: o([0.006197, 0.001408, -0.116695], [0.0, 0.0, 0.0]),
        mass: 0.135862,
        inertia: [
            0.001088793059,
            -2.55679e-07,
            7.117814e-06,
            0.001100428748,
            2.077264e-06,
            2.4787446e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "RR_calf_rotor",
        body: 8,
        chain: &[o([0.0, 0.03235, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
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
        inertial: o([0.005657, -0.008752, -0.000102], [0.0, 0.0, 0.0]),
        mass: 0.591,
        inertia: [
            0.000334008405,
            1.0826066e-05,
            -1.290732e-06,
            0.000619101213,
            1.643194e-06,
            0.00040057614,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.08, 0.0], [1.5707963267948966, 0.0, 0.0]),
            geometry: Geometry::Cylinder {
                radius: 0.046,
                length: 0.04,
            },
        }],
    },
    LinkRecord {
        name: "RL_hip_rotor",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.11215, 0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [0.000111842, 0.0, 0.0, 5.9647e-05, 0.0, 5.9647e-05],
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
        inertial: o([-0.003342, -0.018054, -0.033451], [0.0, 0.0, 0.0]),
        mass: 0.92,
        inertia: [
            0.004431760472,
            5.7496807e-05,
            -0.000218457134,
            0.004485671726,
            0.000572001265,
            0.000740309489,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.0245, 0.034],
            },
        }],
    },
    LinkRecord {
        name: "RL_thigh_rotor",
        body: 10,
        chain: &[o([0.0, -0.00015, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        inertial: o([0.006197, 0.001408, -0.116695], [0.0, 0.0, 0.0]),
        mass: 0.135862,
        inertia: [
            0.001088793059,
            -2.55679e-07,
            7.117814e-06,
            0.001100428748,
            2.077264e-06,
            2.4787446e-05,
        ],
        collision: &[Collision {
            origin: o([0.0, 0.0, -0.1065], [0.0, 1.5707963267948966, 0.0]),
            geometry: Geometry::Box {
                size: [0.213, 0.016, 0.016],
            },
        }],
    },
    LinkRecord {
        name: "RL_calf_rotor",
        body: 11,
        chain: &[o([0.0, -0.03235, 0.0], [0.0, 0.0, 0.0])],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 0.089,
        inertia: [5.9647e-05, 0.0, 0.0, 0.000111842, 0.0, 5.9647e-05],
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
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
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
        name: "camera_face",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.2785, 0.0125, 0.0167], [3.141592653589793, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "camera_chin",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o(
                [0.2522, 0.0125, -0.0436],
                [3.141592653589793, 1.5707963267948966, 0.0],
            ),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "camera_left",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o(
                [-0.066, 0.082, -0.0176],
                [3.141592653589793, 0.2618, 1.5707963267948966],
            ),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "camera_right",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o(
                [-0.041, -0.082, -0.0176],
                [3.141592653589793, 0.2618, -1.5707963267948966],
            ),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "camera_rearDown",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o(
                [-0.0825, 0.0125, -0.04365],
                [3.141592653589793, 1.5707963267948966, 0.0],
            ),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "ultraSound_left",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o(
                [-0.0535, 0.0826, 0.00868],
                [0.0, 0.2618, 1.5707963267948966],
            ),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "ultraSound_right",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o(
                [-0.0535, -0.0826, 0.00868],
                [0.0, 0.2618, -1.5707963267948966],
            ),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
    LinkRecord {
        name: "ultraSound_face",
        body: 0,
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.2747, 0.0, -0.0088], [0.0, 0.0, 0.0]),
        ],
        inertial: o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        mass: 1e-05,
        inertia: [1e-06, 0.0, 0.0, 1e-06, 0.0, 1e-06],
        collision: &[],
    },
];

/// The twelve actuated joints in Unitree order, with the URDF's limits.
static JOINTS: [JointRecord; 12] = [
    JointRecord {
        name: "FR_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.1881, -0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.863,
        upper: 0.863,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "FR_thigh_joint",
        chain: &[o([0.0, -0.08, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -0.686,
        upper: 4.501,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "FR_calf_joint",
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.818,
        upper: -0.888,
        effort: 35.55,
        velocity: 20.06,
    },
    JointRecord {
        name: "FL_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([0.1881, 0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.863,
        upper: 0.863,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "FL_thigh_joint",
        chain: &[o([0.0, 0.08, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -0.686,
        upper: 4.501,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "FL_calf_joint",
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.818,
        upper: -0.888,
        effort: 35.55,
        velocity: 20.06,
    },
    JointRecord {
        name: "RR_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.1881, -0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.863,
        upper: 0.863,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "RR_thigh_joint",
        chain: &[o([0.0, -0.08, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -0.686,
        upper: 4.501,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "RR_calf_joint",
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.818,
        upper: -0.888,
        effort: 35.55,
        velocity: 20.06,
    },
    JointRecord {
        name: "RL_hip_joint",
        chain: &[
            o([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            o([-0.1881, 0.04675, 0.0], [0.0, 0.0, 0.0]),
        ],
        axis: [1.0, 0.0, 0.0],
        lower: -0.863,
        upper: 0.863,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "RL_thigh_joint",
        chain: &[o([0.0, 0.08, 0.0], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -0.686,
        upper: 4.501,
        effort: 23.7,
        velocity: 30.1,
    },
    JointRecord {
        name: "RL_calf_joint",
        chain: &[o([0.0, 0.0, -0.213], [0.0, 0.0, 0.0])],
        axis: [0.0, 1.0, 0.0],
        lower: -2.818,
        upper: -0.888,
        effort: 35.55,
        velocity: 20.06,
    },
];

/// The whole description: links, joints, foot points (the foot link's origin in the calf frame).
pub(crate) static DESCRIPTION: RobotDescription = RobotDescription {
    name: "go1",
    links: LINKS,
    joints: &JOINTS,
    foot_in_calf: [
        [0.0, 0.0, -0.213],
        [0.0, 0.0, -0.213],
        [0.0, 0.0, -0.213],
        [0.0, 0.0, -0.213],
    ],
    foot_radius: 0.02,
};
