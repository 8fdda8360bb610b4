//! The recorded signals behind the plots, with min/max decimation for drawing.

use sim::Sample;
use sim::signals::{PLOTTED_LEN, plotted_row};
use std::collections::VecDeque;

/// One tick's plotted signals (f32 to keep a 120 s history small), in `signals::plotted`
/// order and the plots' units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Simulated time, s.
    pub t: f64,
    /// The plotted values.
    pub values: [f32; PLOTTED_LEN],
    /// Whether the tick was in the tracking phase.
    pub tracking: bool,
    /// Norm of the velocity error e_v (2.37), m/s (not plotted; for the window's RMS e_v).
    pub velocity_error_m_s: f32,
    /// Whether the measured force said contact (not plotted; for the window's contact loss).
    pub in_contact: bool,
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
        let mut values = [0.0f32; PLOTTED_LEN];
        for (v, x) in values.iter_mut().zip(plotted_row(s)) {
            *v = x as f32;
        }
        self.rows.push_back(Row {
            t: s.tel.time_s,
            values,
            tracking: s.tel.phase == control::Phase::Tracking,
            velocity_error_m_s: s.tel.velocity_error_m_s as f32,
            in_contact: s.tel.in_contact,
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

    /// The rows with time in `[t0, t1]`.
    pub fn rows_in(&self, t0: f64, t1: f64) -> impl Iterator<Item = &Row> {
        let start = self.rows.partition_point(|r| r.t < t0);
        let end = self.rows.partition_point(|r| r.t <= t1);
        self.rows.range(start..end.max(start))
    }

    /// Plotted signal number `signal` over `[t0, t1]`, decimated to at most `2 * buckets`
    /// points by keeping each bucket's minimum and maximum (so spikes survive).
    pub fn decimated(&self, t0: f64, t1: f64, buckets: usize, signal: usize) -> Vec<[f64; 2]> {
        let value = |r: &Row| r.values.get(signal).copied().unwrap_or(f32::NAN);
        let start = self.rows.partition_point(|r| r.t < t0);
        let end = self.rows.partition_point(|r| r.t <= t1);
        let n = end.saturating_sub(start);
        let buckets = buckets.max(1);
        let mut out = Vec::with_capacity((2 * buckets).min(n));
        if n <= 2 * buckets {
            out.extend(
                self.rows
                    .range(start..end)
                    .map(|r| [r.t, f64::from(value(r))]),
            );
            return out;
        }
        let per = n.div_ceil(buckets);
        let mut i = start;
        while i < end {
            let j = (i + per).min(end);
            let (mut lo, mut hi) = ((0usize, f32::INFINITY), (0usize, f32::NEG_INFINITY));
            for k in i..j {
                let v = value(&self.rows[k]);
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

    /// Index of the normal force among the plotted signals.
    fn normal_force() -> usize {
        sim::signals::plotted()
            .position(|(s, _)| s.name == "force_normal_n")
            .unwrap()
    }

    #[test]
    fn decimation_keeps_spikes_and_bounds_points() {
        let mut h = History::new(100_000);
        for k in 0..60_000u64 {
            let mut s = Sample::default();
            s.tel.time_s = k as f64 * 1e-3;
            s.tel.force_normal_n = if k == 31_337 { 99.0 } else { 10.0 };
            h.push(&s);
        }
        let pts = h.decimated(0.0, 60.0, 500, normal_force());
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
