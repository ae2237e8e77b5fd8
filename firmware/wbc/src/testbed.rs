//! A simple rigid-body plant and a stand scenario, for tests, benchmarks and examples of the
//! controller (not used by the real-time loop; no_std like the rest of the crate so that it
//! needs nothing the firmware lacks). Built only with the `testbed` feature: the crate's own
//! tests get it through a dev-dependency on the crate itself, `tools`' `bench_wbc` enables it.
//!
//! [`Plant`] is the true robot (quad_model dynamics) with stance feet pinned to the ground by a
//! bilateral constraint: [M Jcᵀ; Jc 0] [a; −λ] = [Bᵀτ + τ_ext − C; −J̇c v − Baumgarte], integrated
//! by semi-implicit Euler on the Lie group (v += a dt; q = q ⊕ v dt). Motor torques follow the
//! hybrid command law τ_m = τ + kp(q_d − q) + kd(q̇_d − q̇), saturated at the model's limits.
//!
//! [`Scenario`] is the paper's payload case on one robot: a Go1 standing with a payload heavier
//! than the controller assumes (10 kg true, 7 kg assumed), with an optional random horizontal
//! push and an optional swing of the front-right leg, run at 800 Hz.
// Index loops follow the row/column notation of the matrices.
#![allow(clippy::needless_range_loop)]

use hal::RobotCommand;
use nalgebra::{SMatrix, SVector, Vector3};
use quad_model::{
    ConfigVector, Data, Model, TangentVector, compute_foot_bias_accelerations,
    compute_foot_jacobians, crba, integrate, nonlinear_effects,
};

use crate::{MraWbc, WbcOutput, WbcReference, WbcSettings};

/// A deterministic random source (SplitMix64), so scenarios replay exactly from a seed.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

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
    /// False (state unchanged) if the constrained dynamics are singular.
    pub fn step(&mut self, command: &RobotCommand, f_ext_world: Vector3<f64>, dt: f64) -> bool {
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
        let Some(sol) = kkt.lu().solve(&rhs) else {
            return false;
        };
        let acc: TangentVector = sol.fixed_rows::<18>(0).into_owned();
        if acc.iter().any(|a| !a.is_finite()) {
            return false;
        }
        self.v += acc * dt;
        self.q = integrate(&self.q, &(self.v * dt));
        true
    }
}

/// Loop rate of the firmware.
pub const DT: f64 = 1.0 / 800.0;
/// Base height of the stand (m).
pub const HEIGHT: f64 = 0.30;

/// (nominal model with 7 kg, true model with 10 kg), payload 5 cm above the base origin.
pub fn payload_models() -> (Model, Model) {
    let at = Vector3::new(0.0, 0.0, 0.05);
    let mut nominal = Model::go1();
    nominal.add_base_point_mass(7.0, at);
    let mut truth = Model::go1();
    truth.add_base_point_mass(10.0, at);
    (nominal, truth)
}

/// One closed-loop run.
pub struct Scenario {
    /// The plant (true model).
    pub plant: Plant,
    /// The controller (nominal model).
    pub wbc: MraWbc,
    /// The plan it tracks.
    pub reference: WbcReference,
    rng: SplitMix64,
    /// Amplitude of the random horizontal base force (N), redrawn every 0.2 s.
    pub disturbance_n: f64,
    force: Vector3<f64>,
    /// Ticks run.
    pub ticks: usize,
    /// Lift leg 0 (FR) between these times (s) if set, tracking a small swing arc.
    pub swing_window: Option<(f64, f64)>,
}

impl Scenario {
    /// A stand at [`HEIGHT`] with adaptation on or off.
    ///
    /// # Panics
    /// If `settings` are rejected by [`MraWbc::new`] (a test set-up error).
    pub fn new(adaptation: bool, settings: WbcSettings, seed: u64) -> Self {
        let (nominal, truth) = payload_models();
        let q0 = nominal.standing_configuration(HEIGHT);
        let mut settings = settings;
        settings.adaptation = adaptation;
        let wbc = MraWbc::new(&nominal, settings).expect("settings");
        let reference = WbcReference::standing(q0, nominal.total_mass() * 9.81);
        let plant = Plant::new(truth, q0);
        let feet = {
            let mut p = Plant::new(nominal.clone(), q0);
            p.foot_positions()
        };
        let reference = reference.with_footholds(feet);
        Self {
            plant,
            wbc,
            reference,
            rng: SplitMix64(seed),
            disturbance_n: 0.0,
            force: Vector3::zeros(),
            ticks: 0,
            swing_window: None,
        }
    }

