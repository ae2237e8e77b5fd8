//! What the MPC takes from the robot model: leg kinematics in the base frame and the lumped
//! rigid-body parameters (total mass, CoM, composite inertia at the nominal posture).
//!
//! The model is evaluated with the base at the origin and level, so the foot positions and the
//! joint columns of the foot Jacobians come out in the base frame; the MPC applies the base pose
//! itself. That keeps one forward-kinematics pass per shooting node per update.

use nalgebra::{Matrix3, SVector, UnitQuaternion, Vector3};
use quad_model::{ConfigVector, Data, Model};

use crate::dynamics::{LegKinematics, RigidBodyParams};

/// The robot model with its work buffers.
#[derive(Clone, Debug)]
pub struct RobotKinematics {
    model: Model,
    data: Data,
    q: ConfigVector,
}

impl RobotKinematics {
    /// Wraps `model` (its buffers are sized once here).
    pub fn new(model: &Model) -> Self {
        let data = Data::new(model);
        let mut q = ConfigVector::zeros();
        q[6] = 1.0; // identity quaternion (x, y, z, w)
        Self {
            model: model.clone(),
            data,
            q,
        }
    }

    /// The wrapped model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    fn set_joints(&mut self, q_j: &SVector<f64, 12>) {
        let identity = UnitQuaternion::<f64>::identity();
        self.q.fixed_rows_mut::<3>(0).fill(0.0);
        self.q[3] = identity.i;
        self.q[4] = identity.j;
        self.q[5] = identity.k;
        self.q[6] = identity.w;
        self.q.fixed_rows_mut::<12>(7).copy_from(q_j);
    }

    /// Feet (contact points, base frame) and leg Jacobians at joint angles `q_j`.
    ///
    /// The model's foot point is the foot sphere's centre; the MPC works with the contact point
    /// [`Model::foot_radius`] below it (along the base z axis, i.e. the world's while the base is
    /// level), because the footholds and swing paths it must meet lie on the terrain surface. The
    /// offset is constant in the base frame, so the Jacobian is the centre's.
    pub fn legs(&mut self, q_j: &SVector<f64, 12>, damping: f64) -> LegKinematics {
        self.set_joints(q_j);
        quad_model::forward_kinematics(&self.model, &mut self.data, &self.q);
        quad_model::compute_foot_jacobians(&self.model, &mut self.data, &self.q);
        let radius = self.model.foot_radius();
        let h = core::array::from_fn(|i| {
            quad_model::contact_point_from_foot_centre(&self.data.foot_position[i], radius)
        });
        let jac = core::array::from_fn(|i| {
            self.data.foot_jacobian[i]
                .fixed_view::<3, 3>(0, 6 + 3 * i)
                .into_owned()
        });
        LegKinematics::new(h, jac, damping)
    }

    /// Total mass, CoM (base frame) and composite inertia about the CoM at joint angles `q_j`,
    /// from the joint-space inertia matrix (its base block is the composite rigid body).
    pub fn rigid_body_params(&mut self, q_j: &SVector<f64, 12>) -> Option<RigidBodyParams> {
        self.set_joints(q_j);
        let q = self.q;
        let m = self.model.total_mass();
        let com = quad_model::center_of_mass(&self.model, &mut self.data, &q);
        let mass_matrix = quad_model::crba(&self.model, &mut self.data, &q);
        let i_origin: Matrix3<f64> = mass_matrix.fixed_view::<3, 3>(3, 3).into_owned();
        // Parallel-axis theorem back to the CoM.
        let i_com =
            i_origin - m * (Matrix3::identity() * com.norm_squared() - com * com.transpose());
        RigidBodyParams::new(m, Vector3::new(com[0], com[1], com[2]), i_com)
    }
}
