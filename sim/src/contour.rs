//! The workpiece: a contour of line and arc segments read from a file, with rough edges.

use crate::error::{FileError, invalid, parse};
use control::Vec2;
use control::math::{atan2, cos, sin, sqrt};
use core::f64::consts::PI;
use serde::Deserialize;

/// One segment of the contour, SI units. The workpiece lies to the right of travel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// Straight edge from `a` to `b`, m.
    Line {
        /// Start point, m.
        a: Vec2,
        /// End point, m.
        b: Vec2,
    },
    /// Circular edge around `center`, starting at polar angle `start_rad`, sweeping `sweep_rad`
    /// (negative: clockwise, bulging toward the tool).
    Arc {
        /// Centre, m.
        center: Vec2,
        /// Radius, m.
        radius: f64,
        /// Polar angle of the start point about the centre, rad.
        start_rad: f64,
        /// Signed sweep, rad.
        sweep_rad: f64,
    },
}

impl Segment {
    /// Length, m.
    pub fn length(&self) -> f64 {
        match *self {
            Self::Line { a, b } => (b - a).norm(),
            Self::Arc {
                radius, sweep_rad, ..
            } => radius * sweep_rad.abs(),
        }
    }

    /// Point at fraction `u` in [0, 1] of the segment.
    pub fn point(&self, u: f64) -> Vec2 {
        match *self {
            Self::Line { a, b } => a + (b - a) * u,
            Self::Arc {
                center,
                radius,
                start_rad,
                sweep_rad,
            } => {
                let ang = start_rad + sweep_rad * u;
                center + Vec2::new(cos(ang), sin(ang)) * radius
            }
        }
    }

    /// Unit direction of travel at fraction `u`.
    pub fn tangent(&self, u: f64) -> Vec2 {
        match *self {
            Self::Line { a, b } => (b - a) / (b - a).norm(),
            Self::Arc {
                start_rad,
                sweep_rad,
                ..
            } => {
                let ang = start_rad + sweep_rad * u;
                Vec2::new(-sin(ang), cos(ang)) * sweep_rad.signum()
            }
        }
    }

    /// Inward normal (from the tool side into the workpiece) at fraction `u`.
    pub fn normal(&self, u: f64) -> Vec2 {
        let t = self.tangent(u);
        Vec2::new(t.y, -t.x)
    }

