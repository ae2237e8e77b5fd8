//! The plan between updates: the previous plan shifted to the new time is the next linearization
//! trajectory (the warm start), and the linearization trajectory after the step is published as
//! the new plan, if it passes the acceptance check; otherwise the last accepted plan, braked to
//! rest at its end, is published (see [`GlobalMpc::trajectory`]).

use nalgebra::Vector3;

use super::GlobalMpc;
use crate::dynamics::{Input, NU};
use crate::team::{PayloadState, PayloadTrajectory};

impl GlobalMpc {
    /// Shifts the previous plan to `t_s` by resampling it (any elapsed time, not just whole nodes),
    /// or starts from rest at `x0` when there is none or it has ended (its last node, held over
    /// the whole horizon with its velocity, would be a linearization far from any motion).
    pub(super) fn warm_start(&mut self, t_s: f64, x0: &PayloadState) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        if self.has_plan && t_s >= self.plan.t0_s && t_s < self.plan.end_time_s() {
            for k in 0..=n {
                let t = t_s + k as f64 * dt;
                if let Some(s) = self.plan.sample(t) {
                    self.x_bar[k] = s;
                }
                if k < n
                    && let Some(u) = self.plan.sample_input(t)
                {
                    self.u_bar[k] = Input::from_column_slice(&u);
                }
            }
        } else {
            // At rest at the start: every node is as collision-free as the start, so the first
            // linearization is feasible whenever the start is.
            let rest = PayloadState {
                v: Vector3::zeros(),
                omega: Vector3::zeros(),
                ..*x0
            };
            self.x_bar.iter_mut().for_each(|x| *x = rest);
            self.u_bar.iter_mut().for_each(|u| u.fill(0.0));
        }
        self.x_bar[0] = *x0;
    }

    /// Publishes the linearization trajectory as the plan starting at `t_s`.
    pub(super) fn publish(&mut self, t_s: f64) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        self.plan.t0_s = t_s;
        self.plan.times_s.resize(n + 1, 0.0);
        self.plan.states.resize(n + 1, self.x_bar[0]);
        self.plan.inputs.resize(n, [0.0; NU]);
        for k in 0..=n {
            self.plan.times_s[k] = t_s + k as f64 * dt;
            self.plan.states[k] = self.x_bar[k];
        }
        for k in 0..n {
            self.plan.inputs[k].copy_from_slice(self.u_bar[k].as_slice());
        }
        self.has_plan = true;
    }

    /// Publishes an accepted plan and keeps a copy to fall back to.
    pub(super) fn publish_accepted(&mut self, t_s: f64) {
        self.publish(t_s);
        copy_trajectory(&mut self.accepted, &self.plan);
        self.has_accepted = true;
        self.fallback_for = None;
    }

    /// Publishes the fallback after a rejected update (see [`GlobalMpc::trajectory`]): the plan
    /// being followed (the last accepted one) braked to rest at its end or before its first node
    /// that now collides, or `x0` held at rest from `t_s` when no plan was ever accepted.
    ///
    /// Computed once per rejection streak and set of obstacles: rejected updates in a row keep
    /// the same fallback (re-braking it at every update would stop the team ever earlier and
    /// make its plan jump); when the obstacles change during the streak, the current fallback
    /// is braked again for them.
    pub(super) fn publish_fallback(&mut self, t_s: f64, x0: &PayloadState) {
        let n = self.settings.horizon_nodes;
        let dt = self.settings.dt_s;
        self.has_plan = true;
        if !self.has_accepted {
            let rest = PayloadState {
                v: Vector3::zeros(),
                omega: Vector3::zeros(),
                ..*x0
            };
            self.plan.t0_s = t_s;
            self.plan.times_s.resize(n + 1, 0.0);
            self.plan.states.resize(n + 1, rest);
            self.plan.inputs.resize(n, [0.0; NU]);
            for k in 0..=n {
                self.plan.times_s[k] = t_s + k as f64 * dt;
                self.plan.states[k] = rest;
            }
            self.plan.inputs.iter_mut().for_each(|u| u.fill(0.0));
            return;
        }
        if self.fallback_for == Some(self.obstacles_version) {
            return;
        }
        // The plan being followed: the accepted one, or the fallback of this streak.
        if self.fallback_for.is_none() {
            copy_trajectory(&mut self.fallback_src, &self.accepted);
        } else {
            copy_trajectory(&mut self.fallback_src, &self.plan);
        }
        self.fallback_for = Some(self.obstacles_version);
        let src = &self.fallback_src;
        let len = src.times_s.len();
        // At rest from the last node but one, so the last interval's input (which `sample_input`
        // also holds after the end) is zero.
        let t_stop = src.times_s[len.saturating_sub(2)];
        let brake = self.settings.fallback_brake_time_s;
        let mut stop_pose_t = t_stop - 0.5 * brake;
        // The first node from t_s on that now collides: stop at the node before it (or where
        // the team is, if even the next node collides).
        let tol = self.settings.violation_tolerance;
        let mut last_safe = t_s;
        for k in 0..len {
            let t = src.times_s[k];
            if t < t_s {
                continue;
            }
            let x = &src.states[k];
            let collides = (0..self.spheres.len()).any(|b| {
                self.obstacles
                    .iter()
                    .any(|o| self.barrier_value(b, o, x) < -tol)
            });
            if collides {
                stop_pose_t = stop_pose_t.min(last_safe);
                break;
            }
            last_safe = t;
        }
        let stop_pose_t = stop_pose_t.max(t_s).max(src.t0_s);
        // τ(t): the followed plan's time reached at time t. Identity up to t_brake, then
        // τ̇ = 1 − u/T (u = t − t_brake) down to zero at t_brake + T, where
        // τ = t_brake + T/2 = stop_pose_t; at rest there from then on.
        let t_brake = t_s.max(stop_pose_t - 0.5 * brake);
        let span = 2.0 * (stop_pose_t - t_brake);
        let stop_pose = src.sample(stop_pose_t).unwrap_or(*x0);
        copy_trajectory(&mut self.plan, src);
        for k in 0..self.plan.states.len() {
            let t = self.plan.times_s[k];
            if t <= t_brake {
                continue;
            }
            let u = t - t_brake;
            let x = if u >= span {
                PayloadState {
                    v: Vector3::zeros(),
                    omega: Vector3::zeros(),
                    ..stop_pose
                }
            } else {
                let rate = 1.0 - u / span;
                let mut x = src
                    .sample(t_brake + u - u * u / (2.0 * span))
                    .unwrap_or(stop_pose);
                x.v *= rate;
                x.omega *= rate;
                x
            };
            self.plan.states[k] = x;
        }
        // The inputs of the re-timed stretch from the re-timed velocities (F is the net force,
        // gravity included: v̇ = F/m; Euler's equation for τ); zero at rest.
        let m = self.inertia.mass_kg;
        let inertia = self.inertia.inertia;
        for k in 0..self.plan.inputs.len() {
            if self.plan.times_s[k + 1] <= t_brake {
                continue;
            }
            let span = (self.plan.times_s[k + 1] - self.plan.times_s[k]).max(1e-9);
            let (x, y) = (&self.plan.states[k], &self.plan.states[k + 1]);
            let f = m * (y.v - x.v) / span;
            let w = x.omega;
            let tau = inertia * (y.omega - w) / span + w.cross(&(inertia * w));
            self.plan.inputs[k] = [f.x, f.y, f.z, tau.x, tau.y, tau.z];
        }
    }
}

