//! Gymnasium's `Pendulum-v1`, step for step, in f64.
//!
//! Gymnasium receives the agent's torque as a float32 array, and under NumPy 2's promotion
//! rules the torque terms (`3.0 * u` and `0.001 * u**2`) are computed in float32 before they
//! meet the float64 state. We do the same, so trajectories match Gymnasium to rounding
//! (checked against a fixture made by Gymnasium itself).

use rand::Rng;
use rand::RngExt;
use std::f64::consts::PI;

/// Gravity (Gymnasium's default `g`; never 9.81).
pub const G: f64 = 10.0;
/// Step length in seconds.
pub const DT: f64 = 0.05;
/// Bound of the stored angular velocity.
pub const MAX_SPEED: f64 = 8.0;
/// Bound of the applied torque (the action space is `[-2, 2]`).
pub const MAX_TORQUE: f64 = 2.0;
/// Steps per episode (the `TimeLimit` that `gym.make` adds).
pub const EPISODE_STEPS: usize = 200;

/// Gymnasium's `Pendulum-v1`: state (θ, θ̇), θ = 0 upright, θ never wrapped in the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
}

/// `((x + π) mod 2π) − π` with Python's floor modulo, so the result lies in `[−π, π)` also for
/// x < −π (Rust's `%` keeps the dividend's sign and would not).
pub fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// A pendulum in the given state (no range check: any state is a valid start).
    pub fn from_state(theta: f64, theta_dot: f64) -> Pendulum {
        Pendulum { theta, theta_dot }
    }

    /// Gymnasium's reset: a fresh state θ ~ U(−π, π), θ̇ ~ U(−1, 1) (θ drawn first); returns its
    /// observation.
    pub fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> [f64; 3] {
        self.theta = rng.random_range(-PI..PI);
        self.theta_dot = rng.random_range(-1.0..1.0);
        self.observation()
    }

    /// The state (θ, θ̇).
    pub fn state(&self) -> (f64, f64) {
        (self.theta, self.theta_dot)
    }

    /// The observation of the current state: cos θ, sin θ, θ̇ (Gymnasium rounds it to float32;
    /// we keep f64 and let the agent round).
    pub fn observation(&self) -> [f64; 3] {
        [self.theta.cos(), self.theta.sin(), self.theta_dot]
    }

    /// One step with the given torque (clipped to ±2 after rounding to float32, as Gymnasium
    /// does); returns the observation of the new state and the reward, which is computed from
    /// the state before the step.
    pub fn step(&mut self, torque: f64) -> ([f64; 3], f64) {
        let u = (torque as f32).clamp(-MAX_TORQUE as f32, MAX_TORQUE as f32);
        let (th, thdot) = (self.theta, self.theta_dot);
        let torque_cost = f64::from(0.001f32 * (u * u));
        let cost = angle_normalize(th).powi(2) + 0.1 * thdot * thdot + torque_cost;
        // 3g/(2l) = 15 exactly with g = 10, l = 1; 3/(m l²) = 3, applied in float32.
        let accel = 3.0 * G / 2.0 * th.sin() + f64::from(3.0f32 * u);
        let new_thdot = (thdot + accel * DT).clamp(-MAX_SPEED, MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        (self.observation(), -cost)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn angle_normalize_uses_floor_modulo() {
        assert!((angle_normalize(-3.5) - (-3.5 + 2.0 * PI)).abs() < 1e-15);
        assert!((angle_normalize(4.0) - (4.0 - 2.0 * PI)).abs() < 1e-15);
        assert_eq!(angle_normalize(PI), -PI);
        assert_eq!(angle_normalize(0.5), 0.5);
    }

    #[test]
    fn reset_draws_in_gymnasium_ranges() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut max_abs = (0.0f64, 0.0f64);
        let mut p = Pendulum::from_state(0.0, 0.0);
        for _ in 0..2000 {
            let obs = p.reset(&mut rng);
            let (th, thd) = p.state();
            assert_eq!(obs, p.observation());
            assert!((-PI..PI).contains(&th) && (-1.0..1.0).contains(&thd));
            max_abs = (max_abs.0.max(th.abs()), max_abs.1.max(thd.abs()));
        }
        // the draws fill the ranges, not just a corner of them
        assert!(max_abs.0 > 3.0 && max_abs.1 > 0.95, "{max_abs:?}");
    }

    #[test]
    fn reward_is_bounded_and_upright_rest_is_free() {
        let mut p = Pendulum::from_state(0.0, 0.0);
        let (obs, r) = p.step(0.0);
        assert_eq!(r, 0.0);
        assert_eq!(obs, [1.0, 0.0, 0.0]);
        let mut worst = Pendulum::from_state(-PI, 8.0);
        let (_, r) = worst.step(5.0);
        // the torque term is computed in float32: 0.001f32 · 4 ≈ 0.004 + 1.9e-10
        let floor = -(PI * PI + 0.1 * 64.0 + 0.001 * 4.0);
        assert!((r - floor).abs() < 1e-9, "{r} vs {floor}");
        assert_ne!(
            r, floor,
            "the torque cost is rounded as Gymnasium rounds it"
        );
    }
}