    /// Closest point to `p`: its fraction `u` along the segment.
    fn closest(&self, p: &Vec2) -> f64 {
        match *self {
            Self::Line { a, b } => {
                let ab = b - a;
                ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            }
            Self::Arc {
                center,
                start_rad,
                sweep_rad,
                ..
            } => {
                let d = p - center;
                let ang = atan2(d.y, d.x);
                // Angle from the start in the sweep's sense, in [0, 2π).
                let mut rel = (ang - start_rad) * sweep_rad.signum();
                rel -= 2.0 * PI * libm::floor(rel / (2.0 * PI));
                let sweep = sweep_rad.abs();
                if rel <= sweep {
                    rel / sweep
                } else if rel - sweep < 2.0 * PI - rel {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// Rough edges: a sum of sinusoids in arc length, offsetting the surface along its normal.
/// Contact queries read it from a table sampled every [`ROUGHNESS_TABLE_STEP_M`] with linear
/// interpolation (the shortest wavelength spans dozens of samples), which costs no trigonometry.
#[derive(Clone, Debug, PartialEq)]
pub struct Roughness {
    /// (amplitude m, wavenumber rad/m, phase rad) of each component.
    pub components: Vec<(f64, f64, f64)>,
    table: Vec<(f64, f64)>,
}

/// Spacing of the roughness table, m.
pub const ROUGHNESS_TABLE_STEP_M: f64 = 5e-5;

impl Roughness {
    fn new(components: Vec<(f64, f64, f64)>, length_m: f64) -> Self {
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
        if self.table.is_empty() {
            return (0.0, 0.0);
        }
        let x = (s / ROUGHNESS_TABLE_STEP_M).max(0.0);
        let k = (x as usize).min(self.table.len() - 2);
        let f = (x - k as f64).min(1.0);
        let (h0, d0) = self.table[k];
        let (h1, d1) = self.table[k + 1];
        (h0 + (h1 - h0) * f, d0 + (d1 - d0) * f)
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

/// The run setup that goes with a workpiece: where the tool starts and where it approaches.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fixture {
    /// Tool-tip position at the end of the joint move, mm.
    pub start_tip_mm: [f64; 2],
    /// Point the approach heads for, mm.
    pub approach_target_mm: [f64; 2],
    /// Elbow configuration of the start pose (+1: q2 > 0).
    pub elbow_sign: f64,
}

/// A contact of the tool circle with one segment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Contact {
    /// Penetration of the tool into the (rough) surface, m (> 0 in contact).
    pub penetration_m: f64,
    /// Unit normal of the surface at the contact, pointing out of the workpiece toward the tool.
    pub normal_out: Vec2,
    /// Contact point on the nominal contour, m.
    pub point: Vec2,
    /// Arc length of the contact point along the contour, m.
    pub s_m: f64,
}

/// Per-segment values precomputed at load so a contact query needs no trigonometry.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SegCache {
    /// Centre and radius of a circle that holds the segment.
    bound_center: Vec2,
    bound_radius: f64,
    start: Vec2,
    end: Vec2,
    start_tangent: Vec2,
    end_tangent: Vec2,
    length: f64,
}

impl SegCache {
    fn of(seg: &Segment) -> Self {
        let n = 64;
        let mid = seg.point(0.5);
        let bound_radius = (0..=n)
            .map(|k| (seg.point(k as f64 / n as f64) - mid).norm())
            .fold(0.0, f64::max)
            * 1.01;
        Self {
            bound_center: mid,
            bound_radius,
            start: seg.point(0.0),
            end: seg.point(1.0),
            start_tangent: seg.tangent(0.0),
            end_tangent: seg.tangent(1.0),
            length: seg.length(),
        }
    }
}

/// The contour of a workpiece, ready for contact queries.
#[derive(Clone, Debug, PartialEq)]
pub struct Contour {
    segments: Vec<Segment>,
    cache: Vec<SegCache>,
    /// Largest outward offset of the rough surface, m.
    roughness_max_m: f64,
    starts_m: Vec<f64>,
    length_m: f64,
    roughness: Roughness,
}

/// A workpiece file: name, fixture and contour.
#[derive(Clone, Debug, PartialEq)]
pub struct Workpiece {
    /// Human-readable name.
    pub name: String,
    /// Run setup.
    pub fixture: Fixture,
    /// The contour.
    pub contour: Contour,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RoughnessFile {
    rms_mm: f64,
    wavelengths_mm: Vec<f64>,
    seed: u64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
enum SegmentFile {
    Line {
        from_mm: [f64; 2],
        to_mm: [f64; 2],
    },
    Arc {
        center_mm: [f64; 2],
        radius_mm: f64,
        start_deg: f64,
        sweep_deg: f64,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkpieceFile {
    name: String,
    fixture: Fixture,
    roughness: Option<RoughnessFile>,
    segment: Vec<SegmentFile>,
}

/// The shipped thesis workpiece, compiled in.
pub const THESIS_WORKPIECE_TOML: &str = include_str!("../../assets/workpieces/thesis.toml");

/// Joints closer than this count as joined.
const GAP_TOLERANCE_M: f64 = 1e-5;

impl Workpiece {
    /// The thesis workpiece (`assets/workpieces/thesis.toml`).
    pub fn thesis() -> Self {
        match Self::from_toml(
            "assets/workpieces/thesis.toml",
            THESIS_WORKPIECE_TOML,
            0.77,
            0.03,
        ) {
            Ok(w) => w,
            Err(e) => panic!("the shipped workpiece is invalid: {e}"),
        }
    }

    /// Reads and validates a workpiece file for an arm of the given reach (m).
    pub fn load(
        path: &std::path::Path,
        reach_max_m: f64,
        reach_min_m: f64,
    ) -> Result<Self, FileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| FileError::Io {
            file: file.clone(),
            cause,
        })?;
        Self::from_toml(&file, &text, reach_max_m, reach_min_m)
    }

    /// Parses and validates a workpiece file's text; `file` names it in errors.
    pub fn from_toml(
        file: &str,
        text: &str,
        reach_max_m: f64,
        reach_min_m: f64,
    ) -> Result<Self, FileError> {
        let wf: WorkpieceFile = parse(file, text)?;
        if wf.segment.is_empty() {
            return Err(invalid(
                file,
                "segment",
                "[]",
                "a contour needs at least one segment",
            ));
        }
        let fin = |k: String, v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(invalid(file, k, v, "must be finite"))
            }
        };
        let mut segments = Vec::with_capacity(wf.segment.len());
        for (i, s) in wf.segment.iter().enumerate() {
            let n = i + 1;
            let seg = match s {
                SegmentFile::Line { from_mm, to_mm } => {
                    let a = Vec2::new(
                        fin(format!("segment {n}.from_mm"), from_mm[0])?,
                        fin(format!("segment {n}.from_mm"), from_mm[1])?,
                    ) * 1e-3;
                    let b = Vec2::new(
                        fin(format!("segment {n}.to_mm"), to_mm[0])?,
                        fin(format!("segment {n}.to_mm"), to_mm[1])?,
                    ) * 1e-3;
                    if (b - a).norm() < 1e-4 {
                        return Err(invalid(
                            file,
                            format!("segment {n} (line)"),
                            format!("{from_mm:?} -> {to_mm:?}"),
                            "a line must be at least 0.1 mm long",
                        ));
                    }
                    Segment::Line { a, b }
                }
                SegmentFile::Arc {
                    center_mm,
                    radius_mm,
                    start_deg,
                    sweep_deg,
                } => {
                    let r = fin(format!("segment {n}.radius_mm"), *radius_mm)?;
                    if r < 0.1 {
                        return Err(invalid(
                            file,
                            format!("segment {n}.radius_mm"),
                            r,
                            "radius must be at least 0.1 mm",
                        ));
                    }
                    let sw = fin(format!("segment {n}.sweep_deg"), *sweep_deg)?;
                    if sw == 0.0 || sw.abs() > 359.0 {
                        return Err(invalid(
                            file,
                            format!("segment {n}.sweep_deg"),
                            sw,
                            "sweep must be non-zero and within +/-359 deg",
                        ));
                    }
                    Segment::Arc {
                        center: Vec2::new(
                            fin(format!("segment {n}.center_mm"), center_mm[0])?,
                            fin(format!("segment {n}.center_mm"), center_mm[1])?,
                        ) * 1e-3,
                        radius: r * 1e-3,
                        start_rad: fin(format!("segment {n}.start_deg"), *start_deg)?.to_radians(),
                        sweep_rad: sw.to_radians(),
                    }
                }
            };
            segments.push(seg);
        }
        // Gaps: each segment must start where the previous one ends.
        for i in 1..segments.len() {
            let gap = (segments[i].point(0.0) - segments[i - 1].point(1.0)).norm();
            if gap > GAP_TOLERANCE_M {
                return Err(invalid(
                    file,
                    format!("segment {}", i + 1),
                    format!("starts {:.3} mm from the end of segment {i}", gap * 1e3),
                    "segments must join end to end (gap tolerance 0.01 mm)",
                ));
            }
        }
        // Self-intersections: sample every segment finely and test non-adjacent chords.
        let poly: Vec<(usize, Vec2)> = segments
            .iter()
            .enumerate()
            .flat_map(|(i, s)| {
                let n = ((s.length() / 1e-3).ceil() as usize).clamp(1, 2000);
                (0..=n).map(move |k| (i, s.point(k as f64 / n as f64)))
            })
            .collect();
        for a in 0..poly.len().saturating_sub(1) {
            for b in (a + 2)..poly.len().saturating_sub(1) {
                let (sa, sb) = (poly[a].0, poly[b].0);
                if sa.abs_diff(sb) <= 1 && (poly[a].1 - poly[b].1).norm() < 2e-3 {
                    continue; // neighbours around a shared joint
                }
                if chords_cross(&poly[a].1, &poly[a + 1].1, &poly[b].1, &poly[b + 1].1) {
                    return Err(invalid(
                        file,
                        format!("segments {} and {}", sa + 1, sb + 1),
                        format!(
                            "cross near ({:.1}, {:.1}) mm",
                            poly[b].1.x * 1e3,
                            poly[b].1.y * 1e3
                        ),
                        "the contour must not intersect itself",
                    ));
                }
            }
        }
        // Reach.
        for (i, p) in &poly {
            let r = p.norm();
            if r > reach_max_m || r < reach_min_m {
                return Err(invalid(
                    file,
                    format!("segment {}", i + 1),
                    format!(
                        "point ({:.1}, {:.1}) mm at {:.1} mm from the base",
                        p.x * 1e3,
                        p.y * 1e3,
                        r * 1e3
                    ),
                    format!(
                        "out of the arm's reach [{:.0}, {:.0}] mm",
                        reach_min_m * 1e3,
                        reach_max_m * 1e3
                    ),
                ));
            }
        }
        let f = &wf.fixture;
        for (k, v) in [
            ("fixture.start_tip_mm", f.start_tip_mm),
            ("fixture.approach_target_mm", f.approach_target_mm),
        ] {
            let p = Vec2::new(fin(k.into(), v[0])?, fin(k.into(), v[1])?) * 1e-3;
            if p.norm() > reach_max_m || p.norm() < reach_min_m {
                return Err(invalid(file, k, format!("{v:?}"), "out of the arm's reach"));
            }
        }
        if f.elbow_sign != 1.0 && f.elbow_sign != -1.0 {
            return Err(invalid(
                file,
                "fixture.elbow_sign",
                f.elbow_sign,
                "must be 1 or -1",
            ));
        }
        let roughness = match &wf.roughness {
            None => None,
            Some(r) => {
                if !(r.rms_mm.is_finite() && (0.0..=5.0).contains(&r.rms_mm)) {
                    return Err(invalid(
                        file,
                        "roughness.rms_mm",
                        r.rms_mm,
                        "must be in [0, 5] mm",
                    ));
                }
                if let Some(w) = r
                    .wavelengths_mm
                    .iter()
                    .find(|w| !(w.is_finite() && **w >= 0.1))
                {
                    return Err(invalid(
                        file,
                        "roughness.wavelengths_mm",
                        w,
                        "wavelengths must be at least 0.1 mm",
                    ));
                }
                Some(r)
            }
        };
        let mut starts_m = Vec::with_capacity(segments.len());
        let mut acc = 0.0;
        for s in &segments {
            starts_m.push(acc);
            acc += s.length();
        }
        let roughness = match roughness {
            Some(r) => roughness_from(r, acc),
            None => Roughness::new(Vec::new(), acc),
        };
        Ok(Self {
            name: wf.name,
            fixture: wf.fixture,
            contour: Contour {
                cache: segments.iter().map(SegCache::of).collect(),
                roughness_max_m: roughness.components.iter().map(|c| c.0.abs()).sum(),
                segments,
                starts_m,
                length_m: acc,
                roughness,
            },
        })
    }
}

fn roughness_from(r: &RoughnessFile, length_m: f64) -> Roughness {
    use rand_core::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(r.seed);
    let n = r.wavelengths_mm.len().max(1) as f64;
    // Each of n sinusoids of amplitude a has RMS a/√2; together RMS a √(n/2).
    let a = r.rms_mm * 1e-3 / sqrt(n / 2.0);
    let components = r
        .wavelengths_mm
        .iter()
        .map(|w| {
            let phase = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * PI;
            (a, 2.0 * PI / (w * 1e-3), phase)
        })
        .collect();
    Roughness::new(components, length_m)
}

fn chords_cross(p1: &Vec2, p2: &Vec2, q1: &Vec2, q2: &Vec2) -> bool {
    let cross = |a: &Vec2, b: &Vec2| a.x * b.y - a.y * b.x;
    let r = p2 - p1;
    let s = q2 - q1;
    let den = cross(&r, &s);
    if den.abs() < 1e-18 {
        return false;
    }
    let t = cross(&(q1 - p1), &s) / den;
    let u = cross(&(q1 - p1), &r) / den;
    (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)
}

impl Contour {
    /// The segments, in order of travel.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Total length, m.
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// The roughness model.
    pub fn roughness(&self) -> &Roughness {
        &self.roughness
    }

    /// Point at arc length `s_m` (clamped to the contour).
    pub fn point_at(&self, s_m: f64) -> Vec2 {
        let (i, u) = self.locate(s_m);
        self.segments[i].point(u)
    }

    /// Inward normal angle at arc length `s_m`, rad.
    pub fn normal_angle_at(&self, s_m: f64) -> f64 {
        let (i, u) = self.locate(s_m);
        let n = self.segments[i].normal(u);
        atan2(n.y, n.x)
    }

    fn locate(&self, s_m: f64) -> (usize, f64) {
        let s = s_m.clamp(0.0, self.length_m);
        let i = self.starts_m.iter().rposition(|&st| st <= s).unwrap_or(0);
        let len = self.segments[i].length();
        (i, ((s - self.starts_m[i]) / len).clamp(0.0, 1.0))
    }

    /// Closest point of the nominal contour to `p`: (arc length m, point, distance m).
    pub fn closest_point(&self, p: &Vec2) -> (f64, Vec2, f64) {
        let mut best = (0.0, self.segments[0].point(0.0), f64::INFINITY);
        for (i, seg) in self.segments.iter().enumerate() {
            let u = seg.closest(p);
            let c = seg.point(u);
            let d = (p - c).norm();
            if d < best.2 {
                best = (self.starts_m[i] + u * seg.length(), c, d);
            }
        }
        best
    }

    /// Contacts of a tool circle (centre `c`, radius `r`) with the rough contour, written into
    /// `out`; returns how many (at most `out.len()`). No allocation, and no trigonometry for
    /// segments out of reach of the tool.
    pub fn contacts(&self, c: &Vec2, r: f64, out: &mut [Contact]) -> usize {
        let last = self.segments.len() - 1;
        let reach = r + self.roughness_max_m + 1e-4;
        let mut n = 0;
        for (i, (seg, k)) in self.segments.iter().zip(&self.cache).enumerate() {
            if n == out.len() {
                break;
            }
            let rb = k.bound_radius + reach;
            if (c - k.bound_center).norm_squared() > rb * rb {
                continue;
            }
            // Closest point p, its fraction u and the direction of travel there.
            let (u, p, t) = match *seg {
                Segment::Line { a, b } => {
                    let ab = b - a;
                    let u = ((c - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                    (u, a + ab * u, k.start_tangent)
                }
                Segment::Arc {
                    center,
                    radius,
                    sweep_rad,
                    ..
                } => {
                    // Off the circle's annulus, the arc is out of reach too.
                    if ((c - center).norm() - radius).abs() > reach {
                        continue;
                    }
                    let u = seg.closest(c);
                    if u <= 0.0 {
                        (0.0, k.start, k.start_tangent)
                    } else if u >= 1.0 {
                        (1.0, k.end, k.end_tangent)
                    } else {
                        let d = c - center;
                        let radial = d / d.norm();
                        (
                            u,
                            center + radial * radius,
                            Vec2::new(-radial.y, radial.x) * sweep_rad.signum(),
                        )
                    }
                }
            };
            // A shared joint is reported once, by the later segment.
            if u >= 1.0 && i < last {
                continue;
            }
            let nin = Vec2::new(t.y, -t.x);
            let delta = c - p;
            let d = delta.norm();
            let interior = u > 0.0 && u < 1.0;
            // Signed clearance of the centre from the nominal surface (negative: centre inside).
            let (clear, nout_nominal) = if interior || d < 1e-12 {
                (-delta.dot(&nin), -nin)
            } else {
                let sgn = if delta.dot(&nin) > 0.0 { -1.0 } else { 1.0 };
                (sgn * d, delta / d * sgn)
            };
            if r - clear + self.roughness_max_m <= 0.0 {
                continue;
            }
            let s = self.starts_m[i] + u * k.length;
            let (h, dh) = self.roughness.at(s);
            let pen = r - clear + h;
            if pen > 0.0 {
                // The rough surface tilts the normal by its slope.
                let tilted = nout_nominal - t * dh;
                out[n] = Contact {
                    penetration_m: pen,
                    normal_out: tilted / tilted.norm(),
                    point: p,
                    s_m: s,
                };
                n += 1;
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp() -> Workpiece {
        Workpiece::thesis()
    }

    /// Arc lengths of the junctions of the thesis piece, m: line 50 mm, fillet 60 mm × 75°,
    /// arc 250 mm, line 50 mm.
    fn junctions() -> [f64; 4] {
        let fillet = 0.06 * 75f64.to_radians();
        [0.05, 0.05 + fillet, 0.30 + fillet, 0.35 + fillet]
    }

    #[test]
    fn thesis_contour_has_the_normals_of_section_3_1() {
        let w = wp();
        let c = &w.contour;
        let [j1, j2, j3, end] = junctions();
        assert!((c.length_m() - end).abs() < 1e-6, "{}", c.length_m());
        let deg = |s: f64| c.normal_angle_at(s).to_degrees();
        assert!((deg(0.025) - 60.0).abs() < 1e-3);
        assert!(
            (deg((j1 + j2) / 2.0) - 97.5).abs() < 1e-3,
            "fillet middle {}",
            deg((j1 + j2) / 2.0)
        );
        assert!((deg(j2 + 1e-6) - 135.0).abs() < 0.01);
        assert!((deg((j2 + j3) / 2.0) - 90.0).abs() < 1e-3);
        assert!((deg(j3 - 1e-6) - 45.0).abs() < 0.01);
        assert!((deg(j3 + 0.02) - 120.0).abs() < 1e-3);
        // The arc covers [45, 135] degrees, as Section 3.1 says.
        let arc: Vec<f64> = (0..=100)
            .map(|k| deg(j2 + (j3 - j2 - 1e-6) * k as f64 / 100.0))
            .collect();
        let lo = arc.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = arc.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (lo - 45.0).abs() < 0.01 && (hi - 135.0).abs() < 0.01,
            "{lo} {hi}"
        );
    }

    #[test]
    fn closest_point_on_arc_and_line() {
        let c = wp().contour;
        let [_, j2, j3, _] = junctions();
        // Below the apex of the big arc (normal 90 deg): the closest point is the apex.
        let apex = c.point_at((j2 + j3) / 2.0);
        let (s, p, d) = c.closest_point(&(apex - Vec2::new(0.0, 0.02)));
        assert!(
            (p - apex).norm() < 1e-9
                && (d - 0.02).abs() < 1e-9
                && (s - (j2 + j3) / 2.0).abs() < 1e-9
        );
        // Off the middle of the first line along its normal (60 deg).
        let mid = c.point_at(0.025);
        let n = Vec2::new(60f64.to_radians().cos(), 60f64.to_radians().sin());
        let (s, _, d) = c.closest_point(&(mid - n * 0.01));
        assert!(
            (s - 0.025).abs() < 1e-7 && (d - 0.01).abs() < 1e-9,
            "s {s} d {d}"
        );
    }

    #[test]
    fn roughness_table_matches_the_sinusoids() {
        let c = wp().contour;
        let r = c.roughness();
        let mut worst: (f64, f64) = (0.0, 0.0);
        for k in 0..10_000 {
            let s = c.length_m() * k as f64 / 10_000.0 + 1.3e-5;
            let (h, d) = r.at(s);
            let (he, de) = r.exact(s);
            worst = (worst.0.max((h - he).abs()), worst.1.max((d - de).abs()));
        }
        // 1% of the RMS height and of the slope amplitude.
        assert!(worst.0 < 0.5e-6 && worst.1 < 1e-3, "{worst:?}");
    }

    #[test]
    fn tool_in_the_concave_corner_touches_both_walls() {
        let c = wp().contour;
        let corner = c.point_at(junctions()[2]);
        // Bisector of the inward normals 45 and 120 deg points into the corner.
        let bis = (82.5f64).to_radians();
        let centre = corner - Vec2::new(bis.cos(), bis.sin()) * 0.0125;
        let mut out = [Contact::default(); 4];
        assert_eq!(c.contacts(&centre, 0.010, &mut out), 2);
        // A tool well clear of the edge touches nothing.
        assert_eq!(
            c.contacts(
                &(corner - Vec2::new(bis.cos(), bis.sin()) * 0.05),
                0.010,
                &mut out
            ),
            0
        );
    }

    #[test]
    fn rejects_gap_crossing_and_reach() {
        let gap = THESIS_WORKPIECE_TOML.replace(
            "from_mm = [-184.9660, 487.0803]",
            "from_mm = [-180.0, 487.0803]",
        );
        let e = Workpiece::from_toml("w.toml", &gap, 0.77, 0.03)
            .unwrap_err()
            .to_string();
        assert!(e.contains("segment 4") && e.contains("join"), "{e}");
        let far = THESIS_WORKPIECE_TOML.replace(
            "to_mm = [-228.2673, 462.0803]",
            "to_mm = [-800.0, 462.0803]",
        );
        let e = Workpiece::from_toml("w.toml", &far, 0.77, 0.03)
            .unwrap_err()
            .to_string();
        assert!(e.contains("reach"), "{e}");
        let crossing = r#"
name = "x"
[fixture]
start_tip_mm = [0.0, 400.0]
approach_target_mm = [0.0, 450.0]
elbow_sign = 1.0
[[segment]]
kind = "line"
from_mm = [0.0, 500.0]
to_mm = [100.0, 500.0]
[[segment]]
kind = "line"
from_mm = [100.0, 500.0]
to_mm = [50.0, 450.0]
[[segment]]
kind = "line"
from_mm = [50.0, 450.0]
to_mm = [50.0, 550.0]
"#;
        let e = Workpiece::from_toml("w.toml", crossing, 0.77, 0.03)
            .unwrap_err()
            .to_string();
        assert!(e.contains("intersect"), "{e}");
        let unknown = THESIS_WORKPIECE_TOML.replace("radius_mm", "radius");
        let e = Workpiece::from_toml("w.toml", &unknown, 0.77, 0.03)
            .unwrap_err()
            .to_string();
        assert!(e.contains("w.toml") && e.contains("line"), "{e}");
    }
}
