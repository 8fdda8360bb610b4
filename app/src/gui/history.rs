//! The recorded signals behind the plots, with min/max decimation for drawing.

use crate::rt::Sample;
use std::collections::VecDeque;

/// Plotted signals of one tick (f32 to keep a 120 s history small).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    /// Simulated time, s.
    pub t: f64,
    /// Measured normal force, N.
    pub force_n: f32,
    /// Normal force reference, N.
    pub f_ref_n: f32,
    /// Tangent velocity, mm/s.
    pub vel_mm_s: f32,
    /// Ramped velocity command, mm/s.
    pub v_c_mm_s: f32,
    /// Estimated normal angle, deg.
    pub theta_deg: f32,
    /// True normal angle, deg.
    pub theta_true_deg: f32,
    /// Tangent disturbance estimate, N.
    pub dis_n: f32,
    /// Shoulder torque, N m.
    pub tau1: f32,
    /// Elbow torque, N m.
    pub tau2: f32,
}

/// A bounded history of [`Row`]s.
pub struct History {
    rows: VecDeque<Row>,
    cap: usize,
}

impl History {
    /// Keeps at most `cap` rows (the allocation happens once, here).
    pub fn new(cap: usize) -> Self {
        Self {
            rows: VecDeque::with_capacity(cap),
            cap,
        }
    }

    /// Appends a sample, dropping the oldest row when full.
    pub fn push(&mut self, s: &Sample) {
        if self.rows.len() == self.cap {
            self.rows.pop_front();
        }
        let t = &s.tel;
        self.rows.push_back(Row {
            t: t.time_s,
            force_n: t.force_normal_n as f32,
            f_ref_n: t.f_ref_n as f32,
            vel_mm_s: (t.tangent_velocity_m_s * 1e3) as f32,
            v_c_mm_s: (t.v_c_m_s * 1e3) as f32,
            theta_deg: t.theta_n_rad.to_degrees() as f32,
            theta_true_deg: s.truth.normal_rad.to_degrees() as f32,
            dis_n: t.tangent_disturbance_n as f32,
            tau1: t.tau1_nm as f32,
            tau2: t.tau2_nm as f32,
        });
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.rows.clear();
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Time of the newest row.
    pub fn latest_t(&self) -> Option<f64> {
        self.rows.back().map(|r| r.t)
    }

    /// The signal `f` over `[t0, t1]`, decimated to at most `2 * buckets` points by keeping
    /// each bucket's minimum and maximum (so spikes survive), as plot points.
    pub fn decimated(
        &self,
        t0: f64,
        t1: f64,
        buckets: usize,
        f: impl Fn(&Row) -> f32,
    ) -> Vec<[f64; 2]> {
        let start = self.rows.partition_point(|r| r.t < t0);
        let end = self.rows.partition_point(|r| r.t <= t1);
        let n = end.saturating_sub(start);
        let buckets = buckets.max(1);
        let mut out = Vec::with_capacity((2 * buckets).min(n));
        if n <= 2 * buckets {
            out.extend(self.rows.range(start..end).map(|r| [r.t, f64::from(f(r))]));
            return out;
        }
        let per = n.div_ceil(buckets);
        let mut i = start;
        while i < end {
            let j = (i + per).min(end);
            let (mut lo, mut hi) = ((0usize, f32::INFINITY), (0usize, f32::NEG_INFINITY));
            for k in i..j {
                let v = f(&self.rows[k]);
                if v < lo.1 {
                    lo = (k, v);
                }
                if v > hi.1 {
                    hi = (k, v);
                }
            }
            let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
            out.push([self.rows[a.0].t, f64::from(a.1)]);
            if b.0 != a.0 {
                out.push([self.rows[b.0].t, f64::from(b.1)]);
            }
            i = j;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_spikes_and_bounds_points() {
        let mut h = History::new(100_000);
        for k in 0..60_000u64 {
            let mut s = Sample::default();
            s.tel.time_s = k as f64 * 1e-3;
            s.tel.force_normal_n = if k == 31_337 { 99.0 } else { 10.0 };
            h.push(&s);
        }
        let pts = h.decimated(0.0, 60.0, 500, |r| r.force_n);
        assert!(pts.len() <= 1000, "{}", pts.len());
        assert!(pts.iter().any(|p| p[1] == 99.0), "spike lost");
        assert!(pts.windows(2).all(|w| w[0][0] <= w[1][0]));
        let mut small = History::new(3);
        for k in 0..5 {
            let mut s = Sample::default();
            s.tel.time_s = f64::from(k);
            small.push(&s);
        }
        assert_eq!(small.len(), 3);
        assert_eq!(small.latest_t(), Some(4.0));
    }
}
