//! Trapezoidal and triangular point-to-point profiles (Section 2.2).

use crate::math::sqrt;

/// One sample of a scalar profile: position, velocity, acceleration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrapezoidSample {
    /// Position along the profile (its unit).
    pub pos: f64,
    /// Velocity (unit/s).
    pub vel: f64,
    /// Acceleration (unit/s²).
    pub acc: f64,
}

/// A rest-to-rest trapezoidal velocity profile from 0 to `distance`; it degenerates to a
/// triangle when the distance is too short to reach `vel_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trapezoid {
    distance: f64,
    vel_peak: f64,
    acc: f64,
    t_acc: f64,
    t_flat: f64,
}

impl Trapezoid {
    /// A profile over `distance` (may be negative) with limits `vel_max > 0`, `acc_max > 0`.
    pub fn new(distance: f64, vel_max: f64, acc_max: f64) -> Self {
        let d = distance.abs();
        let (vel_max, acc_max) = (vel_max.abs().max(1e-12), acc_max.abs().max(1e-12));
        let (vel_peak, t_acc, t_flat) = if d * acc_max < vel_max * vel_max {
            // Triangle: accelerate to the midpoint, decelerate to the end.
            let vp = sqrt(d * acc_max);
            (vp, vp / acc_max, 0.0)
        } else {
            (vel_max, vel_max / acc_max, d / vel_max - vel_max / acc_max)
        };
        Self {
            distance,
            vel_peak,
            acc: acc_max,
            t_acc,
            t_flat,
        }
    }

    /// Total duration, s.
    pub fn duration_secs(&self) -> f64 {
        2.0 * self.t_acc + self.t_flat
    }

    /// The profile at time `t_secs` from its start (clamped to its ends).
    pub fn sample(&self, t_secs: f64) -> TrapezoidSample {
        let s = if self.distance < 0.0 { -1.0 } else { 1.0 };
        let t = t_secs.max(0.0);
        let (a, v, p) = (self.acc, self.vel_peak, self.t_acc);
        let out = if t < p {
            TrapezoidSample {
                pos: 0.5 * a * t * t,
                vel: a * t,
                acc: a,
            }
        } else if t < p + self.t_flat {
            TrapezoidSample {
                pos: 0.5 * a * p * p + v * (t - p),
                vel: v,
                acc: 0.0,
            }
        } else if t < self.duration_secs() {
            let td = self.duration_secs() - t;
            TrapezoidSample {
                pos: self.distance.abs() - 0.5 * a * td * td,
                vel: a * td,
                acc: -a,
            }
        } else {
            TrapezoidSample {
                pos: self.distance.abs(),
                vel: 0.0,
                acc: 0.0,
            }
        };
        TrapezoidSample {
            pos: s * out.pos,
            vel: s * out.vel,
            acc: s * out.acc,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_its_end_with_continuous_position() {
        for &(d, v, a) in &[(1.0, 0.5, 1.0), (-0.2, 1.0, 1.0), (0.01, 1.0, 2.0)] {
            let tr = Trapezoid::new(d, v, a);
            let n = 10_000;
            let mut prev = tr.sample(0.0);
            for k in 1..=n {
                let s = tr.sample(tr.duration_secs() * k as f64 / n as f64);
                assert!((s.pos - prev.pos).abs() < 1e-3 * d.abs() + 1e-9);
                assert!(s.vel.abs() <= v + 1e-12);
                prev = s;
            }
            assert!((prev.pos - d).abs() < 1e-12);
            assert_eq!(prev.vel, 0.0);
        }
    }
}
