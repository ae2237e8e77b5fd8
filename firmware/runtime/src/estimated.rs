//! The firmware's state estimator as the walking loop's [`StateSource`]: what the WBC reads
//! when the loop runs as on the robot, fed only from the HAL sample (noisy and late when the
//! simulated world's sensor settings say so), never from the simulator's ground truth.
//!
//! Contact enters as the plan's contact schedule, the same [`GaitSchedule`] the planner plans
//! with: each leg's trust is the stance ramp of [`state_estimator::scheduled_trust`] at the
//! sample's own time (the sample's timestamp, not the tick it is used at: with latency on they
//! differ by a few milliseconds, which is a fifth of a stance ramp). A leg the current plan
//! swings has trust 0 whatever the schedule says.
//!
//! The terrain under each stance foot is where the plan landed it: while a leg swings, the
//! height of its projected foothold (the planner's, on its terrain map) is remembered, and from
//! its touchdown on it is the height under that foot, until its next touchdown. Before a leg's
//! first swing it stands at the start's ground height. So on slopes and stairs each foot's
//! height row reads its own surface, from the map the planner chose the foothold on, as the
//! robot's terrain receiver would give it.
//!
//! Why the plan's schedule and not the foot force sensors: the reference design does the same
//! (a Unitree foot sensor is slow and needs a per-robot threshold), and it keeps the estimator
//! and the WBC agreeing on which feet carry the robot.

use hal::RobotState;
use nalgebra::Vector3;
use quad_model::{ConfigVector, Model, N_LEGS, TangentVector};
use state_estimator::{
    EstimatorError, EstimatorSettings, EstimatorStatus, StateEstimator, scheduled_trust,
};
use terrain::{GaitSchedule, StancePhase};

use crate::controller::StateSource;

/// [`StateEstimator`] with the contact trust of a gait schedule (see the module docs).
pub struct EstimatedState {
    estimator: StateEstimator,
    gait: GaitSchedule,
    /// Terrain height under each foot's current or last stance, m (world).
    terrain_z_m: [f64; N_LEGS],
    /// Terrain height under the landing of each swing in progress, m.
    landing_z_m: [Option<f64>; N_LEGS],
    foot_radius_m: f64,
    stances: Vec<StancePhase>,
    last_status: Option<EstimatorStatus>,
}

impl EstimatedState {
    /// An estimator for `model` with `settings`, its contact trust from `gait`, every foot
    /// standing on ground at `ground_height_m` (world z, m) until its first touchdown, starting at
    /// `start_position_m` (world, m: the start pose in the map; x and y are unobservable from
    /// proprioception, the height is then taken from the feet).
    pub fn new(
        model: &Model,
        settings: EstimatorSettings,
        gait: GaitSchedule,
        ground_height_m: f64,
        start_position_m: Vector3<f64>,
    ) -> Result<Self, EstimatorError> {
        let mut estimator = StateEstimator::new(model, settings)?;
        estimator.set_base_position(start_position_m);
        Ok(Self {
            estimator,
            gait,
            terrain_z_m: [ground_height_m; N_LEGS],
            landing_z_m: [None; N_LEGS],
            foot_radius_m: model.foot_radius(),
            // One stance per leg overlaps an instant; room for a few so the buffer never grows.
            stances: Vec::with_capacity(4),
            last_status: None,
        })
    }

    /// Trust of each leg at `t_s` (s, the schedule's clock): the stance ramp of the stance in
    /// progress, 0 in swing or where `planned_contact` says the foot swings.
    pub fn contact_trust(&mut self, t_s: f64, planned_contact: &[bool; N_LEGS]) -> [f64; N_LEGS] {
        core::array::from_fn(|leg| {
            if !planned_contact[leg] {
                return 0.0;
            }
            self.gait.stance_phases(leg, t_s, t_s, &mut self.stances);
            let progress = self.stances.first().map(|s| {
                if s.touchdown_s.is_finite() && s.liftoff_s.is_finite() {
                    (t_s - s.touchdown_s) / (s.liftoff_s - s.touchdown_s)
                } else {
                    // A stand's stance has no end: always in its middle, fully trusted.
                    0.5
                }
            });
            scheduled_trust(progress)
        })
    }

    /// Follows each leg's terrain through its swings (module docs): `footholds` are the plan's
    /// projected footholds (foot-sphere centre over the terrain) at this tick.
    fn track_terrain(&mut self, contact: &[bool; N_LEGS], footholds: &[Vector3<f64>; N_LEGS]) {
        for leg in 0..N_LEGS {
            if !contact[leg] {
                let z =
                    quad_model::contact_point_from_foot_centre(&footholds[leg], self.foot_radius_m)
                        .z;
                if z.is_finite() {
                    self.landing_z_m[leg] = Some(z);
                }
            } else if let Some(z) = self.landing_z_m[leg].take() {
                self.terrain_z_m[leg] = z;
            }
        }
    }