/// `*to = from.clone()` in place: the derived `clone_from` of a struct allocates new vectors,
/// this reuses `to`'s (the update must not allocate).
fn copy_trajectory(to: &mut PayloadTrajectory, from: &PayloadTrajectory) {
    to.t0_s = from.t0_s;
    to.times_s.clone_from(&from.times_s);
    to.states.clone_from(&from.states);
    to.inputs.clone_from(&from.inputs);
}

#[cfg(test)]
mod tests {
    use nalgebra::{UnitQuaternion, Vector2, Vector3};

    use crate::{
        FlatGround, GlobalMpc, GlobalMpcSettings, Obstacle, PayloadInertia, PayloadState, Target,
        TeamGeometry,
    };

    /// 20 accepted updates walking to x = 3 m in the open; returns the MPC, the next update's
    /// time and the state there.
    fn walking() -> (GlobalMpc, f64, PayloadState) {
        let mut settings = GlobalMpcSettings::default();
        settings.reference.nominal_height_m = 0.35;
        let mut mpc = GlobalMpc::new(
            settings,
            PayloadInertia::rod_with_point_payload(5.0, 1.0, 2.0),
            TeamGeometry::symmetric(1.0, 0.0),
            &[],
        )
        .unwrap();
        mpc.set_target(Target {
            position_xy: Vector2::new(3.0, 0.0),
            yaw_rad: 0.0,
        });
        let mut x = PayloadState::at_rest(Vector3::new(0.0, 0.0, 0.35), UnitQuaternion::identity());
        for i in 0..20 {
            let t = i as f64 * 0.1;
            assert!(mpc.update(t, &x, &FlatGround(0.0)).plan_accepted);
            x = mpc.trajectory().sample(t + 0.1).unwrap();
        }
        (mpc, 2.0, x)
    }

