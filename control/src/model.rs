//! Rigid-body model of the planar elbow manipulator, (2.3), (2.4), (2.17), (2.28)-(2.31).

use crate::math::{cos, sin};
use crate::types::Vec2;
use nalgebra::Matrix2;

/// Inertial and kinematic parameters of the two-link arm (Table 3.1), SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmModel {
    /// Mass of link 1, kg (18.94).
    pub m1: f64,
    /// Mass of link 2, kg (3.51).
    pub m2: f64,
    /// Length of link 1, m (0.4).
    pub l1: f64,
    /// Length of link 2, m (0.37).
    pub l2: f64,
    /// Joint-1-to-centre-of-mass distance of link 1, m (0.2737).
    pub lc1: f64,
    /// Joint-2-to-centre-of-mass distance of link 2, m (0.1691).
    pub lc2: f64,
    /// Moment of inertia of link 1, kg m² (0.67).
    pub i1: f64,
    /// Moment of inertia of link 2, kg m² (0.07).
    pub i2: f64,
    /// Rotor inertia of the shoulder motor, kg m² (0.167).
    pub j1: f64,
    /// Rotor inertia of the elbow motor, kg m² (0.019).
    pub j2: f64,
}

impl Default for ArmModel {
    /// Table 3.1 of the thesis.
    fn default() -> Self {
        Self {
            m1: 18.94,
            m2: 3.51,
            l1: 0.4,
            l2: 0.37,
            lc1: 0.2737,
            lc2: 0.1691,
            i1: 0.67,
            i2: 0.07,
            j1: 0.167,
            j2: 0.019,
        }
    }
}

/// Everything the plant needs from the model at one state, computed with one pass of trig.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmTerms {
    /// Inertia matrix D(q).
    pub inertia: Matrix2<f64>,
    /// Coriolis matrix C(q, q̇).
    pub coriolis: Matrix2<f64>,
    /// Jacobian J(q).
    pub jacobian: Matrix2<f64>,
    /// J̇(q, q̇).
    pub jacobian_dot: Matrix2<f64>,
    /// Tip position, m.
    pub tip: Vec2,
}

/// Sines and cosines of the two joint angles.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointTrig {
    /// sin q1.
    pub s1: f64,
    /// cos q1.
    pub c1: f64,
    /// sin q2.
    pub s2: f64,
    /// cos q2.
    pub c2: f64,
}

/// Largest angle step [`JointTrig::advanced`] takes by the angle-sum formulas, rad: there the
/// series below are exact to well under an ulp (the first term left out, δ⁷/5040, is 2e-18).
const ANGLE_SUM_MAX_RAD: f64 = 1e-2;

impl JointTrig {
    /// From the joint angles, rad (one `sincos` each).
    #[inline]
    pub fn of(q: &[f64; 2]) -> Self {
        let (s1, c1) = libm::sincos(q[0]);
        let (s2, c2) = libm::sincos(q[1]);
        Self { s1, c1, s2, c2 }
    }

    /// At the angles `q` (rad) reached by steps `dq` from the angles of `self`: by the
    /// angle-sum formulas with sin δ and cos δ from their series when both steps are small
    /// (a few multiplications instead of two `sincos`; equal to [`JointTrig::of`] within a few
    /// ulp per step), else from `q` directly.
    #[inline]
    pub fn advanced(&self, q: &[f64; 2], dq: &[f64; 2]) -> Self {
        if dq[0].abs() > ANGLE_SUM_MAX_RAD || dq[1].abs() > ANGLE_SUM_MAX_RAD {
            return Self::of(q);
        }
        let rot = |s: f64, c: f64, d: f64| {
            let d2 = d * d;
            // The series' coefficients as products: a division each would cost more than the
            // rest of the series.
            let sin_d = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
            // cos δ − 1, kept apart so that the sum loses nothing to rounding.
            let cos_d_m1 = -d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
            (
                s + (s * cos_d_m1 + c * sin_d),
                c + (c * cos_d_m1 - s * sin_d),
            )
        };
        let (s1, c1) = rot(self.s1, self.c1, dq[0]);
        let (s2, c2) = rot(self.s2, self.c2, dq[1]);
        Self { s1, c1, s2, c2 }
    }
}