    /// Terrain height under each foot's current or last stance, m (world).
    pub fn terrain_under_feet_m(&self) -> &[f64; N_LEGS] {
        &self.terrain_z_m
    }

    /// The estimator (its state, covariance and foot positions).
    pub fn estimator(&self) -> &StateEstimator {
        &self.estimator
    }

    /// Status of the last update (`None` before the first sample).
    pub fn last_status(&self) -> Option<EstimatorStatus> {
        self.last_status
    }
}

impl StateSource for EstimatedState {
    fn estimate(
        &mut self,
        sample: &RobotState,
        contact: &[bool; N_LEGS],
        footholds: &[Vector3<f64>; N_LEGS],
        dt_s: f64,
    ) -> Option<(ConfigVector, TangentVector)> {
        let t_s = sample.timestamp_ns as f64 * 1e-9;
        self.track_terrain(contact, footholds);
        let trust = self.contact_trust(t_s, contact);
        let status = self
            .estimator
            .update(sample, trust, self.terrain_z_m.map(Some), dt_s);
        self.last_status = Some(status);
        status
            .is_ok()
            .then(|| (self.estimator.q(), self.estimator.v()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain::GaitParams;

    fn source(gait: GaitParams) -> EstimatedState {
        let model = Model::go1();
        let gait = GaitSchedule::new(0.0, gait).unwrap();
        EstimatedState::new(
            &model,
            EstimatorSettings::default(),
            gait,
            0.0,
            Vector3::zeros(),
        )
        .unwrap()
    }

    #[test]
    fn contact_trust_is_the_stance_ramp_of_the_gait_schedule() {
        // Trot, 0.5 s, duty 0.6: FR and RL stand on t ∈ [0, 0.3) s, FL and RR on [0.25, 0.55).
        let mut s = source(GaitParams::trot(0.5, 0.6));
        let all = [true; N_LEGS];
        // Mid-stance of FR/RL: full trust; FL/RR swing (leg phase 0.8): none.
        let t = s.contact_trust(0.15, &all);
        assert_eq!(t, [1.0, 0.0, 0.0, 1.0]);
        // A tenth into FR/RL's stance: half the trust (the ramp is a fifth of the stance);
        // FL/RR are at leg phase 0.56 of their 0.6 stance, inside its closing ramp.
        let t = s.contact_trust(0.03, &all);
        assert!(
            (t[0] - 0.5).abs() < 1e-9 && (t[3] - 0.5).abs() < 1e-9,
            "{t:?}"
        );
        let late = (1.0 - (0.5 + 0.03 / 0.5) / 0.6) / 0.2;
        assert!(
            (t[1] - late).abs() < 1e-9 && (t[2] - late).abs() < 1e-9,
            "{t:?}"
        );
        // The plan swinging a leg overrides the schedule.
        let t = s.contact_trust(0.15, &[false, true, true, true]);
        assert_eq!(t[0], 0.0);
        // A stand never ends a stance: every foot fully trusted at any time.
        let mut s = source(GaitParams::stand(0.5));
        assert_eq!(s.contact_trust(0.37, &all), [1.0; N_LEGS]);
    }

    #[test]
    fn a_foot_stands_on_the_terrain_its_swing_landed_on() {
        let mut s = source(GaitParams::trot(0.5, 0.6));
        let r = Model::go1().foot_radius();
        let all = [true; N_LEGS];
        let zeros = [Vector3::zeros(); N_LEGS];
        s.track_terrain(&all, &zeros);
        assert_eq!(s.terrain_under_feet_m(), &[0.0; N_LEGS]);
        // FR swings towards a step 0.15 m up (its foothold is the sphere centre over it): while
        // it swings it still stood on the floor; from its touchdown on it stands on the step.
        let mut footholds = zeros;
        footholds[0].z = 0.15 + r;
        let swing_fr = [false, true, true, true];
        s.track_terrain(&swing_fr, &footholds);
        assert_eq!(s.terrain_under_feet_m()[0], 0.0);
        // The foothold a stance leg's next swing will land on changes nothing now.
        footholds[1].z = 0.3 + r;
        s.track_terrain(&all, &footholds);
        assert!((s.terrain_under_feet_m()[0] - 0.15).abs() < 1e-12);
        assert_eq!(s.terrain_under_feet_m()[1], 0.0);
        // On flat ground the height is exactly the floor's, as before terrain was tracked.
        let mut flat = source(GaitParams::trot(0.5, 0.6));
        let over_floor = [Vector3::new(0.3, 0.1, r); N_LEGS];
        flat.track_terrain(&[false; N_LEGS], &over_floor);
        flat.track_terrain(&all, &over_floor);
        assert_eq!(flat.terrain_under_feet_m(), &[0.0; N_LEGS]);
    }
}
