//! SVG workpieces: the first `<path>` of a drawing, read as the contour.
//!
//! Convention: one SVG user unit is one millimetre, and the drawing's (x, y) is the base
//! frame's (x, −y): SVG's y axis points down, the base frame's up (away from the base), so a
//! drawing viewed as usual shows the workpiece as the arm sees it from above with the base at
//! the drawing's origin. Only the `d` of the first `<path>` element counts, up to its second
//! subpath (a contour is one open chain), with no `transform` applied (one that is present is
//! refused). As in a TOML file, the path is drawn in the order of travel with the workpiece on
//! the right (in the base frame). Lines and circular arcs (`A` with rx = ry) become line and
//! arc segments exactly; quadratic and cubic Béziers and elliptical arcs become line and arc
//! segments within [`SVG_TOLERANCE_MM`]. The `<title>` of the drawing, else the file's name,
//! names the workpiece; there is no roughness and the fixture is derived from the first segment
//! ([`super::Fixture::derived`]).

use super::{Segment, Workpiece};
use crate::error::{FileError, invalid};
use control::Vec2;
use kurbo::{CubicBez, ParamCurve, Point, QuadBez};

/// Largest distance of an imported segment from the curve it replaces, mm.
pub const SVG_TOLERANCE_MM: f64 = 0.05;

/// Deepest halving of one curve while fitting it (2^12 pieces at most).
const MAX_DEPTH: u32 = 12;

impl Workpiece {
    /// Parses an SVG drawing's first `<path>` as a workpiece and validates it as a TOML file
    /// would be; `file` names it in errors.
    pub fn from_svg(
        file: &str,
        text: &str,
        reach_max_m: f64,
        reach_min_m: f64,
    ) -> Result<Self, FileError> {
        let svg_error = |what: String| FileError::Svg {
            file: file.to_string(),
            what,
        };
        let doc =
            roxmltree::Document::parse(text).map_err(|e| svg_error(format!("not XML: {e}")))?;
        let path = doc
            .descendants()
            .find(|n| n.has_tag_name("path"))
            .ok_or_else(|| svg_error("no <path> element: nothing to read as the contour".into()))?;
        if let Some(t) = path
            .ancestors()
            .find_map(|n| n.attribute("transform").map(str::to_owned))
        {
            return Err(invalid(
                file,
                "path transform",
                t,
                "transforms are not applied: flatten them into the path (in Inkscape: Path > \
                 Object to Path, then save with absolute coordinates)",
            ));
        }
        let d = path
            .attribute("d")
            .ok_or_else(|| svg_error("the first <path> has no d attribute".into()))?;
        let name = doc
            .descendants()
            .find(|n| n.has_tag_name("title"))
            .and_then(|n| n.text())
            .map(|t| t.trim().to_string())
            .filter(|t| !t.is_empty())
            .unwrap_or_else(|| file.to_string());
        let segments = segments_of(file, d)?;
        Self::validated(file, name, None, None, segments, reach_max_m, reach_min_m)
    }
}

