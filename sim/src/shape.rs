//! The workpiece's shape as the controller measured it (after the thesis's reference \[5\]): the
//! tool centre's path from the encoders moved by the tool radius along the estimated contact
//! normal θ_n, a point every [`SHAPE_SPACING_M`] of the recovered contour while (2.46) updates
//! θ_n (the measured force says contact and the estimator's gate is open). Exported as a workpiece file that `--workpiece` loads
//! ([`RecoveredShape::to_toml`], [`RecoveredShape::to_svg`]) and measured against the true
//! contour (`shape_error_rms_mm`, `shape_error_max_mm`; the truth is used for those metrics
//! only).

use crate::sample::Sample;
use crate::workpiece::{Contour, FIXTURE_ALONG_MM, FIXTURE_BEHIND_MM, SVG_TOLERANCE_MM};
use control::{Phase, Vec2};
use std::fmt::Write as _;
use std::sync::Arc;

/// Spacing of the recovered points along the recovered contour, m. The errors are taken over
/// these points, so they weigh each millimetre of the shape alike, however long the tool took
/// over it.
pub const SHAPE_SPACING_M: f64 = 0.25e-3;

/// Largest distance of an exported line from the recovered points it replaces, mm (as an SVG
/// import's tolerance).
pub const SHAPE_EXPORT_TOLERANCE_MM: f64 = SVG_TOLERANCE_MM;

/// Shortest line an exported file may hold, mm (a workpiece file's lower bound).
const MIN_LINE_MM: f64 = 0.1;

/// The estimated contact point: the tool centre `tip` moved by `tool_radius_m` along the
/// estimated normal `theta_n_rad` (which points from the tool into the workpiece). The window,
/// Rerun and the recovered shape all take it from here.
#[inline]
pub fn estimated_contact_point(tip: Vec2, theta_n_rad: f64, tool_radius_m: f64) -> Vec2 {
    tip + Vec2::new(theta_n_rad.cos(), theta_n_rad.sin()) * tool_radius_m
}

/// Collects the recovered shape of one run, tick by tick, and its error against the true
/// contour.
#[derive(Clone, Debug)]
pub struct ShapeTrace {
    /// The true contour, for the error metrics only.
    truth: Arc<Contour>,
    tool_radius_m: f64,
    points: Vec<Vec2>,
    /// The sign of the commanded direction of the first tracked tick (+1 toward larger arc
    /// length of the file's contour).
    direction: f64,
    sum_err2: f64,
    max_err: f64,
}

impl ShapeTrace {
    /// An empty trace for a tool of `tool_radius_m` on `truth`.
    pub fn new(truth: Arc<Contour>, tool_radius_m: f64) -> Self {
        Self {
            truth,
            tool_radius_m,
            points: Vec::new(),
            direction: 0.0,
            sum_err2: 0.0,
            max_err: 0.0,
        }
    }

    /// Takes a tick: a point if it is a tracking tick on which (2.46) updates θ_n (in contact
    /// by the measured force, the estimator's gate open) and its contact point is
    /// [`SHAPE_SPACING_M`] from the last point.
    pub fn push(&mut self, s: &Sample) {
        let t = &s.tel;
        // Only while the estimator learns the normal (gate open, in contact): before the tool
        // moves the commanded way after first contact, θ_n is (2.47)'s first guess and the
        // point swings with it.
        if t.phase != Phase::Tracking || !t.estimator_updating {
            return;
        }
        if self.direction == 0.0 {
            self.direction = if t.v_c_target_m_s < 0.0 { -1.0 } else { 1.0 };
        }
        let p = estimated_contact_point(
            Vec2::new(t.tip_x_m, t.tip_y_m),
            t.theta_n_rad,
            self.tool_radius_m,
        );
        if self
            .points
            .last()
            .is_some_and(|last| (p - last).norm() < SHAPE_SPACING_M)
        {
            return;
        }
        let err = self.truth.closest_point(&p).2;
        self.sum_err2 += err * err;
        self.max_err = self.max_err.max(err);
        self.points.push(p);
    }