impl ArmModel {
    /// D, C, J, J̇ and the tip at `(q, q̇)` in one go (one `sincos` per joint).
    #[inline]
    pub fn terms(&self, q: &[f64; 2], qd: &[f64; 2]) -> ArmTerms {
        self.terms_at(&JointTrig::of(q), qd)
    }

    /// [`ArmModel::terms`] from the sines and cosines of the joint angles.
    #[inline]
    pub fn terms_at(&self, trig: &JointTrig, qd: &[f64; 2]) -> ArmTerms {
        let JointTrig { s1, c1, s2, c2 } = *trig;
        let s12 = s1 * c2 + c1 * s2;
        let c12 = c1 * c2 - s1 * s2;
        let h = self.coriolis_factor_at(trig);
        let w12 = qd[0] + qd[1];
        ArmTerms {
            inertia: self.inertia_at_cos_q2(c2),
            coriolis: Matrix2::new(-h * qd[1], -h * w12, h * qd[0], 0.0),
            jacobian: Matrix2::new(
                -self.l1 * s1 - self.l2 * s12,
                -self.l2 * s12,
                self.l1 * c1 + self.l2 * c12,
                self.l2 * c12,
            ),
            jacobian_dot: Matrix2::new(
                -self.l1 * c1 * qd[0] - self.l2 * c12 * w12,
                -self.l2 * c12 * w12,
                -self.l1 * s1 * qd[0] - self.l2 * s12 * w12,
                -self.l2 * s12 * w12,
            ),
            tip: Vec2::new(self.l1 * c1 + self.l2 * c12, self.l1 * s1 + self.l2 * s12),
        }
    }

    /// h = m₂ l₁ l_c2 sin q₂, the factor of the Coriolis matrix (2.4):
    /// C(q, q̇) = h [[-q̇₂, -(q̇₁ + q̇₂)], [q̇₁, 0]].
    #[inline]
    pub fn coriolis_factor_at(&self, trig: &JointTrig) -> f64 {
        self.m2 * self.l1 * self.lc2 * trig.s2
    }

    /// The model with a point mass `mass_kg` added at the tool tip (distance `l2` from the
    /// elbow), as the real arm carries its tool and sensor.
    pub fn with_tip_mass(&self, mass_kg: f64) -> Self {
        let m2 = self.m2 + mass_kg;
        let lc2 = (self.m2 * self.lc2 + mass_kg * self.l2) / m2;
        // Parallel-axis shift of link 2's own inertia and of the point mass to the new centre.
        let i2 = self.i2
            + self.m2 * (self.lc2 - lc2) * (self.lc2 - lc2)
            + mass_kg * (self.l2 - lc2) * (self.l2 - lc2);
        Self {
            m2,
            lc2,
            i2,
            ..*self
        }
    }

    /// Inertia matrix D(q), (2.3), including rotor inertias.
    pub fn inertia(&self, q: &[f64; 2]) -> Matrix2<f64> {
        self.inertia_at_cos_q2(cos(q[1]))
    }

    /// D(q) of (2.3) given cos q2 (it depends on q only through it).
    fn inertia_at_cos_q2(&self, c2: f64) -> Matrix2<f64> {
        let d11 = self.m1 * self.lc1 * self.lc1
            + self.m2 * (self.l1 * self.l1 + self.lc2 * self.lc2 + 2.0 * self.l1 * self.lc2 * c2)
            + self.i1
            + self.i2
            + self.j1;
        let d12 = self.m2 * (self.lc2 * self.lc2 + self.l1 * self.lc2 * c2) + self.i2;
        let d22 = self.m2 * self.lc2 * self.lc2 + self.i2 + self.j2;
        Matrix2::new(d11, d12, d12, d22)
    }

