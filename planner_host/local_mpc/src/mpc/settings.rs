//! What the caller tunes (the settings, checked once at construction) and the errors of
//! construction.

use ocp_qp::OcpSettings;

/// Tuning of the local MPC. Weights are per second of horizon (the running cost is integrated
/// over each interval) unless stated otherwise.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalMpcSettings {
    /// Horizon length `T`, s (paper: 3 s).
    pub horizon_s: f64,
    /// Number of shooting intervals `N`. Choose it so the coarse intervals are shorter than a
    /// swing (default: 3 × 25 ms, then 15 × 195 ms, for a trot's 0.2 s swings): every swing then
    /// owns at least one interval midpoint, hence its own touchdown node. The cost grows about
    /// linearly with `N` (see `bench_local_mpc`); 18 is the smallest that keeps that property
    /// with the 3 s horizon. The price of coarse intervals is plan quality far out: one mode
    /// per ~0.2 s interval and one SQP iteration per re-laid grid leave multiple-shooting gaps
    /// ([`UpdateInfo::defect_inf_norm`], mostly angular velocity) of ~3 at N = 18 against ~1 at
    /// N = 24 (the bench prints them), so the coarse tail is a rough preview. The gaps come from
    /// re-laying the grid at every update, not from the model (see the module docs).
    pub intervals: usize,
    /// Number of fine intervals at the start of the horizon.
    pub fine_intervals: usize,
    /// Length of each fine interval, s (the rest of the horizon is split evenly).
    pub fine_dt_s: f64,
    /// Coulomb friction coefficient `μ` of the ground. The plan's forces keep to the pyramid
    /// inscribed in its cone, `|F_x|, |F_y| ≤ (μ/√2) F_z`, as the WBC's do. Default 0.6.
    pub mu: f64,
    /// Normal-force bounds of a stance leg, N.
    pub f_z_min_n: f64,
    /// Upper normal-force bound of a stance leg, N.
    pub f_z_max_n: f64,
    /// Weights on `[p (3), Θ (3), v (3), ω (3)]` deviation from the target.
    pub w_base: [f64; 12],
    /// Weight on joint-angle deviation from the nominal posture.
    pub w_joint: f64,
    /// Weight on the deviation of each GRF from an even share of the weight, per N².
    pub w_force: f64,
    /// Weight on swing-leg joint velocities.
    pub w_joint_velocity: f64,
    /// Weight (per node, not per second) on the swing foot's x-y deviation from its path.
    pub w_swing_foot: f64,
    /// Terminal weight = running weights × this many seconds.
    pub terminal_weight_s: f64,
    /// Half-width of the band the swing foot's height must stay in around the path, m.
    pub swing_height_tolerance_m: f64,
    /// Most half-planes per touchdown region the QP has rows for (`H`); a region with more keeps
    /// the ones closest to binding at its foothold (of its first 16) and the others are not
    /// enforced, so `H` should cover the regions' edge count (4 for the boxes' rectangles).
    pub max_half_planes: usize,
    /// Base height of the nominal standing posture (for the joint regularization and the
    /// composite inertia), m.
    pub nominal_base_height_m: f64,
    /// Damping of the leg-Jacobian inverse (keeps a straight leg bounded), m.
    pub jacobian_damping: f64,
    /// An SQP state step whose largest component (m, rad, m/s, rad/s) exceeds this is treated
    /// as divergence.
    pub max_step: f64,
    /// Settings of the OCP QP solver. The default starts each QP cold: the SQP is warm started
    /// through its linearization point (the shifted previous plan), not through the QP.
    pub solver: OcpSettings,
}