    /// RMS distance of the points from the true contour, mm (`None` without points).
    pub fn error_rms_mm(&self) -> Option<f64> {
        (!self.points.is_empty()).then(|| (self.sum_err2 / self.points.len() as f64).sqrt() * 1e3)
    }

    /// Largest distance of a point from the true contour, mm (`None` without points).
    pub fn error_max_mm(&self) -> Option<f64> {
        (!self.points.is_empty()).then_some(self.max_err * 1e3)
    }

    /// The points so far, in the order the tool met them, m.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// The shape so far.
    pub fn shape(&self) -> RecoveredShape {
        RecoveredShape {
            points_m: self.points.clone(),
            direction: self.direction,
            error_rms_mm: self.error_rms_mm(),
            error_max_mm: self.error_max_mm(),
        }
    }
}

/// A run's recovered shape: its points and errors, and its export as a workpiece file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecoveredShape {
    /// The recovered points, in the order the tool met them, m.
    pub points_m: Vec<Vec2>,
    /// +1 if the tool travelled the file's contour toward larger arc length, -1 the other way
    /// (0 if it never tracked).
    pub direction: f64,
    /// `shape_error_rms_mm`.
    pub error_rms_mm: Option<f64>,
    /// `shape_error_max_mm`.
    pub error_max_mm: Option<f64>,
}

/// Why a recovered shape cannot be written as a workpiece.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeExportError(pub String);

impl std::fmt::Display for ShapeExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ShapeExportError {}

impl RecoveredShape {
    /// The exported polyline, mm: the points in the workpiece file's order (travel toward
    /// larger arc length, the workpiece on the right), thinned by Douglas-Peucker to within
    /// [`SHAPE_EXPORT_TOLERANCE_MM`], loops cut out at their crossing (where the tool stood
    /// at a corner while the estimated normal swung back and forth, the contact point's path
    /// crosses itself; a workpiece may not), no line shorter than 0.1 mm. The hooks at either
    /// end (the first estimate of θ_n settling, the last one at the end) are cut off, and a
    /// vertex where the path turns back on itself (by more than 160°, or by more than 120°
    /// next to a line under 1 mm: the lip the lagging estimate leaves at an outside corner) is
    /// dropped.
    pub fn polyline_mm(&self) -> Vec<[f64; 2]> {
        let mut pts: Vec<Vec2> = self.points_m.iter().map(|p| p * 1e3).collect();
        if self.direction < 0.0 {
            pts.reverse();
        }
        let kept = without_spikes(without_loops(douglas_peucker(
            &without_hooks(pts),
            SHAPE_EXPORT_TOLERANCE_MM,
        )));
        let mut out: Vec<Vec2> = Vec::with_capacity(kept.len());
        for (k, p) in kept.iter().enumerate() {
            let last_point = k + 1 == kept.len();
            match out.last() {
                Some(q) if (p - q).norm() < MIN_LINE_MM => {
                    if last_point && out.len() > 1 {
                        // Keep the true end: move the previous kept point's line onto it.
                        out.pop();
                        out.push(*p);
                    }
                }
                _ => out.push(*p),
            }
        }
        out.iter().map(|p| [p.x, p.y]).collect()
    }

    /// The approach target for the recovered contour: [`FIXTURE_BEHIND_MM`] behind it at
    /// [`FIXTURE_ALONG_MM`] along it (as a file without `[fixture]` gets one, but along the
    /// polyline rather than its first short line); `None` for a polyline under twice that long.
    fn approach_target_mm(poly: &[[f64; 2]]) -> Option<[f64; 2]> {
        let total: f64 = poly
            .windows(2)
            .map(|w| Vec2::new(w[1][0] - w[0][0], w[1][1] - w[0][1]).norm())
            .sum();
        if total < 2.0 * FIXTURE_ALONG_MM {
            return None;
        }
        let mut along = 0.0;
        for w in poly.windows(2) {
            let (a, b) = (Vec2::new(w[0][0], w[0][1]), Vec2::new(w[1][0], w[1][1]));
            let len = (b - a).norm();
            if along + len >= FIXTURE_ALONG_MM {
                let t = (b - a) / len;
                let p = a + t * (FIXTURE_ALONG_MM - along);
                let n = Vec2::new(t.y, -t.x); // into the workpiece, on the right
                return Some([p.x + n.x * FIXTURE_BEHIND_MM, p.y + n.y * FIXTURE_BEHIND_MM]);
            }
            along += len;
        }
        None
    }

