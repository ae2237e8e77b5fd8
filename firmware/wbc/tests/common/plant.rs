//! A simple rigid-body plant for closed-loop tests: the true robot (quad_model dynamics) with
//! stance feet pinned to the ground by a bilateral constraint, integrated at the loop rate.
//!
//! Constrained forward dynamics: [M Jcᵀ; Jc 0] [a; −λ] = [Bᵀτ + τ_ext − C; −J̇c v − Baumgarte],
//! then semi-implicit Euler on the Lie group (v += a dt; q = q ⊕ v dt). Motor torques follow the
//! hybrid command law τ_m = τ + kp(q_d − q) + kd(q̇_d − q̇), saturated at the model's limits.

use hal::RobotCommand;
use nalgebra::{SMatrix, SVector, Vector3};
use quad_model::{
    ConfigVector, Data, Model, TangentVector, compute_foot_bias_accelerations,
    compute_foot_jacobians, crba, integrate, nonlinear_effects,
};

/// Size of the KKT system: 18 accelerations + 12 contact rows (unused rows are identity).
const NK: usize = 30;

/// The plant.
pub struct Plant {
    /// The true model (robot + true payload).
    pub model: Model,
    data: Data,
    /// State.
    pub q: ConfigVector,
    /// State.
    pub v: TangentVector,
    /// Pinned foot positions (world) of stance legs; `None` for swing legs.
    pub anchors: [Option<Vector3<f64>>; 4],
}

impl Plant {
    /// Standing at `q0` with all four feet pinned where they are.
    pub fn new(model: Model, q0: ConfigVector) -> Self {
        let mut data = Data::new(&model);
        compute_foot_jacobians(&model, &mut data, &q0);
        let anchors = core::array::from_fn(|i| Some(data.foot_position[i]));
        Self {
            model,
            data,
            q: q0,
            v: TangentVector::zeros(),
            anchors,
        }
    }

    /// Foot positions at the current state.
    pub fn foot_positions(&mut self) -> [Vector3<f64>; 4] {
        compute_foot_jacobians(&self.model, &mut self.data, &self.q);
        self.data.foot_position
    }

    /// Releases or pins leg `i` (pinning at its current position).
    pub fn set_contact(&mut self, leg: usize, stance: bool) {
        if stance {
            let p = self.foot_positions()[leg];
            self.anchors[leg] = Some(p);
        } else {
            self.anchors[leg] = None;
        }
    }

    /// Motor torques of the hybrid command law at the current state.
    pub fn motor_torques(&self, command: &RobotCommand) -> [f64; 12] {
        let lim = self.model.limits();
        core::array::from_fn(|j| {
            let m = &command.motors[j];
            let t = m.tau as f64
                + m.kp as f64 * (m.q as f64 - self.q[7 + j])
                + m.kd as f64 * (m.dq as f64 - self.v[6 + j]);
            t.clamp(-lim.tau_max[j], lim.tau_max[j])
        })
    }

    /// One step of `dt` with the command and an external force (world, N) on the base origin.
    pub fn step(&mut self, command: &RobotCommand, f_ext_world: Vector3<f64>, dt: f64) {
        let tau = self.motor_torques(command);
        let (q, v) = (self.q, self.v);
        compute_foot_jacobians(&self.model, &mut self.data, &q);
        compute_foot_bias_accelerations(&self.model, &mut self.data, &q, &v);
        let m = *crba(&self.model, &mut self.data, &q);
        let nle = *nonlinear_effects(&self.model, &mut self.data, &q, &v);
        let mut kkt = SMatrix::<f64, NK, NK>::zeros();
        let mut rhs = SVector::<f64, NK>::zeros();
        kkt.fixed_view_mut::<18, 18>(0, 0).copy_from(&m);
        let r_wb = quad_model::spatial::quaternion_to_matrix(q[3], q[4], q[5], q[6]);
        let f_local = r_wb.transpose() * f_ext_world;
        for k in 0..18 {
            rhs[k] = -nle[k]
                + if k >= 6 { tau[k - 6] } else { 0.0 }
                + if k < 3 { f_local[k] } else { 0.0 };
        }
        let (omega, zeta) = (40.0, 1.0);
        for i in 0..4 {
            let rows = 18 + 3 * i;
            match self.anchors[i] {
                Some(anchor) => {
                    let j = &self.data.foot_jacobian[i];
                    for a in 0..3 {
                        for k in 0..18 {
                            kkt[(rows + a, k)] = j[(a, k)];
                            kkt[(k, rows + a)] = j[(a, k)];
                        }
                    }
                    let vel = j * v;
                    let pos_err = self.data.foot_position[i] - anchor;
                    let target = -self.data.foot_bias_acceleration[i]
                        - vel * (2.0 * zeta * omega)
                        - pos_err * (omega * omega);
                    for a in 0..3 {
                        rhs[rows + a] = target[a];
                    }
                }
                None => {
                    for a in 0..3 {
                        kkt[(rows + a, rows + a)] = 1.0;
                    }
                }
            }
        }
        let sol = kkt.lu().solve(&rhs).expect("plant KKT singular");
        let acc: TangentVector = sol.fixed_rows::<18>(0).into_owned();
        self.v += acc * dt;
        self.q = integrate(&self.q, &(self.v * dt));
    }
}
