//! The recorded signals behind the plots, with min/max decimation for drawing.

use sim::Sample;
use sim::metrics::TickTerms;
use sim::signals::{PLOTTED_LEN, plotted_row};
use std::collections::VecDeque;

/// What a tracking tick brings to the windowed metrics, as the history keeps it: the values
/// as f32 (so that 300 s at 1 kHz stay small), the flags as they are.
#[derive(Clone, Copy, Debug, PartialEq)]
struct StoredTerms {
    tangent_velocity_m_s: f32,
    velocity_error_m_s: f32,
    force_normal_n: f32,
    f_ref_n: f32,
    force_tangent_n: f32,
    tangent_disturbance_n: f32,
    /// `t·ẋ - v_c` once the ramp is done; NaN while it ramps.
    steady_error_m_s: f32,
    /// Bits: 1 steady, 2 in contact, 4 separated, 8 recovering, 16 travelling backwards.
    flags: u8,
}

impl StoredTerms {
    fn of(t: &TickTerms) -> Self {
        let flag = |b: bool, bit: u8| if b { bit } else { 0 };
        Self {
            tangent_velocity_m_s: t.tangent_velocity_m_s as f32,
            velocity_error_m_s: t.velocity_error_m_s as f32,
            force_normal_n: t.force_normal_n as f32,
            f_ref_n: t.f_ref_n as f32,
            force_tangent_n: t.force_tangent_n as f32,
            tangent_disturbance_n: t.tangent_disturbance_n as f32,
            steady_error_m_s: t.steady_error_m_s.map_or(f32::NAN, |e| e as f32),
            flags: flag(t.steady_error_m_s.is_some(), 1)
                | flag(t.in_contact, 2)
                | flag(t.separated, 4)
                | flag(t.recovering, 8)
                | flag(t.direction < 0.0, 16),
        }
    }

    fn terms(&self) -> TickTerms {
        let f = |x: f32| f64::from(x);
        TickTerms {
            tangent_velocity_m_s: f(self.tangent_velocity_m_s),
            velocity_error_m_s: f(self.velocity_error_m_s),
            force_normal_n: f(self.force_normal_n),
            f_ref_n: f(self.f_ref_n),
            force_tangent_n: f(self.force_tangent_n),
            tangent_disturbance_n: f(self.tangent_disturbance_n),
            steady_error_m_s: (self.flags & 1 != 0).then(|| f(self.steady_error_m_s)),
            direction: if self.flags & 16 != 0 { -1.0 } else { 1.0 },
            in_contact: self.flags & 2 != 0,
            separated: self.flags & 4 != 0,
            recovering: self.flags & 8 != 0,
        }
    }
}

/// A tick's terms as the history gives them back (through its f32 storage): what the window's
/// metrics are summed from.
#[cfg(test)]
pub fn as_stored(t: &TickTerms) -> TickTerms {
    StoredTerms::of(t).terms()
}

/// One tick's plotted signals (f32 to keep a 300 s history small), in `signals::plotted`
/// order and the plots' units, and what it brings to the windowed metrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Simulated time, s.
    pub t: f64,
    /// The plotted values.
    pub values: [f32; PLOTTED_LEN],
    /// The tick's terms of the windowed metrics (`None` outside tracking).
    terms: Option<StoredTerms>,
}

impl Row {
    /// What the tick brings to the windowed metrics (`None` unless it was a tracking tick).
    pub fn terms(&self) -> Option<TickTerms> {
        self.terms.as_ref().map(StoredTerms::terms)
    }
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
            terms: TickTerms::of(s).as_ref().map(StoredTerms::of),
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

    /// Plotted signal number `signal` at time `t`: the last row at or before it; `None` before
    /// the first row or after the last.
    pub fn value_at(&self, t: f64, signal: usize) -> Option<f64> {
        if self.latest_t().is_none_or(|last| t > last) {
            return None;
        }
        let i = self.rows.partition_point(|r| r.t <= t).checked_sub(1)?;
        self.rows[i].values.get(signal).map(|v| f64::from(*v))
    }

    /// Rows built from a recording's own values (`t`, the plotted values in the plots' units),
    /// without the windowed metrics' terms; rows past the capacity drop the oldest, as
    /// [`History::push`] does.
    pub fn push_values(&mut self, t: f64, values: [f32; PLOTTED_LEN]) {
        if self.rows.len() == self.cap {
            self.rows.pop_front();
        }
        self.rows.push_back(Row {
            t,
            values,
            terms: None,
        });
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

    #[test]
    fn value_at_is_the_last_tick_at_or_before_the_time() {
        let mut h = History::new(100);
        let f = normal_force();
        for k in 0..10u64 {
            let mut s = Sample::default();
            s.tel.time_s = k as f64 * 1e-3;
            s.tel.force_normal_n = k as f64;
            h.push(&s);
        }
        assert_eq!(h.value_at(0.0, f), Some(0.0));
        assert_eq!(h.value_at(4.5e-3, f), Some(4.0));
        assert_eq!(h.value_at(9.0 * 1e-3, f), Some(9.0));
        assert_eq!(h.value_at(-1e-3, f), None);
        assert_eq!(h.value_at(9.5e-3, f), None);
    }
}