    fn check_exportable(poly: &[[f64; 2]]) -> Result<(), ShapeExportError> {
        if poly.len() < 2 {
            return Err(ShapeExportError(format!(
                "the run recovered {} point(s) of the shape: it never tracked the contour in \
                 contact, so there is no shape to write",
                poly.len()
            )));
        }
        Ok(())
    }

    /// The shape as a workpiece TOML file (lines only, no roughness: the roughness is in the
    /// points). Its fixture keeps the measured piece's start pose (`fixture`, which the joint
    /// move reached clear of it) and heads 35 mm behind the recovered contour 12 mm along it;
    /// a contour under 24 mm gets none (the fixture of a file without one). `name` names the
    /// workpiece; `header` lines become comments.
    pub fn to_toml(
        &self,
        name: &str,
        fixture: &crate::Fixture,
        header: &[String],
    ) -> Result<String, ShapeExportError> {
        let poly = self.polyline_mm();
        Self::check_exportable(&poly)?;
        let mut t = String::new();
        for h in header {
            let _ = writeln!(t, "# {h}");
        }
        let _ = writeln!(t, "\nname = {}", toml_string(name));
        if let Some(target) = Self::approach_target_mm(&poly) {
            let start = fixture.start_tip_mm;
            let _ = writeln!(
                t,
                "\n[fixture]\nstart_tip_mm = [{:.4}, {:.4}]\napproach_target_mm = [{:.4}, {:.4}]\nelbow_sign = {:.1}",
                start[0], start[1], target[0], target[1], fixture.elbow_sign
            );
        }
        for w in poly.windows(2) {
            let _ = writeln!(
                t,
                "\n[[segment]]\nkind = \"line\"\nfrom_mm = [{:.4}, {:.4}]\nto_mm = [{:.4}, {:.4}]",
                w[0][0], w[0][1], w[1][0], w[1][1]
            );
        }
        Ok(t)
    }

    /// The shape as an SVG drawing that `--workpiece` reads (one user unit a millimetre, the
    /// drawing's y the base frame's -y; see the SVG workpiece convention), with the title
    /// `name`.
    pub fn to_svg(&self, name: &str) -> Result<String, ShapeExportError> {
        let poly = self.polyline_mm();
        Self::check_exportable(&poly)?;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &poly {
            let q = [p[0], -p[1]];
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let pad = 10.0;
        let mut d = String::new();
        for (k, p) in poly.iter().enumerate() {
            let _ = write!(
                d,
                "{}{:.4} {:.4}",
                if k == 0 { "M " } else { " L " },
                p[0],
                -p[1]
            );
        }
        Ok(format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"{:.3} {:.3} {:.3} {:.3}\" \
             width=\"{:.3}mm\" height=\"{:.3}mm\">\n<title>{}</title>\n<path d=\"{d}\" \
             fill=\"none\" stroke=\"black\" stroke-width=\"0.3\"/>\n</svg>\n",
            lo[0] - pad,
            lo[1] - pad,
            hi[0] - lo[0] + 2.0 * pad,
            hi[1] - lo[1] + 2.0 * pad,
            hi[0] - lo[0] + 2.0 * pad,
            hi[1] - lo[1] + 2.0 * pad,
            xml_escape(name)
        ))
    }
}

impl RecoveredShape {
    /// The comment lines a written shape file starts with: where it came from (`made_by`, e.g.
    /// "contourlab run (P+DOB, seed 1)"), when (`date`), its points and its errors.
    pub fn header(&self, workpiece_name: &str, made_by: &str, date: &str) -> Vec<String> {
        let fmt = |e: Option<f64>| e.map_or("-".to_string(), |e| format!("{e:.3}"));
        vec![
            format!(
                "The shape of \"{workpiece_name}\" as the controller measured it: {made_by}, {date}."
            ),
            format!(
                "{} points every {} mm, against the true contour: {} mm RMS, {} mm at most.",
                self.points_m.len(),
                SHAPE_SPACING_M * 1e3,
                fmt(self.error_rms_mm),
                fmt(self.error_max_mm)
            ),
        ]
    }

