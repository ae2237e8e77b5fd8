//! The closed-loop scenario of the tests: a Go1 standing on four pinned feet carrying a payload
//! heavier than the controller assumes (10 kg true, 7 kg assumed, as in the paper), with an
//! optional random horizontal force on the base and an optional swing of one leg.

use mra_wbc::{MraWbc, WbcOutput, WbcReference, WbcSettings};
use nalgebra::Vector3;
use quad_model::Model;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::plant::Plant;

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
    rng: ChaCha8Rng,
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
    pub fn new(adaptation: bool, settings: WbcSettings, seed: u64) -> Self {
        let (nominal, truth) = payload_models();
        let q0 = nominal.standing_configuration(HEIGHT);
        let mut settings = settings;
        settings.adaptation = adaptation;
        let wbc = MraWbc::new(&nominal, settings).expect("settings");
        let mut reference = WbcReference::standing(q0, nominal.total_mass() * 9.81);
        let plant = Plant::new(truth, q0);
        let feet = {
            let mut p = Plant::new(nominal.clone(), q0);
            p.foot_positions()
        };
        reference.p_foot_d = feet;
        reference.p_proj = feet;
        Self {
            plant,
            wbc,
            reference,
            rng: ChaCha8Rng::seed_from_u64(seed),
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
            core::array::from_fn(|i| self.plant.anchors[i].expect("pinned"));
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
                let dq = j_leg.try_inverse().expect("leg singular") * err;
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
                base + Vector3::new(0.0, 0.0, h * (core::f64::consts::PI * s).sin());
            self.reference.v_foot_d[0] =
                Vector3::new(0.0, 0.0, h * w * (core::f64::consts::PI * s).cos());
            self.reference.a_foot_d[0] =
                Vector3::new(0.0, 0.0, -h * w * w * (core::f64::consts::PI * s).sin());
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
            self.force = Vector3::new(
                self.rng.random_range(-d..d),
                self.rng.random_range(-d..d),
                0.0,
            );
        }
        let out = *self
            .wbc
            .tick(&self.plant.q, &self.plant.v, &self.reference, DT);
        self.plant.step(&out.command, self.force, DT);
        self.ticks += 1;
        out
    }

    /// Base position error (m).
    pub fn base_position_error(&self) -> f64 {
        let q = &self.plant.q;
        let r = &self.reference.q_opt;
        ((q[0] - r[0]).powi(2) + (q[1] - r[1]).powi(2) + (q[2] - r[2]).powi(2)).sqrt()
    }
}
