//! Durations in 1 µs buckets, with no allocation after creation.

use std::time::Duration;

/// Histogram of durations in 1 µs buckets up to 5 ms (longer ones land in the last bucket).
pub struct Histogram {
    buckets: Box<[u64; Self::N]>,
    count: u64,
    max_ns: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// Number of buckets.
    pub const N: usize = 5000;

    /// An empty histogram (allocates its buckets once, here).
    pub fn new() -> Self {
        Self {
            buckets: Box::new([0; Self::N]),
            count: 0,
            max_ns: 0,
        }
    }

    /// Records one duration.
    #[inline]
    pub fn record(&mut self, d: Duration) {
        self.record_ns(u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
    }

    /// Records one duration given in nanoseconds.
    #[inline]
    pub fn record_ns(&mut self, ns: u64) {
        let b = usize::try_from(ns / 1000)
            .unwrap_or(usize::MAX)
            .min(Self::N - 1);
        self.buckets[b] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    /// The `p`-th percentile as the upper edge of its bucket (a conservative reading), µs.
    pub fn percentile_us(&self, p: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let target = ((p / 100.0) * self.count as f64).ceil().max(1.0) as u64;
        let mut acc = 0;
        for (i, n) in self.buckets.iter().enumerate() {
            acc += n;
            if acc >= target {
                return (i + 1) as f64;
            }
        }
        Self::N as f64
    }

    /// The largest duration recorded, µs.
    pub fn max_us(&self) -> f64 {
        self.max_ns as f64 / 1e3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_bucket_upper_edges() {
        let mut h = Histogram::new();
        for us in 0..100u64 {
            h.record(Duration::from_micros(us));
        }
        assert_eq!(h.percentile_us(50.0), 50.0);
        assert_eq!(h.percentile_us(99.0), 99.0);
        assert_eq!(h.max_us(), 99.0);
    }
}