    /// Writes the shape of a run on `workpiece` to `path` (must not exist) as a workpiece
    /// file, TOML or SVG by its extension, named "NAME as measured"; checked first as
    /// `--workpiece` reads it on the rig `plant` (its reach and the joint move to the start),
    /// so that a file a run could not use is not left behind. Returns the number of lines
    /// written.
    pub fn write_file(
        &self,
        path: &std::path::Path,
        workpiece: &crate::Workpiece,
        header: &[String],
        plant: &crate::PlantParams,
    ) -> Result<usize, ShapeExportError> {
        let (reach_max_m, reach_min_m) = plant.workpiece_reach_m();
        let file = path.display().to_string();
        let err = |what: String| ShapeExportError(format!("{file}: {what}; nothing written"));
        let svg = match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("toml") => false,
            Some("svg") => true,
            _ => {
                return Err(err(
                    "the extension must be .toml or .svg (a workpiece file)".into(),
                ));
            }
        };
        let name = format!("{} as measured", workpiece.name);
        let text = if svg {
            self.to_svg(&name)
        } else {
            self.to_toml(&name, &workpiece.fixture, header)
        }
        .map_err(|e| err(e.0))?;
        let loaded = if svg {
            crate::Workpiece::from_svg(&file, &text, reach_max_m, reach_min_m)
        } else {
            crate::Workpiece::from_toml(&file, &text, reach_max_m, reach_min_m)
        }
        .and_then(|w| w.check_start_move(&file, plant).map(|()| w))
        .map_err(|e| {
            err(format!(
                "the measured shape is not a workpiece a run can use: {}{}",
                crate::report(&e),
                if svg {
                    " (an SVG has no fixture; as .toml it keeps one)"
                } else {
                    ""
                }
            ))
        })?;
        let mut f =
            crate::sink::create_new(path).map_err(|e| ShapeExportError(crate::report(&e)))?;
        std::io::Write::write_all(&mut f, text.as_bytes())
            .map_err(|e| ShapeExportError(format!("{file}: write failed: {e}")))?;
        Ok(loaded.contour.segments().len())
    }
}

