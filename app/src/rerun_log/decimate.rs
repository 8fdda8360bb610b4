//! Live series at display rate: each interval of [`LIVE_INTERVAL_TICKS`] ticks is sent as its
//! smallest and its largest value, each at its own tick, in time order (one point where they
//! fall on one tick), as the window's plots draw a pixel column. A spike of one tick stays
//! visible; a live view carries a tenth of the points. Recordings are never decimated.

/// Ticks per display interval of a live stream (20 ms: 50 intervals a second, at most 100
/// points a second per series instead of 1000).
pub const LIVE_INTERVAL_TICKS: u32 = 20;

/// One series' extremes in the open interval: (time s, value) of the smallest and largest.
#[derive(Clone, Copy, Debug)]
struct Extremes {
    lo: (f64, f64),
    hi: (f64, f64),
}

/// The decimated points of every series, waiting to be sent.
#[derive(Debug)]
pub(super) struct Decimator {
    interval: u32,
    /// Ticks in the open interval.
    n: u32,
    open: Vec<Extremes>,
    /// Per series, the points closed so far: times and values.
    pub(super) times: Vec<Vec<f64>>,
    pub(super) values: Vec<Vec<f64>>,
}

impl Decimator {
    /// For `series` series, intervals of `interval` ticks.
    pub(super) fn new(series: usize, interval: u32) -> Self {
        Self {
            interval: interval.max(1),
            n: 0,
            open: vec![
                Extremes {
                    lo: (0.0, f64::INFINITY),
                    hi: (0.0, f64::NEG_INFINITY),
                };
                series
            ],
            times: (0..series).map(|_| Vec::new()).collect(),
            values: (0..series).map(|_| Vec::new()).collect(),
        }
    }

    /// Takes one tick's values (one per series); closes the interval when it is full.
    pub(super) fn push(&mut self, time_s: f64, row: &[f64]) {
        for (e, &v) in self.open.iter_mut().zip(row) {
            // NaN counts as neither extreme; a series all NaN in an interval sends nothing.
            if v < e.lo.1 {
                e.lo = (time_s, v);
            }
            if v > e.hi.1 {
                e.hi = (time_s, v);
            }
        }
        self.n += 1;
        if self.n >= self.interval {
            self.close();
        }
    }

    /// Closes the open interval (if it holds a tick): its extremes become points.
    pub(super) fn close(&mut self) {
        if self.n == 0 {
            return;
        }
        for ((e, t), v) in self
            .open
            .iter_mut()
            .zip(&mut self.times)
            .zip(&mut self.values)
        {
            let (a, b) = if e.lo.0 <= e.hi.0 {
                (e.lo, e.hi)
            } else {
                (e.hi, e.lo)
            };
            if a.1.is_finite() || b.1.is_finite() {
                if a.0 == b.0 {
                    t.push(a.0);
                    v.push(a.1);
                } else {
                    for p in [a, b] {
                        if p.1.is_finite() {
                            t.push(p.0);
                            v.push(p.1);
                        }
                    }
                }
            }
            *e = Extremes {
                lo: (0.0, f64::INFINITY),
                hi: (0.0, f64::NEG_INFINITY),
            };
        }
        self.n = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_interval_keeps_its_extremes_in_time_order() {
        let mut d = Decimator::new(2, 4);
        // Series 0: a spike of one tick; series 1: a ramp.
        for (k, v0) in [0.0, 5.0, 0.0, 0.0, 1.0, 1.0, -3.0, 1.0].iter().enumerate() {
            d.push(k as f64 * 1e-3, &[*v0, k as f64]);
        }
        assert_eq!(d.times[0], [0.0, 1.0 * 1e-3, 4.0 * 1e-3, 6.0 * 1e-3]);
        assert_eq!(d.values[0], [0.0, 5.0, 1.0, -3.0]);
        assert_eq!(d.values[1], [0.0, 3.0, 4.0, 7.0]);
        // A constant interval is one point; an open interval waits for close().
        let mut d = Decimator::new(1, 4);
        for k in 0..6 {
            d.push(k as f64, &[2.0]);
        }
        assert_eq!(d.values[0], [2.0]);
        d.close();
        assert_eq!(d.times[0], [0.0, 4.0]);
    }
}