/// The segments (base frame, m) of a path's first subpath.
fn segments_of(file: &str, d: &str) -> Result<Vec<Segment>, FileError> {
    let mut out = Vec::new();
    let mut start = Point::ZERO; // of the subpath, SVG frame, mm
    let mut cur = Point::ZERO;
    let mut last_ctrl: Option<(Point, bool)> = None; // (control point, was cubic)
    let mut moves = 0;
    for (k, seg) in svgtypes::PathParser::from(d).enumerate() {
        let seg =
            seg.map_err(|e| invalid(file, "path d", format!("command {}", k + 1), e.to_string()))?;
        use svgtypes::PathSegment as S;
        let rel = |abs: bool, x: f64, y: f64| {
            if abs {
                Point::new(x, y)
            } else {
                Point::new(cur.x + x, cur.y + y)
            }
        };
        let mut ctrl = None;
        match seg {
            S::MoveTo { abs, x, y } => {
                moves += 1;
                if moves > 1 {
                    break; // the contour is the first subpath
                }
                cur = rel(abs, x, y);
                start = cur;
            }
            S::LineTo { abs, x, y } => {
                let p = rel(abs, x, y);
                line(&mut out, cur, p);
                cur = p;
            }
            S::HorizontalLineTo { abs, x } => {
                let p = Point::new(if abs { x } else { cur.x + x }, cur.y);
                line(&mut out, cur, p);
                cur = p;
            }
            S::VerticalLineTo { abs, y } => {
                let p = Point::new(cur.x, if abs { y } else { cur.y + y });
                line(&mut out, cur, p);
                cur = p;
            }
            S::CurveTo {
                abs,
                x1,
                y1,
                x2,
                y2,
                x,
                y,
            } => {
                let (c1, c2, p) = (rel(abs, x1, y1), rel(abs, x2, y2), rel(abs, x, y));
                fit(&mut out, CubicBez::new(cur, c1, c2, p), 0);
                ctrl = Some((c2, true));
                cur = p;
            }
            S::SmoothCurveTo { abs, x2, y2, x, y } => {
                let c1 = match last_ctrl {
                    Some((c, true)) => reflect(c, cur),
                    _ => cur,
                };
                let (c2, p) = (rel(abs, x2, y2), rel(abs, x, y));
                fit(&mut out, CubicBez::new(cur, c1, c2, p), 0);
                ctrl = Some((c2, true));
                cur = p;
            }
            S::Quadratic { abs, x1, y1, x, y } => {
                let (c, p) = (rel(abs, x1, y1), rel(abs, x, y));
                fit(&mut out, QuadBez::new(cur, c, p).raise(), 0);
                ctrl = Some((c, false));
                cur = p;
            }
            S::SmoothQuadratic { abs, x, y } => {
                let c = match last_ctrl {
                    Some((c, false)) => reflect(c, cur),
                    _ => cur,
                };
                let p = rel(abs, x, y);
                fit(&mut out, QuadBez::new(cur, c, p).raise(), 0);
                ctrl = Some((c, false));
                cur = p;
            }
            S::EllipticalArc {
                abs,
                rx,
                ry,
                x_axis_rotation,
                large_arc,
                sweep,
                x,
                y,
            } => {
                let p = rel(abs, x, y);
                let svg_arc = kurbo::SvgArc {
                    from: cur,
                    to: p,
                    radii: kurbo::Vec2::new(rx, ry),
                    x_rotation: x_axis_rotation.to_radians(),
                    large_arc,
                    sweep,
                };
                match kurbo::Arc::from_svg_arc(&svg_arc) {
                    None => line(&mut out, cur, p),
                    Some(a) if (a.radii.x - a.radii.y).abs() <= 1e-9 * a.radii.x.max(1.0) => {
                        // Circular: exact. Base frame: y flipped, so angles and sweep too.
                        let start_rad = -(a.start_angle + a.x_rotation);
                        out.push(Segment::Arc {
                            center: to_base(a.center),
                            radius: a.radii.x * 1e-3,
                            start_rad,
                            sweep_rad: -a.sweep_angle,
                        });
                    }
                    Some(a) => {
                        let mut from = cur;
                        a.to_cubic_beziers(0.01 * SVG_TOLERANCE_MM, |c1, c2, q| {
                            fit(&mut out, CubicBez::new(from, c1, c2, q), 0);
                            from = q;
                        });
                    }
                }
                cur = p;
            }
            S::ClosePath { .. } => {
                line(&mut out, cur, start);
                break; // a closed outline ends the contour
            }
        }
        last_ctrl = ctrl;
    }
    if out.is_empty() {
        return Err(invalid(
            file,
            "path d",
            d.chars().take(40).collect::<String>(),
            "the first subpath draws nothing",
        ));
    }
    Ok(out)
}

fn reflect(c: Point, about: Point) -> Point {
    Point::new(2.0 * about.x - c.x, 2.0 * about.y - c.y)
}

/// SVG (mm, y down) to the base frame (m, y up).
fn to_base(p: Point) -> Vec2 {
    Vec2::new(p.x, -p.y) * 1e-3
}

fn line(out: &mut Vec<Segment>, a: Point, b: Point) {
    if a.distance(b) > 1e-9 {
        out.push(Segment::Line {
            a: to_base(a),
            b: to_base(b),
        });
    }
}