/// A TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Where the chords `a0-a1` and `b0-b1` cross (strictly inside both), if they do.
fn crossing(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> Option<Vec2> {
    let (r, q) = (a1 - a0, b1 - b0);
    let den = r.x * q.y - r.y * q.x;
    if den.abs() < 1e-18 {
        return None;
    }
    let w = b0 - a0;
    let t = (w.x * q.y - w.y * q.x) / den;
    let u = (w.x * r.y - w.y * r.x) / den;
    (t > 0.0 && t < 1.0 && u > 0.0 && u < 1.0).then(|| a0 + r * t)
}

/// Length over which the ends are searched for a hook, mm.
const HOOK_SEARCH_MM: f64 = 5.0;
/// Turn at a vertex beyond which it is a spike (the path doubling back; the sharpest corner
/// shipped turns by 150°), rad.
const SPIKE_TURN_RAD: f64 = 160.0 * core::f64::consts::PI / 180.0;

/// `pts` with the hook at either end cut off: within the first (last) 5 mm, the points before
/// the one furthest back along the chord of those 5 mm (after the one furthest on).
fn without_hooks(pts: Vec<Vec2>) -> Vec<Vec2> {
    let start_of = |pts: &[Vec2]| -> usize {
        let Some(k) = pts
            .iter()
            .position(|p| (p - pts[0]).norm() >= HOOK_SEARCH_MM)
        else {
            return 0;
        };
        let d = (pts[k] - pts[0]).normalize();
        (0..=k)
            .min_by(|&a, &b| {
                (pts[a] - pts[0])
                    .dot(&d)
                    .total_cmp(&(pts[b] - pts[0]).dot(&d))
            })
            .unwrap_or(0)
    };
    if pts.len() < 3 {
        return pts;
    }
    let first = start_of(&pts);
    let mut rest: Vec<Vec2> = pts[first..].iter().rev().copied().collect();
    let last = start_of(&rest);
    rest.drain(..last);
    rest.reverse();
    rest
}

/// A turn beyond which a vertex next to a line under [`LIP_MM`] is a lip, rad: where the tool
/// pivots on an outside corner, the estimated contact point runs on past the corner along the
/// face it leaves (by the tool radius times the estimate's lag) and comes back, and a run on
/// the written shape would catch on that lip.
const LIP_TURN_RAD: f64 = 120.0 * core::f64::consts::PI / 180.0;
/// The longest line a lip or a kink has, mm.
const LIP_MM: f64 = 1.0;
/// A concave turn beyond which a vertex next to a line under [`LIP_MM`] is a kink, rad: a
/// notch under a millimetre that a 10 mm tool cannot have measured (it cannot reach into it),
/// left where the estimate wobbled at a corner, and which a run on the written shape would
/// wedge in.
const KINK_TURN_RAD: f64 = 30.0 * core::f64::consts::PI / 180.0;

/// `pts` without the vertices where the path turns back on itself: by more than 160°, or by
/// more than 120° next to a line under 1 mm (a lip); and without concave turns of more than
/// 30° next to a line under 1 mm (a kink).
fn without_spikes(mut pts: Vec<Vec2>) -> Vec<Vec2> {
    let mut i = 1;
    while i + 1 < pts.len() {
        let (a, b) = (pts[i] - pts[i - 1], pts[i + 1] - pts[i]);
        let turn = libm::atan2(a.x * b.y - a.y * b.x, a.dot(&b)).abs();
        let short = a.norm().min(b.norm()) < LIP_MM;
        // Positive: a left turn, away from the workpiece on the right: concave.
        let concave = a.x * b.y - a.y * b.x > 0.0;
        if turn > SPIKE_TURN_RAD
            || (short && turn > LIP_TURN_RAD)
            || (short && concave && turn > KINK_TURN_RAD)
        {
            pts.remove(i);
            i = i.saturating_sub(1).max(1);
        } else {
            i += 1;
        }
    }
    pts
}

/// `pts` with every loop cut out: where line `i` crosses a later line `j`, the points between
/// are replaced by the crossing.
fn without_loops(mut pts: Vec<Vec2>) -> Vec<Vec2> {
    let mut i = 0;
    while i + 1 < pts.len() {
        let cut = (i + 2..pts.len().saturating_sub(1))
            .rev()
            .find_map(|j| crossing(pts[i], pts[i + 1], pts[j], pts[j + 1]).map(|x| (j, x)));
        if let Some((j, x)) = cut {
            pts.splice(i + 1..=j, [x]);
        }
        i += 1;
    }
    pts
}

/// The points of `pts` that Douglas-Peucker keeps within `tol` (first and last always).
fn douglas_peucker(pts: &[Vec2], tol: f64) -> Vec<Vec2> {
    if pts.len() < 3 {
        return pts.to_vec();
    }
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let (pa, pb) = (pts[a], pts[b]);
        let ab = pb - pa;
        let len2 = ab.norm_squared();
        let mut worst = (0.0, a);
        for (i, p) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d = if len2 > 0.0 {
                let u = ((p - pa).dot(&ab) / len2).clamp(0.0, 1.0);
                (p - (pa + ab * u)).norm()
            } else {
                (p - pa).norm()
            };
            if d > worst.0 {
                worst = (d, i);
            }
        }
        if worst.0 > tol {
            keep[worst.1] = true;
            stack.push((a, worst.1));
            stack.push((worst.1, b));
        }
    }
    pts.iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn douglas_peucker_keeps_corners_and_drops_collinear_points() {
        let mut pts: Vec<Vec2> = (0..=10).map(|i| Vec2::new(f64::from(i), 0.0)).collect();
        pts.extend((1..=10).map(|i| Vec2::new(10.0, f64::from(i))));
        let kept = douglas_peucker(&pts, 0.05);
        assert_eq!(
            kept,
            vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(10.0, 0.0),
                Vec2::new(10.0, 10.0)
            ]
        );
        // A bump above the tolerance stays.
        pts[5].y = 0.2;
        let kept = douglas_peucker(&pts, 0.05);
        assert!(kept.contains(&Vec2::new(5.0, 0.2)), "{kept:?}");
        // Below it, it goes.
        pts[5].y = 0.04;
        assert_eq!(douglas_peucker(&pts, 0.05).len(), 3);
    }

    #[test]
    fn a_loop_is_cut_out_at_its_crossing() {
        let v = |x: f64, y: f64| Vec2::new(x, y);
        // Along x, a loop back over the line, then on along x.
        let pts = vec![
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(2.0, 1.0),
            v(1.0, 1.0),
            v(1.0, -1.0),
            v(3.0, -1.0),
        ];
        assert_eq!(
            without_loops(pts),
            vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, -1.0), v(3.0, -1.0)]
        );
        let straight = vec![v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.5)];
        assert_eq!(without_loops(straight.clone()), straight);
    }

    #[test]
    fn hooks_at_the_ends_and_spikes_go() {
        let v = |x: f64, y: f64| Vec2::new(x, y);
        // Back 1 mm, then on along x for 10 mm, then a 1 mm hook back at the end.
        let mut pts = vec![v(0.0, 0.0), v(-1.0, 0.1)];
        pts.extend((0..=10).map(|i| v(f64::from(i), 0.2)));
        pts.push(v(9.0, 0.3));
        let kept = without_hooks(pts);
        assert_eq!(kept.first(), Some(&v(-1.0, 0.1)));
        assert_eq!(kept.last(), Some(&v(10.0, 0.2)));
        let spiky = vec![v(0.0, 0.0), v(2.0, 0.0), v(1.0, 0.01), v(3.0, 0.0)];
        assert_eq!(
            without_spikes(spiky),
            vec![v(0.0, 0.0), v(1.0, 0.01), v(3.0, 0.0)]
        );
        // A lip at a 90° corner goes; the corner stays; a wedge of 150° with long faces stays.
        let lip = vec![v(5.0, 0.0), v(-0.6, 0.0), v(0.0, 0.1), v(0.0, 5.0)];
        assert_eq!(
            without_spikes(lip),
            vec![v(5.0, 0.0), v(0.0, 0.1), v(0.0, 5.0)]
        );
        // A concave kink of 35° next to a short line goes (the workpiece on the right of travel
        // along -x is above: a left turn bends away from it, an inside corner); a convex one of
        // the same size stays.
        let kink = vec![v(5.0, 0.0), v(0.0, 0.0), v(-0.5, -0.35), v(-5.0, -0.35)];
        assert_eq!(
            without_spikes(kink),
            vec![v(5.0, 0.0), v(-0.5, -0.35), v(-5.0, -0.35)]
        );
        let convex = vec![v(5.0, 0.0), v(0.0, 0.0), v(-0.5, 0.35), v(-3.5, 2.45)];
        assert_eq!(without_spikes(convex.clone()), convex);
        let a = 150f64.to_radians();
        let wedge = vec![v(5.0, 0.0), v(0.0, 0.0), v(-5.0 * a.cos(), 5.0 * a.sin())];
        assert_eq!(without_spikes(wedge.clone()), wedge);
    }

    #[test]
    fn the_contact_point_is_the_centre_moved_along_the_normal() {
        let p = estimated_contact_point(Vec2::new(0.1, 0.4), core::f64::consts::FRAC_PI_2, 0.01);
        assert!((p - Vec2::new(0.1, 0.41)).norm() < 1e-15);
    }

    #[test]
    fn an_empty_shape_is_refused_with_the_reason() {
        let e = RecoveredShape::default()
            .to_toml(
                "x",
                &crate::Fixture::derived(&crate::Segment::Line {
                    a: Vec2::new(0.0, 0.5),
                    b: Vec2::new(0.1, 0.5),
                }),
                &[],
            )
            .expect_err("no points");
        assert!(e.0.contains("never tracked"), "{e}");
    }
}
