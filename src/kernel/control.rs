//! What a case is asked to do: its integration method and the solver settings of [`Control`],
//! with their defaults. The study layer fills them from `solver.*`; the step loops only read them.

/// Default `solver.tolerance_m` (m).
pub const DEFAULT_TOLERANCE_M: f64 = 5e-6;
/// Largest adaptive step (s) from a step start where the rest criterion holds, unless a quarter
/// of the settle time is smaller.
pub const MAX_STEP_S: f64 = 2.5e-3;
/// Largest adaptive step (s) from a step start where the case is moving: there the error test
/// alone sets the step.
pub const MOVING_MAX_STEP_S: f64 = 2e-2;

/// The largest adaptive step for a settle time (s): a quarter of it, at most [`MAX_STEP_S`], so
/// that the rest criterion is seen at four step starts at least.
pub fn max_step_s(settle_time_s: f64) -> f64 {
    if settle_time_s > 0.0 {
        MAX_STEP_S.min(0.25 * settle_time_s)
    } else {
        MAX_STEP_S
    }
}

/// The integration method of a case (`solver.method`), the same for every lane of a group. It
/// has no `Default`: a study's default (adaptive) is the study layer's, and `railimpact paper`
/// names RK4 itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classic fixed-step RK4 (seed eq. 4.5), the step loop of [`super::rk4`].
    Rk4,
    /// The per-lane adaptive Rosenbrock 2(3) method of [`super::adaptive`].
    Adaptive,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Rk4, Method::Adaptive];
    /// Its name in study files (`solver.method`).
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Adaptive => "adaptive",
        }
    }
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.as_str() == s)
    }
}

/// Solver settings of one case (or one per lane).
#[derive(Debug, Clone, Copy)]
pub struct Control<L> {
    /// RK4 step `h` (s).
    pub step_s: L,
    /// Largest number of steps, `ceil(t_end / h)`.
    pub max_steps: L,
    /// Consecutive steps the rest criterion must hold.
    pub settle_steps: L,
    /// Allowed energy-balance residual as a fraction of the initial energy.
    pub energy_tolerance: L,
    /// Which integrator runs (not per lane: one per group).
    pub method: Method,
    /// Adaptive method: local error tolerance on positions (m).
    pub tolerance_m: L,
    /// Adaptive method: latest end of a case (s).
    pub t_end_s: L,
    /// Adaptive method: how long the rest criterion must hold (s).
    pub settle_time_s: L,
    /// Adaptive method: largest step (s).
    pub max_step_s: L,
}

impl Control<f64> {
    /// RK4 settings: step `h`, end time, settle time and energy tolerance (the adaptive
    /// method's fields at their defaults for that end and settle time).
    pub fn rk4(step_s: f64, t_end_s: f64, settle_time_s: f64, energy_tolerance: f64) -> Self {
        Control {
            step_s,
            max_steps: (t_end_s / step_s - 1e-9).ceil(),
            settle_steps: (settle_time_s / step_s).round().max(1.0),
            energy_tolerance,
            method: Method::Rk4,
            tolerance_m: DEFAULT_TOLERANCE_M,
            t_end_s,
            settle_time_s,
            max_step_s: max_step_s(settle_time_s),
        }
    }
}
