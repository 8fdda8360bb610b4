//! The contact-loss reaction of `[recovery]` (beyond the thesis): when to start the search,
//! the search itself, and the re-acquisition of the surface.

use super::{Measurement, RecoveryState, Supervisor};
use crate::math::{sgn, sqrt};
use crate::model::ArmModel;
use crate::phase::StopReason;
use crate::telemetry::Telemetry;
use crate::types::Vec2;

impl Supervisor {
    /// Hybrid velocity/force control along the contour, (2.35)-(2.46), with the contact-loss
    /// reaction of `[recovery]` when it is enabled.
    ///
    /// The reaction starts when the force has been below the contact-lost level for the set
    /// delay *and* the tool has moved the set depth along the estimated normal past where it
    /// last touched: the surface is not where it was. A bounce off the surface (after first
    /// contact, on a bump) moves the tool away from it and never starts it. Below the
    /// contact-lost level for the delay the force integral may push but not pull
    /// ([`crate::hybrid::HybridController::release_pull`]).
    pub(super) fn track(&mut self, m: &Measurement, tel: &mut Telemetry) -> Vec2 {
        let rc = self.si.recovery;
        if !rc.enabled {
            self.recovery = RecoveryState::default();
            return self.hybrid_track(m, tel);
        }
        let force = m.force.norm();
        let tip = m.terms.tip;
        let r = &mut self.recovery;
        if r.searching {
            if force > self.si.contact_threshold_n {
                // Contact again: θ_n from (2.47), integrals and observer restarted, and v_c
                // ramps back from the search's tangent speed.
                *r = RecoveryState {
                    last_contact_tip: tip,
                    ..RecoveryState::default()
                };
                self.normal.initialise(&m.force);
                let lambda = ArmModel::task_inertia_from(&m.terms)
                    .unwrap_or_else(nalgebra::Matrix2::identity);
                self.hybrid.reset(&lambda, &m.xd);
                self.v_c_now =
                    sgn(self.si.v_c_m_s) * rc.tangent_speed_m_s.min(self.si.v_c_m_s.abs());
                return self.hybrid_track(m, tel);
            }
            r.search_s += self.dt_secs;
            let searched_m = (tip - r.search_start_tip).norm();
            // Give up at the set distance, or when the search has taken three times as long
            // as that distance needs at the search's normal speed.
            let timeout_s = 3.0 * rc.give_up_m / rc.normal_speed_m_s.max(1e-4);
            if searched_m >= rc.give_up_m || r.search_s >= timeout_s {
                self.fail(StopReason::ContactLost {
                    searched_mm: searched_m * 1e3,
                });
                return self.brake(m);
            }
            return self.search(m, tel);
        }
        if force > self.si.contact_lost_n {
            r.lost_s = 0.0;
            r.last_contact_tip = tip;
        } else {
            r.lost_s += self.dt_secs;
            let depth_m = (tip - r.last_contact_tip).dot(&self.normal.normal());
            if r.lost_s >= rc.delay_s && depth_m >= rc.depth_m {
                r.searching = true;
                r.search_start_tip = tip;
                return self.search(m, tel);
            }
            // Off the surface for the loss delay, the force integral's pull is let go: wound
            // up against a force above the reference (two walls pressed in an inside corner),
            // it would hold the tool away from the surface that turns away at the next outside
            // corner until it had unwound (1.4 s at K_f 0.9 from -13 N), with the joints stuck
            // in stiction. Shorter losses (a bounce, the fillet meeting the arc) keep it.
            if r.lost_s >= rc.delay_s {
                self.hybrid.release_pull();
            }
        }
        self.hybrid_track(m, tel)
    }

    /// The contact-loss search: the tool slows to the search's tangent speed and moves along
    /// the estimated normal toward the workpiece, while θ_n turns toward the direction of
    /// travel, the way the surface turns at an outside corner; velocity control with the
    /// observer, force bounded.
    fn search(&mut self, m: &Measurement, tel: &mut Telemetry) -> Vec2 {
        let rc = self.si.recovery;
        let dir = sgn(self.si.v_c_m_s);
        self.normal.turn(-dir * rc.turn_rate_rad_s * self.dt_secs);
        let theta = self.normal.theta_n_rad();
        let (s, c) = libm::sincos(theta);
        let (n, t) = (Vec2::new(c, s), Vec2::new(-s, c));
        let v_t = dir * rc.tangent_speed_m_s.min(self.si.v_c_m_s.abs());
        let v_ref = t * v_t + n * rc.normal_speed_m_s;
        let Some(lambda) = ArmModel::task_inertia_from(&m.terms) else {
            self.fail(StopReason::Singular);
            return self.brake(m);
        };
        let f = self
            .hybrid
            .search_step(&lambda, &m.xd, &v_ref, rc.force_limit_n);
        self.v_c_now = v_t;
        tel.theta_n_rad = theta;
        tel.estimator_updating = false;
        tel.in_contact = false;
        tel.recovering = true;
        tel.v_c_m_s = v_t;
        tel.force_normal_n = n.dot(&m.force);
        tel.force_tangent_n = t.dot(&m.force);
        tel.f_n_n = n.dot(&f);
        tel.f_t_n = t.dot(&f);
        tel.v_ref_x_m_s = v_ref.x;
        tel.v_ref_y_m_s = v_ref.y;
        tel.tangent_velocity_m_s = t.dot(&m.xd);
        let e = v_ref - m.xd;
        tel.velocity_error_m_s = sqrt(e.x * e.x + e.y * e.y);
        m.terms.jacobian.transpose() * f
    }
}
