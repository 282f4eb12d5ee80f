//! physics/laws: the string force law, the rest-length motor and the impedance law.
//!
//! Owns: the per-string physics of thesis 5.1, 5.4 and eq. 6.3 as pure f64 functions, so they
//! are testable without a world: a tension-only Hooke spring with clamped damping, a motor
//! that moves the rest length toward a target under velocity and acceleration limits and
//! within bounds, and the impedance law turning a control length into a rest-length target.

/// The force a string pulls its two ends together with (N, never negative).
///
/// `F = k (l - l0) + c dl/dt` while `l > l0`, with the damping part clamped to
/// `|k (l - l0)|`, so `0 <= F <= 2 k (l - l0)`; a slack string (`l <= l0`) gives 0.
pub fn string_force(k: f64, c: f64, length: f64, rest: f64, rate: f64) -> f64 {
    if length <= rest {
        return 0.0;
    }
    let spring = k * (length - rest);
    spring + (c * rate).clamp(-spring, spring)
}

/// Limits of a rest-length motor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorLimits {
    /// Largest speed, m/s.
    pub max_velocity: f64,
    /// Largest acceleration, m/s².
    pub max_acceleration: f64,
    /// Smallest rest length, m.
    pub min_rest: f64,
    /// Largest rest length, m.
    pub max_rest: f64,
}

/// State of a rest-length motor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    /// Current rest length, m.
    pub rest: f64,
    /// Current rest-length rate, m/s.
    pub velocity: f64,
}

impl Motor {
    /// Advances by `h` seconds toward `target` (clamped into the bounds): the desired speed
    /// is the largest that still lets the motor brake in time (and no more than reaches the
    /// target within the step), and the speed changes by at most `max_acceleration h`.
    pub fn step(&mut self, target: f64, lim: &MotorLimits, h: f64) {
        let target = if target.is_finite() { target.clamp(lim.min_rest, lim.max_rest) } else { self.rest };
        let e = target - self.rest;
        if e == 0.0 && self.velocity == 0.0 {
            return;
        }
        // Braking speed of the discrete motion: from v = n a h the motor stops after
        // a h² n (n + 1) / 2, so it never overshoots the target.
        let ah = lim.max_acceleration * h;
        let brake = ah * ((0.25 + 2.0 * e.abs() / (ah * h)).sqrt() - 0.5);
        let reach = brake.min(lim.max_velocity).min(e.abs() / h);
        let desired = reach.copysign(e);
        let dv = (desired - self.velocity).clamp(-lim.max_acceleration * h, lim.max_acceleration * h);
        self.velocity += dv;
        self.rest += self.velocity * h;
        if self.rest < lim.min_rest || self.rest > lim.max_rest {
            self.rest = self.rest.clamp(lim.min_rest, lim.max_rest);
            self.velocity = 0.0;
        }
    }
}

/// Impedance parameters of one string (thesis eq. 6.3, sign as NTRT: see the model file).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceParams {
    /// Offset tension T0, N.
    pub t0: f64,
    /// Stiffness K, N/m.
    pub stiffness: f64,
    /// Viscosity eta, N·s/m.
    pub viscosity: f64,
    /// Reference length rate v0, m/s.
    pub v0: f64,
    /// Largest commanded tension, N.
    pub max_tension: f64,
}

/// The rest-length target that realises the impedance law
/// `T_set = clamp(T0 + K (l - l_ctrl) + eta (dl/dt - v0), 0, T_max)`:
/// `rest - (T_set - T) / k` with `T = k max(0, l - rest)` the spring tension now.
pub fn impedance_target(p: &ImpedanceParams, k: f64, length: f64, rate: f64, rest: f64, control: f64) -> f64 {
    let set = (p.t0 + p.stiffness * (length - control) + p.viscosity * (rate - p.v0)).clamp(0.0, p.max_tension);
    let now = k * (length - rest).max(0.0);
    rest - (set - now) / k
}