    /// Centrifugal and Coriolis matrix C(q, q̇), (2.4).
    pub fn coriolis(&self, q: &[f64; 2], qd: &[f64; 2]) -> Matrix2<f64> {
        let h = self.m2 * self.l1 * self.lc2 * sin(q[1]);
        Matrix2::new(-h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], 0.0)
    }

    /// Tool-tip position by forward kinematics (2.28)-(2.29), m.
    pub fn tip(&self, q: &[f64; 2]) -> Vec2 {
        let q12 = q[0] + q[1];
        Vec2::new(
            self.l1 * cos(q[0]) + self.l2 * cos(q12),
            self.l1 * sin(q[0]) + self.l2 * sin(q12),
        )
    }

    /// Jacobian J(q), (2.31) with the erratum corrected (`-l1 sin q1 - l2 sin(q1+q2)`).
    pub fn jacobian(&self, q: &[f64; 2]) -> Matrix2<f64> {
        let (s1, c1) = (sin(q[0]), cos(q[0]));
        let q12 = q[0] + q[1];
        let (s12, c12) = (sin(q12), cos(q12));
        Matrix2::new(
            -self.l1 * s1 - self.l2 * s12,
            -self.l2 * s12,
            self.l1 * c1 + self.l2 * c12,
            self.l2 * c12,
        )
    }

    /// Time derivative of the Jacobian, J̇(q, q̇).
    pub fn jacobian_dot(&self, q: &[f64; 2], qd: &[f64; 2]) -> Matrix2<f64> {
        let (s1, c1) = (sin(q[0]), cos(q[0]));
        let q12 = q[0] + q[1];
        let (s12, c12) = (sin(q12), cos(q12));
        let w12 = qd[0] + qd[1];
        Matrix2::new(
            -self.l1 * c1 * qd[0] - self.l2 * c12 * w12,
            -self.l2 * c12 * w12,
            -self.l1 * s1 * qd[0] - self.l2 * s12 * w12,
            -self.l2 * s12 * w12,
        )
    }

    /// Λ = (J D⁻¹ Jᵀ)⁻¹ (2.17) from already computed terms; `None` at a singularity.
    pub fn task_inertia_from(terms: &ArmTerms) -> Option<Matrix2<f64>> {
        let d_inv = terms.inertia.try_inverse()?;
        (terms.jacobian * d_inv * terms.jacobian.transpose()).try_inverse()
    }

    /// Operational-space inertia Λ(q) = (J D⁻¹ Jᵀ)⁻¹, (2.17); `None` at a singularity.
    pub fn task_inertia(&self, q: &[f64; 2]) -> Option<Matrix2<f64>> {
        let j = self.jacobian(q);
        let d_inv = self.inertia(q).try_inverse()?;
        (j * d_inv * j.transpose()).try_inverse()
    }

    /// Inverse kinematics, elbow-up/down chosen by `elbow_sign` (+1: q2 > 0). `None` out of reach.
    pub fn inverse_kinematics(&self, tip: &Vec2, elbow_sign: f64) -> Option<[f64; 2]> {
        let r2 = tip.x * tip.x + tip.y * tip.y;
        let c2 = (r2 - self.l1 * self.l1 - self.l2 * self.l2) / (2.0 * self.l1 * self.l2);
        if !(-1.0..=1.0).contains(&c2) {
            return None;
        }
        let s2 = elbow_sign.signum() * crate::math::sqrt(1.0 - c2 * c2);
        let q2 = crate::math::atan2(s2, c2);
        let q1 = crate::math::atan2(tip.y, tip.x)
            - crate::math::atan2(self.l2 * s2, self.l1 + self.l2 * c2);
        Some([q1, q2])
    }

    /// Largest distance of the tip from the base, m.
    pub fn reach_max(&self) -> f64 {
        self.l1 + self.l2
    }

    /// Smallest distance of the tip from the base, m.
    pub fn reach_min(&self) -> f64 {
        (self.l1 - self.l2).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three steps by the angle-sum formulas land within a few ulp of `sincos` of the angles
    /// reached, and 64 (the plant's ticks between exact evaluations) within 4e-14, for steps up
    /// to the limit and angles all around; beyond the limit the angles are evaluated directly.
    #[test]
    fn advanced_trig_matches_sincos() {
        // The largest difference from `sincos` after `steps` angle-sum steps of the `i`-th
        // step size from `q0`.
        let drift = |i: u32, q0: [f64; 2], steps: usize| {
            let dq = [
                ANGLE_SUM_MAX_RAD * (f64::from(i % 37) / 18.0 - 1.0),
                -ANGLE_SUM_MAX_RAD * (f64::from(i % 11) / 5.0 - 1.0),
            ];
            let mut q = q0;
            let mut trig = JointTrig::of(&q0);
            for _ in 0..steps {
                q = [q[0] + dq[0], q[1] + dq[1]];
                trig = trig.advanced(&q, &dq);
            }
            let exact = JointTrig::of(&q);
            [
                (trig.s1, exact.s1),
                (trig.c1, exact.c1),
                (trig.s2, exact.s2),
                (trig.c2, exact.c2),
            ]
            .iter()
            .fold(0.0f64, |w, (a, b)| w.max(libm::fabs(a - b)))
        };
        let worst = (0..2000)
            .map(|i| {
                let q0 = [
                    -7.0 + 14.0 * f64::from(i) / 1999.0,
                    3.0 - 0.003 * f64::from(i),
                ];
                drift(i, q0, 3)
            })
            .fold(0.0f64, f64::max);
        // An ulp of a value near 1 is 2.2e-16; the rounding of q itself adds about that.
        assert!(worst < 2e-15, "worst difference {worst:e}");
        let worst_64 = (0..500)
            .map(|i| {
                let q0 = [-7.0 + 0.028 * f64::from(i), 3.0 - 0.012 * f64::from(i)];
                drift(i, q0, 64)
            })
            .fold(0.0f64, f64::max);
        assert!(
            worst_64 < 4e-14,
            "worst difference after 64 steps {worst_64:e}"
        );
        let far = JointTrig::of(&[0.0, 0.0]).advanced(&[0.5, -0.5], &[0.5, -0.5]);
        assert_eq!(far, JointTrig::of(&[0.5, -0.5]));
    }

    #[test]
    fn inertia_is_symmetric_positive_definite_over_the_workspace() {
        let m = ArmModel::default();
        for i in 0..64 {
            let q2 = -3.1 + 6.2 * (i as f64) / 63.0;
            let d = m.inertia(&[0.3, q2]);
            assert_eq!(d[(0, 1)], d[(1, 0)]);
            assert!(d[(0, 0)] > 0.0);
            assert!(d.determinant() > 0.0, "det {} at q2 {q2}", d.determinant());
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = ArmModel::default();
        let h = 1e-7;
        for &(a, b) in &[(0.3, 1.2), (-1.0, 2.0), (2.0, -0.7), (1.1, 0.4)] {
            let j = m.jacobian(&[a, b]);
            let base = m.tip(&[a, b]);
            let d1 = (m.tip(&[a + h, b]) - base) / h;
            let d2 = (m.tip(&[a, b + h]) - base) / h;
            for r in 0..2 {
                assert!((j[(r, 0)] - d1[r]).abs() < 1e-6);
                assert!((j[(r, 1)] - d2[r]).abs() < 1e-6);
            }
            let qd = [0.7, -0.3];
            let jd = m.jacobian_dot(&[a, b], &qd);
            let jn = m.jacobian(&[a + h * qd[0], b + h * qd[1]]);
            let fd = (jn - j) / h;
            assert!((jd - fd).abs().max() < 1e-5);
        }
    }

    #[test]
    fn combined_terms_match_the_separate_functions() {
        let m = ArmModel::default();
        let (q, qd) = ([0.4, 1.9], [0.3, -0.8]);
        let t = m.terms(&q, &qd);
        assert!((t.inertia - m.inertia(&q)).abs().max() < 1e-12);
        assert!((t.coriolis - m.coriolis(&q, &qd)).abs().max() < 1e-12);
        assert!((t.jacobian - m.jacobian(&q)).abs().max() < 1e-12);
        assert!((t.jacobian_dot - m.jacobian_dot(&q, &qd)).abs().max() < 1e-12);
        assert!((t.tip - m.tip(&q)).norm() < 1e-12);
    }

    #[test]
    fn inverse_kinematics_round_trips() {
        let m = ArmModel::default();
        let tip = Vec2::new(0.1, 0.5);
        let q = m.inverse_kinematics(&tip, 1.0).unwrap();
        assert!((m.tip(&q) - tip).norm() < 1e-12);
        assert!(m.inverse_kinematics(&Vec2::new(0.9, 0.0), 1.0).is_none());
    }

    #[test]
    fn tip_mass_keeps_link_two_mass_moment() {
        let m = ArmModel::default();
        let t = m.with_tip_mass(0.5);
        assert!((t.m2 * t.lc2 - (m.m2 * m.lc2 + 0.5 * m.l2)).abs() < 1e-12);
    }
}