/// Appends line or arc segments within [`SVG_TOLERANCE_MM`] of the cubic `c` (SVG frame, mm),
/// halving it where one segment will not do.
fn fit(out: &mut Vec<Segment>, c: CubicBez, depth: u32) {
    let samples = 16;
    let pts: Vec<Point> = (0..=samples)
        .map(|k| c.eval(f64::from(k) / f64::from(samples)))
        .collect();
    let (a, b) = (c.p0, c.p3);
    // A line, if every sample is within tolerance of the chord.
    let chord = b - a;
    let len = chord.hypot();
    if len > 1e-9 {
        let off = |p: &Point| ((*p - a).cross(chord) / len).abs();
        if pts.iter().all(|p| off(p) <= SVG_TOLERANCE_MM) && along_chord(&pts, a, chord) {
            line(out, a, b);
            return;
        }
    }
    // An arc through the ends and the middle, if every sample is within tolerance of it.
    if let Some((center, r)) = circle_through(a, c.eval(0.5), b)
        && r < 1e5
        && pts
            .iter()
            .all(|p| (p.distance(center) - r).abs() <= SVG_TOLERANCE_MM)
    {
        let ang = |p: Point| (p.y - center.y).atan2(p.x - center.x);
        // Unwrap the sampled angles: the sweep is their sum of steps, each under a half turn.
        let mut sweep = 0.0;
        let mut monotone = true;
        for w in pts.windows(2) {
            let mut step = ang(w[1]) - ang(w[0]);
            step -= 2.0 * core::f64::consts::PI * (step / (2.0 * core::f64::consts::PI)).round();
            if sweep * step < 0.0 {
                monotone = false;
            }
            sweep += step;
        }
        if monotone && sweep.abs() > 1e-9 {
            out.push(Segment::Arc {
                center: to_base(center),
                radius: r * 1e-3,
                start_rad: -ang(a),
                sweep_rad: -sweep,
            });
            return;
        }
    }
    if depth >= MAX_DEPTH {
        line(out, a, b);
        return;
    }
    let (l, r) = c.subdivide();
    fit(out, l, depth + 1);
    fit(out, r, depth + 1);
}

/// Whether the samples progress along the chord (no doubling back).
fn along_chord(pts: &[Point], a: Point, chord: kurbo::Vec2) -> bool {
    let t: Vec<f64> = pts.iter().map(|p| (*p - a).dot(chord)).collect();
    t.windows(2).all(|w| w[1] >= w[0] - 1e-12)
}

/// The circle through three points: (centre, radius); `None` if they are collinear.
fn circle_through(a: Point, b: Point, c: Point) -> Option<(Point, f64)> {
    let d = 2.0 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
    if d.abs() < 1e-12 {
        return None;
    }
    let (a2, b2, c2) = (
        a.to_vec2().hypot2(),
        b.to_vec2().hypot2(),
        c.to_vec2().hypot2(),
    );
    let center = Point::new(
        (a2 * (b.y - c.y) + b2 * (c.y - a.y) + c2 * (a.y - b.y)) / d,
        (a2 * (c.x - b.x) + b2 * (a.x - c.x) + c2 * (b.x - a.x)) / d,
    );
    Some((center, center.distance(a)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(svg: &str) -> Result<Workpiece, FileError> {
        Workpiece::from_svg("t.svg", svg, 0.77, 0.03)
    }

    /// A cubic Bézier is replaced by lines and arcs that stay within the tolerance of it, and
    /// the result joins end to end (else validation would refuse it).
    #[test]
    fn beziers_become_segments_within_tolerance() {
        let d = "M 150 -480 C 100 -560, 0 -400, -150 -480";
        let w = wp(&format!(
            r#"<svg xmlns="http://www.w3.org/2000/svg"><path d="{d}"/></svg>"#
        ))
        .expect("valid");
        let c = CubicBez::new(
            (150.0, -480.0),
            (100.0, -560.0),
            (0.0, -400.0),
            (-150.0, -480.0),
        );
        let mut worst: f64 = 0.0;
        for k in 0..=2000 {
            let p = c.eval(f64::from(k) / 2000.0);
            let (_, _, dist) = w.contour.closest_point(&to_base(p));
            worst = worst.max(dist * 1e3);
        }
        assert!(worst <= SVG_TOLERANCE_MM + 1e-6, "{worst} mm off the curve");
        assert!(
            w.contour
                .segments()
                .iter()
                .any(|s| matches!(s, Segment::Arc { .. })),
            "arcs are used"
        );
        assert!(
            w.contour.segments().len() < 40,
            "{}",
            w.contour.segments().len()
        );
    }

    #[test]
    fn bad_drawings_are_refused_with_the_reason() {
        let e = |svg: &str| wp(svg).unwrap_err().to_string();
        assert!(e("<svg>").contains("not XML"));
        assert!(e("<svg xmlns=\"http://www.w3.org/2000/svg\"/>").contains("no <path>"));
        let t = e(r#"<svg><g transform="scale(2)"><path d="M 0 -500 L -100 -500"/></g></svg>"#);
        assert!(t.contains("transform") && t.contains("scale(2)"), "{t}");
        let bad = e(r#"<svg><path d="M 0 -500 L x"/></svg>"#);
        assert!(bad.contains("t.svg") && bad.contains("path d"), "{bad}");
    }
}
