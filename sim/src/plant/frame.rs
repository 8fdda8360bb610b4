//! The arm's configuration-dependent terms, held over a control tick.

use control::{ArmModel, ArmTerms, JointTrig, Vec2};
use nalgebra::Matrix2;

/// The arm's configuration-dependent terms, held over a tick as MuJoCo holds its mass matrix
/// over a step: taken where the joints will be half a tick on, so that J Δq is the tool's
/// displacement to second order at the tick's end (the joints turn by ~1e-4 rad in a tick at
/// tracking speed; D⁻¹, J and C move by parts in 10⁴ within it). The tick's end state and
/// its terms are the arm's own, not the frame's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct TickFrame {
    /// Joint angles the tool's displacement within the tick is measured from (where the tick's
    /// contact candidates were found), rad.
    pub(super) q: Vec2,
    /// D(q)⁻¹.
    pub(super) inertia_inv: Matrix2<f64>,
    /// J(q).
    pub(super) jacobian: Matrix2<f64>,
    /// m₂ l₁ l_c2 sin q₂: C(q, q̇) for any q̇ (2.4).
    coriolis_h: f64,
    /// The tool centre's displacement at `q` from where the tick's contact candidates were
    /// found, m: zero where they were found at the tick's start; set by the plant where it
    /// holds them from an earlier tick.
    pub(super) disp0: Vec2,
}

/// The inverse of a 2×2 matrix by one division (nalgebra's takes four), zero if singular.
#[inline]
fn inverse(m: &Matrix2<f64>) -> Matrix2<f64> {
    let det = m.m11 * m.m22 - m.m21 * m.m12;
    if det == 0.0 {
        return Matrix2::zeros();
    }
    Matrix2::new(m.m22, -m.m12, -m.m21, m.m11) * (1.0 / det)
}

impl TickFrame {
    /// The frame of the arm's terms `terms` (at the angles whose sines and cosines are `trig`),
    /// displacements measured from joint angles `q`.
    #[inline]
    pub(super) fn at(model: &ArmModel, trig: &JointTrig, terms: &ArmTerms, q: Vec2) -> Self {
        Self {
            q,
            inertia_inv: inverse(&terms.inertia),
            jacobian: terms.jacobian,
            coriolis_h: model.coriolis_factor_at(trig),
            disp0: Vec2::zeros(),
        }
    }

    /// The frame of a tick of `tick_secs` that starts at joint angles `q` (sines and cosines
    /// `trig`) and velocities `qd`: its terms half a tick on, by angle sums.
    #[inline]
    pub(super) fn midpoint(
        model: &ArmModel,
        trig: &JointTrig,
        q: Vec2,
        qd: Vec2,
        tick_secs: f64,
    ) -> Self {
        let half = qd * (0.5 * tick_secs);
        let q_mid = q + half;
        let trig_mid = trig.advanced(&[q_mid.x, q_mid.y], &[half.x, half.y]);
        let terms = model.terms_at(&trig_mid, &[qd.x, qd.y]);
        Self::at(model, &trig_mid, &terms, q)
    }

    /// C(q, q̇) of (2.4) at the frame's angles and velocities `qd`.
    pub(super) fn coriolis(&self, qd: &Vec2) -> Matrix2<f64> {
        let h = self.coriolis_h;
        Matrix2::new(-h * qd.y, -h * (qd.x + qd.y), h * qd.x, 0.0)
    }
}
