//! What an update tells its caller: the outcome, the work done and every violated constraint;
//! and why construction was refused.

#[cfg(doc)]
use super::{BarrierForm, GlobalMpc};
use crate::obstacles::Body;
use crate::qp::QpStatus;

/// Which constraint a [`Violation`] refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintId {
    /// Barrier of collision sphere `sphere` (of `body`) against obstacle `obstacle`.
    Obstacle {
        /// Obstacle index.
        obstacle: usize,
        /// Index into [`GlobalMpc::collision_spheres`].
        sphere: usize,
        /// Owner of the sphere.
        body: Body,
    },
    /// `p^z_r,i − terrain ≥ h_min`.
    RobotHeightMin {
        /// Robot index.
        robot: usize,
    },
    /// `p^z_r,i − terrain ≤ h_max`.
    RobotHeightMax {
        /// Robot index.
        robot: usize,
    },
    /// `u_min ≤ u ≤ u_max`, component `index`.
    Input {
        /// Input component 0..6.
        index: usize,
    },
    /// The planned step `k → k+1` does not follow the dynamics (multiple-shooting defect, m or
    /// rad or m/s or rad/s in the worst component).
    Dynamics,
}

/// One constraint found violated in a plan: at `node`, `value` < 0 is how far (in the
/// constraint's unit: m for barriers and heights, N or N·m for inputs; the defect size for
/// dynamics, reported as a negative number).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// Node index (0 = the measured start).
    pub node: usize,
    /// Which constraint.
    pub constraint: ConstraintId,
    /// Its (negative) value.
    pub value: f64,
}

/// Outcome of an update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpcStatus {
    /// Every QP solved and the plan satisfies every nonlinear constraint at every node.
    Solved,
    /// The QPs solved but the nonlinear check found violations (listed in the report); the plan is
    /// still the best available.
    ConstraintViolation,
    /// The measured start is inside an obstacle's barrier (listed at node 0). With
    /// [`BarrierForm::Hard`] no QP is attempted and the last accepted plan is kept (the update is
    /// rejected); with [`BarrierForm::DiscreteCbf`] the plan is computed and climbs out.
    InfeasibleStart,
    /// A QP failed (infeasible linearization, numerics); the update's plan is rejected and
    /// [`GlobalMpc::trajectory`] keeps the last accepted plan (see [`UpdateReport::plan_accepted`]).
    QpFailed(QpStatus),
    /// The time, the measured state or the target is not finite, the time is beyond
    /// [`MAX_T_NOW_S`](super::MAX_T_NOW_S) (a clock in ns passed as s), or it is earlier than the
    /// current plan's start (time went backwards; [`GlobalMpc::reset`] to restart time); the
    /// string says which. Nothing changed.
    InvalidInput(&'static str),
}

/// Why an update's plan was not published (see [`UpdateReport::plan_accepted`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanRejection {
    /// The time, state or target was not finite or out of range: nothing was planned.
    InvalidInput,
    /// The measured start is inside a barrier and the barrier is [`BarrierForm::Hard`]: nothing
    /// was planned.
    InfeasibleStart,
    /// A QP of this update failed (every SQP iterate of the update is dropped with it).
    QpFailed(QpStatus),
    /// The plan holds a non-finite number.
    NonFinite,
    /// The plan does not follow the dynamics: the worst multiple-shooting defect, at `node`, is
    /// above [`GlobalMpcSettings::reject_defect_max`](super::GlobalMpcSettings::reject_defect_max).
    DynamicsDefect {
        /// Interval `node → node + 1`.
        node: usize,
        /// Worst error-state component of the defect.
        defect: f64,
    },
    /// Input `index` at `node` is outside its bounds by more than
    /// [`GlobalMpcSettings::reject_input_excess`](super::GlobalMpcSettings::reject_input_excess)
    /// of the bound range.
    InputBounds {
        /// Node of the input.
        node: usize,
        /// Component 0..6.
        index: usize,
        /// How far outside, N or N·m.
        excess: f64,
    },
}

/// What an update did.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateReport {
    /// Outcome.
    pub status: MpcStatus,
    /// SQP iterations performed (QPs solved).
    pub sqp_iterations: usize,
    /// Interior-point iterations summed over the QPs.
    pub qp_iterations: usize,
    /// QPs that stopped at the solver's iteration cap (their iterate was used as the step).
    pub qp_max_iterations: usize,
    /// Infinity norm of the last SQP step in the error state.
    pub step_norm: f64,
    /// Every violated constraint of the resulting plan (and of the start), none hidden.
    pub violations: Vec<Violation>,
    /// True when this update's plan passed the nonlinear acceptance check and is now
    /// [`GlobalMpc::trajectory`]. False: the plan was rejected (`rejection` says why) and
    /// [`GlobalMpc::trajectory`] is the last accepted plan, braked to rest at its end
    /// (see [`GlobalMpc::trajectory`]), or, before any accepted plan, the measured
    /// state held at rest.
    pub plan_accepted: bool,
    /// Why the plan was rejected; `None` when `plan_accepted`.
    pub rejection: Option<PlanRejection>,
    /// The route the reference followed (see [`RouteStatus`](crate::route::RouteStatus)).
    pub route: crate::route::RouteStatus,
    /// No progress along the route: less than
    /// [`RouteSettings::stall_progress_m`](crate::route::RouteSettings::stall_progress_m) in
    /// [`RouteSettings::stall_window_s`](crate::route::RouteSettings::stall_window_s) while the
    /// target is farther than
    /// [`RouteSettings::goal_tolerance_m`](crate::route::RouteSettings::goal_tolerance_m).
    pub stalled: bool,
}

/// Errors of construction.
#[derive(Clone, Debug, PartialEq)]
pub enum GlobalMpcError {
    /// A setting is out of range; the string names it.
    InvalidSetting(&'static str),
    /// Obstacle `index` has non-finite or negative parameters.
    InvalidObstacle(usize),
    /// Mass not positive or inertia not symmetric positive definite.
    InvalidInertia,
}

impl core::fmt::Display for GlobalMpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            GlobalMpcError::InvalidSetting(s) => write!(f, "invalid global MPC setting: {s}"),
            GlobalMpcError::InvalidObstacle(i) => write!(f, "obstacle {i} is invalid"),
            GlobalMpcError::InvalidInertia => {
                write!(f, "payload mass/inertia is not positive definite")
            }
        }
    }
}

impl std::error::Error for GlobalMpcError {}
