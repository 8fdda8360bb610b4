//! Joint friction: a Stribeck curve when sliding, Karnopp's stick band when still.

use crate::rig_params::FrictionParams;
use control::Vec2;
use control::math::{exp, sgn};
use nalgebra::Matrix2;

/// Karnopp friction for two coupled joints: a joint inside the stick band stays stuck while
/// the torque needed to hold it is within its breakaway torque. Takes the inverse inertia
/// `minv`, the net torque without friction `tau_net`, the joint velocities `qd` and
/// 1 / `fp.stribeck_rad_s`; returns the joint accelerations, the friction torques and which
/// joints stick.
#[inline]
pub(super) fn karnopp(
    fp: &FrictionParams,
    minv: &Matrix2<f64>,
    tau_net: &Vec2,
    qd: &Vec2,
    inv_stribeck_s_rad: f64,
) -> (Vec2, Vec2, [bool; 2]) {
    // Stribeck curve: static at rest, falling to Coulomb over v_s (Gaussian shape).
    let kinetic = |i: usize, v: f64| {
        let dv = v * inv_stribeck_s_rad;
        sgn(v) * (fp.coulomb_nm[i] + (fp.static_nm[i] - fp.coulomb_nm[i]) * exp(-dv * dv))
            + fp.viscous_nm_s_rad[i] * v
    };
    let mut stuck = [
        qd.x.abs() < fp.stick_band_rad_s,
        qd.y.abs() < fp.stick_band_rad_s,
    ];
    let mut tau_f = Vec2::zeros();
    for i in 0..2 {
        if !stuck[i] {
            tau_f[i] = kinetic(i, qd[i]);
        }
    }
    if stuck[0] && stuck[1] {
        for i in 0..2 {
            if tau_net[i].abs() > fp.static_nm[i] {
                stuck[i] = false;
                tau_f[i] = fp.static_nm[i] * sgn(tau_net[i]);
            }
        }
        if stuck[0] && stuck[1] {
            return (Vec2::zeros(), *tau_net, stuck);
        }
    }
    for i in 0..2 {
        let jn = 1 - i;
        if stuck[i] && !stuck[jn] {
            let hold = tau_net[i] + minv[(i, jn)] / minv[(i, i)] * (tau_net[jn] - tau_f[jn]);
            if hold.abs() <= fp.static_nm[i] {
                tau_f[i] = hold;
            } else {
                stuck[i] = false;
                tau_f[i] = fp.static_nm[i] * sgn(hold);
            }
        }
    }
    let mut qdd = minv * (tau_net - tau_f);
    for i in 0..2 {
        if stuck[i] {
            qdd[i] = 0.0;
        }
    }
    (qdd, tau_f, stuck)
}