impl Default for LocalMpcSettings {
    fn default() -> Self {
        Self {
            horizon_s: 3.0,
            intervals: 18,
            fine_intervals: 3,
            fine_dt_s: 0.025,
            mu: 0.6,
            f_z_min_n: 0.0,
            f_z_max_n: 300.0,
            w_base: [
                300.0, 300.0, 800.0, 100.0, 100.0, 100.0, 20.0, 20.0, 20.0, 5.0, 5.0, 5.0,
            ],
            w_joint: 1.0,
            w_force: 1e-2,
            w_joint_velocity: 0.05,
            w_swing_foot: 200.0,
            terminal_weight_s: 1.0,
            swing_height_tolerance_m: 0.01,
            max_half_planes: 4,
            nominal_base_height_m: 0.28,
            jacobian_damping: 1e-3,
            max_step: 10.0,
            // One QP per update is an inexact Newton step anyway: 1e-6 (relative) saves a
            // third of the interior-point iterations against the solver's 1e-8 default. The
            // iteration cap bounds the worst case (typically 6-9 are needed); hitting it is
            // reported and the previous plan kept.
            solver: OcpSettings {
                tol_dual: 1e-6,
                tol_primal: 1e-6,
                tol_comp: 1e-6,
                max_iter: 25,
                ..OcpSettings::default()
            },
        }
    }
}

/// Errors of construction or of bad input.
#[derive(Clone, Debug, PartialEq)]
pub enum LocalMpcError {
    /// A setting is out of range; the string names it.
    InvalidSetting(&'static str),
    /// The robot model's lumped inertia is not positive definite.
    DegenerateModel,
    /// The QP solver rejected the problem layout.
    Solver(ocp_qp::OcpError),
}

impl core::fmt::Display for LocalMpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LocalMpcError::InvalidSetting(s) => write!(f, "invalid local MPC setting: {s}"),
            LocalMpcError::DegenerateModel => {
                write!(f, "robot model has a degenerate lumped inertia")
            }
            LocalMpcError::Solver(e) => write!(f, "OCP solver: {e}"),
        }
    }
}

impl std::error::Error for LocalMpcError {}

impl LocalMpcSettings {
    /// Refuses settings the MPC cannot run with (checked once, by [`super::LocalMpc::new`]).
    pub(super) fn validate(&self) -> Result<(), LocalMpcError> {
        let s = self;
        if !(s.horizon_s > 0.0 && s.horizon_s.is_finite()) {
            return Err(LocalMpcError::InvalidSetting("horizon_s"));
        }
        if s.intervals < 1 || s.fine_intervals > s.intervals {
            return Err(LocalMpcError::InvalidSetting("intervals"));
        }
        if !positive(s.fine_dt_s)
            || (s.fine_intervals as f64 * s.fine_dt_s >= s.horizon_s
                && s.fine_intervals < s.intervals)
        {
            return Err(LocalMpcError::InvalidSetting("fine_dt_s"));
        }
        if !positive(s.mu) {
            return Err(LocalMpcError::InvalidSetting("mu"));
        }
        if !(s.f_z_max_n > s.f_z_min_n && s.f_z_min_n >= 0.0) {
            return Err(LocalMpcError::InvalidSetting("f_z bounds"));
        }
        if s.swing_height_tolerance_m.is_nan() || s.swing_height_tolerance_m < 0.0 {
            return Err(LocalMpcError::InvalidSetting("swing_height_tolerance_m"));
        }
        // A negative or NaN weight makes the QP non-convex or NaN: refuse it here rather than
        // report a failed QP at every update.
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        if !s.w_base.iter().all(|w| non_negative(*w)) {
            return Err(LocalMpcError::InvalidSetting("w_base"));
        }
        let weights = [
            (s.w_joint, "w_joint"),
            (s.w_force, "w_force"),
            (s.w_joint_velocity, "w_joint_velocity"),
            (s.w_swing_foot, "w_swing_foot"),
            (s.terminal_weight_s, "terminal_weight_s"),
            (s.jacobian_damping, "jacobian_damping"),
        ];
        if let Some((_, name)) = weights.iter().find(|(w, _)| !non_negative(*w)) {
            return Err(LocalMpcError::InvalidSetting(name));
        }
        if !positive(s.nominal_base_height_m) {
            return Err(LocalMpcError::InvalidSetting("nominal_base_height_m"));
        }
        if s.max_step.is_nan() || s.max_step <= 0.0 {
            return Err(LocalMpcError::InvalidSetting("max_step"));
        }
        Ok(())
    }
}

/// Finite and strictly positive.
fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}
