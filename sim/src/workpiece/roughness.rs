//! Rough edges: the laser-cut surface as a sum of sinusoids along the contour.

use control::math::sqrt;
use core::f64::consts::PI;

/// Rough edges: a sum of sinusoids in arc length, offsetting the surface along its normal.
/// Contact queries read it from a table of the offset and its slope sampled every
/// [`ROUGHNESS_TABLE_STEP_M`], by cubic Hermite interpolation (the shortest wavelength spans
/// dozens of samples), which costs no trigonometry. The surface is then smooth (its slope
/// continuous), exact at the nodes, and its slope and curvature are those of the same cubic,
/// so a contact carried along it to second order (as the plant carries its candidates) stays
/// on the surface a query finds.
#[derive(Clone, Debug, PartialEq)]
pub struct Roughness {
    /// (amplitude m, wavenumber rad/m, phase rad) of each component.
    pub components: Vec<(f64, f64, f64)>,
    table: Vec<(f64, f64)>,
}

/// Spacing of the roughness table, m.
pub const ROUGHNESS_TABLE_STEP_M: f64 = 5e-5;

impl Roughness {
    pub(crate) fn new(components: Vec<(f64, f64, f64)>, length_m: f64) -> Self {
        let mut r = Self {
            components,
            table: Vec::new(),
        };
        if !r.components.is_empty() {
            let n = (length_m / ROUGHNESS_TABLE_STEP_M).ceil() as usize + 2;
            r.table = (0..n)
                .map(|k| r.exact(k as f64 * ROUGHNESS_TABLE_STEP_M))
                .collect();
        }
        r
    }

    /// Surface offset into the tool side at arc length `s`, m, and its slope d/ds, from the
    /// table (exact at its nodes).
    #[inline]
    pub fn at(&self, s: f64) -> (f64, f64) {
        let [h, dh, _, _] = self.at_with_derivatives(s);
        (h, dh)
    }

    /// [`Roughness::at`] with the slope's first and second rates of change, d²/ds² (1/m) and
    /// d³/ds³ (1/m²): the offset and its first three derivatives of the cubic Hermite
    /// interpolant through the two table nodes around `s` (their offsets and slopes).
    #[inline]
    pub fn at_with_derivatives(&self, s: f64) -> [f64; 4] {
        if self.table.is_empty() {
            return [0.0; 4];
        }
        // Products by the step's inverse rather than quotients by the step: this runs in every
        // contact query.
        let step = ROUGHNESS_TABLE_STEP_M;
        let inv_step = 1.0 / ROUGHNESS_TABLE_STEP_M;
        let x = (s * inv_step).max(0.0);
        let k = (x as usize).min(self.table.len() - 2);
        let f = (x - k as f64).min(1.0);
        let (h0, d0) = self.table[k];
        let (h1, d1) = self.table[k + 1];
        // The cubic h0 + m0 f + c2 f² + c3 f³ in the cell's fraction f, with m = step × slope.
        let (m0, m1) = (d0 * step, d1 * step);
        let dh01 = h1 - h0;
        let c2 = 3.0 * dh01 - 2.0 * m0 - m1;
        let c3 = m0 + m1 - 2.0 * dh01;
        let inv_step2 = inv_step * inv_step;
        [
            h0 + f * (m0 + f * (c2 + f * c3)),
            (m0 + f * (2.0 * c2 + f * (3.0 * c3))) * inv_step,
            (2.0 * c2 + f * (6.0 * c3)) * inv_step2,
            6.0 * c3 * (inv_step2 * inv_step),
        ]
    }

    /// The offset and slope computed from the sinusoids directly.
    pub fn exact(&self, s: f64) -> (f64, f64) {
        let mut h = 0.0;
        let mut dh = 0.0;
        for &(a, k, ph) in &self.components {
            let (sn, cs) = libm::sincos(k * s + ph);
            h += a * sn;
            dh += a * k * cs;
        }
        (h, dh)
    }
}

/// The roughness of a workpiece file: one sinusoid per wavelength, phases drawn from `seed`,
/// amplitudes so that the surface error has RMS `rms_mm`.
pub(crate) fn from_spec(
    rms_mm: f64,
    wavelengths_mm: &[f64],
    seed: u64,
    length_m: f64,
) -> Roughness {
    use rand_core::{RngCore, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let n = wavelengths_mm.len().max(1) as f64;
    // Each of n sinusoids of amplitude a has RMS a/√2; together RMS a √(n/2).
    let a = rms_mm * 1e-3 / sqrt(n / 2.0);
    let components = wavelengths_mm
        .iter()
        .map(|w| {
            let phase = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * PI;
            (a, 2.0 * PI / (w * 1e-3), phase)
        })
        .collect();
    Roughness::new(components, length_m)
}