    /// Moves the planned base by (dx, dy) (m) with the joint angles re-solved so that the feet
    /// stay where the plant pinned them (Newton iterations on each leg's 3 x 3 Jacobian block):
    /// the plan stays kinematically consistent, as the planner's would be.
    pub fn shift_base(&mut self, dx: f64, dy: f64) {
        let model = self.plant.model.clone();
        let mut data = quad_model::Data::new(&model);
        let anchors: [Vector3<f64>; 4] =
            core::array::from_fn(|i| self.plant.anchors[i].unwrap_or(self.reference.p_proj[i]));
        let mut q = self.reference.q_opt;
        q[0] += dx;
        q[1] += dy;
        for _ in 0..30 {
            quad_model::compute_foot_jacobians(&model, &mut data, &q);
            for i in 0..4 {
                let err = anchors[i] - data.foot_position[i];
                let j_leg = data.foot_jacobian[i]
                    .fixed_view::<3, 3>(0, 6 + 3 * i)
                    .into_owned();
                let Some(inv) = j_leg.try_inverse() else {
                    continue;
                };
                let dq = inv * err;
                for a in 0..3 {
                    q[7 + 3 * i + a] += dq[a];
                }
            }
        }
        self.reference.q_opt = q;
    }

    /// Plans a 3-leg stance on FL, RR, RL: the base moves over the centroid of their feet
    /// (otherwise the centre of mass sits on the FL–RR diagonal and no set of positive normal
    /// forces can hold the robot up), then FR swings in `window`.
    pub fn plan_front_right_swing(&mut self, window: (f64, f64)) {
        let c =
            (self.reference.p_proj[1] + self.reference.p_proj[2] + self.reference.p_proj[3]) / 3.0;
        let centre = (self.reference.p_proj[0]
            + self.reference.p_proj[1]
            + self.reference.p_proj[2]
            + self.reference.p_proj[3])
            / 4.0;
        self.shift_base(c.x - centre.x, c.y - centre.y);
        self.swing_window = Some(window);
    }

    /// Time (s).
    pub fn time(&self) -> f64 {
        self.ticks as f64 * DT
    }

    fn update_plan(&mut self) {
        let t = self.time();
        let Some((t0, t1)) = self.swing_window else {
            return;
        };
        let swinging = t >= t0 && t < t1;
        if swinging == self.reference.contact[0] {
            self.reference.contact[0] = !swinging;
            self.plant.set_contact(0, !swinging);
            // Redistribute the planned forces over the stance feet.
            let n = self.reference.contact.iter().filter(|c| **c).count() as f64;
            let w = self.reference.f_opt.iter().map(|f| f.z).sum::<f64>();
            for i in 0..4 {
                self.reference.f_opt[i].z = if self.reference.contact[i] {
                    w / n
                } else {
                    0.0
                };
            }
        }
        if swinging {
            // A 6 cm high sine arc in place.
            let s = (t - t0) / (t1 - t0);
            let w = core::f64::consts::PI / (t1 - t0);
            let base = self.reference.p_proj[0];
            let h = 0.06;
            self.reference.p_foot_d[0] =
                base + Vector3::new(0.0, 0.0, h * libm::sin(core::f64::consts::PI * s));
            self.reference.v_foot_d[0] =
                Vector3::new(0.0, 0.0, h * w * libm::cos(core::f64::consts::PI * s));
            self.reference.a_foot_d[0] =
                Vector3::new(0.0, 0.0, -h * w * w * libm::sin(core::f64::consts::PI * s));
        } else {
            self.reference.p_foot_d[0] = self.reference.p_proj[0];
            self.reference.v_foot_d[0] = Vector3::zeros();
            self.reference.a_foot_d[0] = Vector3::zeros();
        }
    }

    /// One tick: controller, then plant.
    pub fn step(&mut self) -> WbcOutput {
        self.update_plan();
        if self.ticks.is_multiple_of(160) && self.disturbance_n > 0.0 {
            let d = self.disturbance_n;
            self.force = Vector3::new(d * self.rng.symmetric(), d * self.rng.symmetric(), 0.0);
        }
        let out = *self
            .wbc
            .tick(&self.plant.q, &self.plant.v, &self.reference, DT);
        let _ = self.plant.step(&out.command, self.force, DT);
        self.ticks += 1;
        out
    }

    /// Base position error (m).
    pub fn base_position_error(&self) -> f64 {
        let q = &self.plant.q;
        let r = &self.reference.q_opt;
        let d = Vector3::new(q[0] - r[0], q[1] - r[1], q[2] - r[2]);
        d.norm()
    }
}