    #[test]
    fn the_fallback_brakes_to_rest_at_the_end_of_a_clear_plan_and_stays_put() {
        let (mut mpc, t, x) = walking();
        let accepted = mpc.last_accepted_plan().unwrap().clone();
        mpc.publish_fallback(t, &x);
        let plan = mpc.trajectory().clone();
        let brake = mpc.settings().fallback_brake_time_s;
        let t_stop = accepted.times_s[accepted.times_s.len() - 2];
        // Unchanged up to t_stop − T_b, re-timed over [t_stop − T_b, t_stop], at rest after.
        for k in 0..plan.states.len() {
            let tk = plan.times_s[k];
            if tk <= t_stop - brake + 1e-9 {
                assert_eq!(plan.states[k], accepted.states[k], "node {k}");
            }
        }
        let stop = accepted.sample(t_stop - 0.5 * brake).unwrap();
        let end = plan.sample(plan.end_time_s() + 1.0).unwrap();
        assert!((end.p - stop.p).norm() < 1e-9 && end.v == Vector3::zeros());
        assert_eq!(plan.states[plan.states.len() - 2].v, Vector3::zeros());
        // Slowing down all the way: speed never grows along the re-timed stretch.
        let speeds: Vec<f64> = plan.states.iter().map(|s| s.v.norm()).collect();
        let first = plan
            .times_s
            .iter()
            .position(|&tk| tk > t_stop - brake)
            .unwrap();
        assert!(speeds[first..].windows(2).all(|w| w[1] <= w[0] + 1e-9));
        let s = mpc.settings();
        for u in &plan.inputs {
            for i in 0..6 {
                assert!(u[i] >= s.u_min[i] && u[i] <= s.u_max[i], "{u:?}");
            }
        }
        assert_eq!(plan.inputs.last(), Some(&[0.0; 6]));
        // A second rejection with the same obstacles keeps the same fallback.
        mpc.publish_fallback(t + 0.1, &x);
        assert_eq!(mpc.trajectory(), &plan);
    }

    #[test]
    fn an_obstacle_on_the_followed_plan_stops_the_fallback_before_it() {
        let (mut mpc, t, x) = walking();
        // A wall the plan reaches about 2 s from now.
        let ahead = mpc
            .last_accepted_plan()
            .unwrap()
            .sample(t + 2.0)
            .unwrap()
            .p
            .x;
        let wall = Obstacle::box_from_corners(
            Vector3::new(ahead, -3.0, 0.0),
            Vector3::new(ahead + 0.3, 3.0, 1.5),
        );
        mpc.set_obstacles(&[wall]).unwrap();
        mpc.publish_fallback(t, &x);
        let plan = mpc.trajectory().clone();
        for (k, s) in plan.states.iter().enumerate() {
            if plan.times_s[k] >= t {
                for b in 0..mpc.collision_spheres().len() {
                    let h = mpc.barrier_value(b, &wall, s);
                    assert!(h >= -1e-3, "node {k} body {b}: {h} at {}", s.p);
                }
            }
        }
        let end = plan.sample(plan.end_time_s()).unwrap();
        assert_eq!(end.v, Vector3::zeros());
        assert!(end.p.x < ahead - 0.1, "stopped in front: {}", end.p);
    }
}
