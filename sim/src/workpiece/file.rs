//! Workpiece files: parsing and validation (gaps, self-intersection, reach, fixture).

use super::roughness::{self, Roughness};
use super::{Contour, Fixture, Segment, Workpiece};
use crate::error::{FileError, invalid, parse, read};
use control::Vec2;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RoughnessFile {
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
    fixture: Option<Fixture>,
    roughness: Option<RoughnessFile>,
    segment: Vec<SegmentFile>,
}

/// Joints closer than this count as joined.
const GAP_TOLERANCE_M: f64 = 1e-5;

impl Workpiece {
    /// Reads and validates a workpiece file for an arm of the given reach (m): TOML, or SVG
    /// for a `.svg` file ([`Workpiece::from_svg`]).
    pub fn load(
        path: &std::path::Path,
        reach_max_m: f64,
        reach_min_m: f64,
    ) -> Result<Self, FileError> {
        let (file, text) = read(path)?;
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
        {
            return Self::from_svg(&file, &text, reach_max_m, reach_min_m);
        }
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
        Self::validated(
            file,
            wf.name,
            wf.fixture,
            wf.roughness.as_ref(),
            segments,
            reach_max_m,
            reach_min_m,
        )
    }

    /// Checks joined segments (gaps, self-intersection, reach), the fixture (given or derived)
    /// and the roughness, and builds the workpiece; `file` names it in errors.
    pub(super) fn validated(
        file: &str,
        name: String,
        fixture: Option<Fixture>,
        roughness: Option<&RoughnessFile>,
        segments: Vec<Segment>,
        reach_max_m: f64,
        reach_min_m: f64,
    ) -> Result<Self, FileError> {
        let fin = |k: String, v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(invalid(file, k, v, "must be finite"))
            }
        };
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
        let (fixture, derived) = match fixture {
            Some(f) => (f, ""),
            None => (
                Fixture::derived(&segments[0]),
                " (no [fixture] in the file: derived from the first segment)",
            ),
        };
        let f = &fixture;
        for (k, v) in [
            ("fixture.start_tip_mm", f.start_tip_mm),
            ("fixture.approach_target_mm", f.approach_target_mm),
        ] {
            let p = Vec2::new(fin(k.into(), v[0])?, fin(k.into(), v[1])?) * 1e-3;
            if p.norm() > reach_max_m || p.norm() < reach_min_m {
                return Err(invalid(
                    file,
                    k,
                    format!("[{:.3}, {:.3}]{derived}", v[0], v[1]),
                    format!(
                        "out of the arm's reach [{:.0}, {:.0}] mm",
                        reach_min_m * 1e3,
                        reach_max_m * 1e3
                    ),
                ));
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
        let roughness = match roughness {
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
        Ok(Self {
            name,
            fixture,
            contour: Contour::new(segments, |length_m| match roughness {
                Some(r) => roughness::from_spec(r.rms_mm, &r.wavelengths_mm, r.seed, length_m),
                None => Roughness::new(Vec::new(), length_m),
            }),
        })
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    use crate::workpiece::{Contact, THESIS_WORKPIECE_TOML};

    fn wp() -> Workpiece {
        Workpiece::thesis().unwrap().clone()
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

    /// A face contact carried by a displacement of the tool centre ([`Contact::carried`], as
    /// the plant carries its held candidates) is the contact found again there: on the rough
    /// first line, the 60 mm fillet and the long arc, up to 30 µm along the surface and 5 µm
    /// into it, the penetration within 1 nm (0.2 mN at the rig's stiffness; measured 0.5 nm),
    /// the normal within 5 µrad (measured 3.8: the roughness table's cells) and the arc length
    /// within 3 nm (2.4). Carried as a tick's candidates were before they were held (the
    /// normal's turn to first order, the bend of the penetration with the normal's turn), the
    /// normal was off by 2e-5 rad and the penetration by 6.5 nm here.
    #[test]
    fn a_carried_face_contact_is_the_contact_found_there() {
        let c = wp().contour;
        let r = 0.01;
        let mut worst: [f64; 3] = [0.0; 3];
        for s0 in [0.011, 0.023, 0.037, 0.07, 0.1, 0.2, 0.31] {
            let n_in = c.normal_at(s0);
            let t = Vec2::new(-n_in.y, n_in.x);
            let (h, _) = c.roughness().at(s0);
            let centre = c.point_at(s0) - n_in * (r + h - 2e-5);
            let mut out = [Contact::default(); 4];
            assert_eq!(c.contacts(&centre, r, &mut out), 1, "at s {s0}");
            let found = out[0];
            assert!(found.hold_m > 1e-3, "at s {s0}: hold {}", found.hold_m);
            for d in [
                t * 3e-5,
                t * -3e-5,
                t * 2e-5 + n_in * 5e-6,
                t * -1e-5 - n_in * 5e-6,
            ] {
                let carried = found.carried(d);
                assert_eq!(c.contacts(&(centre + d), r, &mut out), 1, "at s {s0}");
                let again = out[0];
                let n = carried.normal_out / carried.normal_out.norm();
                let turn = (n.x * again.normal_out.y - n.y * again.normal_out.x).abs();
                worst[0] = worst[0].max((carried.penetration_m - again.penetration_m).abs());
                worst[1] = worst[1].max(turn);
                worst[2] = worst[2].max((found.s_m + found.s_rate.dot(&d) - again.s_m).abs());
            }
        }
        assert!(
            worst[0] < 1e-9 && worst[1] < 5e-6 && worst[2] < 3e-9,
            "penetration {:e} m, normal {:e} rad, arc length {:e} m",
            worst[0],
            worst[1],
            worst[2]
        );
    }

    /// The roughness table's cubic is smooth and its derivatives are its own: its slope is
    /// the offset's rate of change, its curvature the slope's, its third derivative the
    /// curvature's (central differences over 1 µm, within and across the table's cells), and
    /// it is exact at the nodes.
    #[test]
    fn roughness_derivatives_are_those_of_the_interpolated_surface() {
        let c = wp().contour;
        let r = c.roughness();
        let e = 1e-6;
        let mut worst: [f64; 3] = [0.0; 3];
        for k in 0..2000 {
            let s = 0.4 * k as f64 / 2000.0 + 3.7e-6;
            let [_, d, dd, ddd] = r.at_with_derivatives(s);
            let [hm, dm, ddm, _] = r.at_with_derivatives(s - e);
            let [hp, dp, ddp, _] = r.at_with_derivatives(s + e);
            worst[0] = worst[0].max(((hp - hm) / (2.0 * e) - d).abs());
            worst[1] = worst[1].max(((dp - dm) / (2.0 * e) - dd).abs() / 100.0);
            if (s / super::super::roughness::ROUGHNESS_TABLE_STEP_M).fract() > 0.05
                && (s / super::super::roughness::ROUGHNESS_TABLE_STEP_M).fract() < 0.95
            {
                worst[2] = worst[2].max(((ddp - ddm) / (2.0 * e) - ddd).abs() / 1e5);
            }
        }
        for k in 0..100 {
            let s = k as f64 * super::super::roughness::ROUGHNESS_TABLE_STEP_M;
            let (h, d) = r.at(s);
            let (he, de) = r.exact(s);
            assert!((h - he).abs() < 1e-18 && (d - de).abs() < 1e-15, "node {k}");
        }
        assert!(worst.iter().all(|&w| w < 1e-4), "{worst:?}");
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

    /// Without `[fixture]`, the fixture derived from the first segment is the one the thesis
    /// piece's file gives (25 mm off, 12 mm along, 35 mm behind, elbow up).
    #[test]
    fn a_missing_fixture_is_derived_as_the_thesis_pieces_is() {
        let start = THESIS_WORKPIECE_TOML
            .find("[fixture]")
            .expect("fixture section");
        let end = THESIS_WORKPIECE_TOML
            .find("[roughness]")
            .expect("roughness section");
        let bare = format!(
            "{}{}",
            &THESIS_WORKPIECE_TOML[..start],
            &THESIS_WORKPIECE_TOML[end..]
        );
        let derived = Workpiece::from_toml("bare.toml", &bare, 0.77, 0.03).unwrap();
        let given = wp();
        for (d, g) in [
            (derived.fixture.start_tip_mm, given.fixture.start_tip_mm),
            (
                derived.fixture.approach_target_mm,
                given.fixture.approach_target_mm,
            ),
        ] {
            assert!(
                (d[0] - g[0]).abs() < 1e-2 && (d[1] - g[1]).abs() < 1e-2,
                "{d:?} vs {g:?}"
            );
        }
        assert_eq!(derived.fixture.elbow_sign, 1.0);
        // A derived fixture out of reach is refused, naming the field and saying it was derived.
        let at_the_rim = r#"
name = "at the rim of the reach"
[[segment]]
kind = "line"
from_mm = [100.0, 750.0]
to_mm = [-100.0, 750.0]
"#;
        let e = Workpiece::from_toml("rim.toml", at_the_rim, 0.77, 0.03)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rim.toml")
                && e.contains("fixture.approach_target_mm")
                && e.contains("derived")
                && e.contains("reach"),
            "{e}"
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
        let e = crate::error::report(
            &Workpiece::from_toml("w.toml", &unknown, 0.77, 0.03).unwrap_err(),
        );
        assert!(e.contains("w.toml") && e.contains("line"), "{e}");
    }
}
