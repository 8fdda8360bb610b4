//! The contour of a workpiece, ready for contact queries.

use super::roughness::Roughness;
use super::segment::Segment;
use control::Vec2;
use control::math::atan2;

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
    /// How the normal turns as the tool centre moves, 1/m: moving it by `d` turns `normal_out`
    /// by the angle `normal_rate · d` (toward `(-n.y, n.x)`). For a point (a corner) at
    /// distance D, 1/D along the tangent; for an arc, its curvature at the tool centre's
    /// distance; for the rough surface, the slope's change along the contour.
    pub normal_rate: Vec2,
    /// How the contact point's arc length moves as the tool centre moves, m/m: moving it by
    /// `d` moves `s_m` by `s_rate · d` (zero for a point contact: a corner or an end).
    pub s_rate: Vec2,
    /// How the penetration falls as the tool centre moves, to first order: moving it by `d`
    /// lowers `penetration_m` by `pen_normal · d`. On a face, the nominal outward normal less
    /// the rough surface's slope times `s_rate` (the penetration is the nominal surface's
    /// clearance less the roughness's offset at the contact point's arc length); at a point
    /// contact, `normal_out`.
    pub pen_normal: Vec2,
    /// The penetration's second-order term: moving the tool centre by `d` lowers it by a
    /// further `½ pen_curvature (pen_dir · d)²`, with `pen_dir` a unit vector across the
    /// normal. On a face, the nominal surface's curvature at the tool centre's distance less
    /// the rough surface's curvature along it; at a point contact, 1/D.
    pub pen_curvature: f64,
    /// The direction of [`Contact::pen_curvature`]'s term (unit, across the normal).
    pub pen_dir: Vec2,
    /// How the rate of the normal's turn changes along a face, 1/m²: moving the tool centre by
    /// `d` turns the normal by a further `½ normal_rate2 (s_rate · d)²` (the rough surface's
    /// third derivative; zero for a point contact).
    pub normal_rate2: f64,
    /// How far the tool centre may move from where the contact was found and still touch the
    /// same face in the same way, m: the distance to the nearer end of the segment, measured
    /// as the tool centre moves (zero for a point contact, whose kind changes as soon as the
    /// centre crosses into a face's region). The plant holds a tick's contact candidates over
    /// the next ticks only within this distance of where they were found
    /// ([`crate::PlantParams::contact_hold_m`]).
    pub hold_m: f64,
}

/// A contact carried to a tool displaced from where it was found ([`Contact::carried`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarriedContact {
    /// Penetration there, m (> 0 in contact).
    pub penetration_m: f64,
    /// The outward normal there (turned, not renormalised: unit to second order).
    pub normal_out: Vec2,
    /// The tangent where the contact was found, `(-n.y, n.x)` of its `normal_out`.
    pub across: Vec2,
}

impl Contact {
    /// The contact to second order in the displacement `disp` of the tool centre from where
    /// it was found: the normal turns by the angle `normal_rate · disp` (and, along a face,
    /// `½ normal_rate2 (s_rate · disp)²`), and the penetration bends with it. The plant's one penetration: its contact forces and its check that the
    /// contacts stay the same over a midpoint step both use this.
    #[inline]
    pub fn carried(&self, disp: Vec2) -> CarriedContact {
        let across = Vec2::new(-self.normal_out.y, self.normal_out.x);
        let along = self.s_rate.dot(&disp);
        let turn = self.normal_rate.dot(&disp) + 0.5 * self.normal_rate2 * along * along;
        CarriedContact {
            penetration_m: self.penetration_at(disp),
            normal_out: self.normal_out + across * turn,
            across,
        }
    }

    /// The penetration of [`Contact::carried`] alone, m.
    #[inline]
    pub fn penetration_at(&self, disp: Vec2) -> f64 {
        let bend = self.pen_dir.dot(&disp);
        self.penetration_m - self.pen_normal.dot(&disp) - 0.5 * self.pen_curvature * bend * bend
    }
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
    /// 1 / the squared distance from start to end (a line's closest point by a product), 1/m².
    inv_length2: f64,
    /// At a convex joint with the previous segment (the contour turns right there, toward the
    /// workpiece, by more than [`CONVEX_JOINT_RAD`]): the previous segment's inward normal at
    /// the joint. The workpiece near such a joint is the intersection of the two half-planes,
    /// so a point counts as inside only if it is inside both.
    convex_prev_inward: Option<Vec2>,
    /// The same at the joint with the next segment: the next segment's inward normal there.
    /// A wedge sharper than 90° leans each face's half-plane over the other face, so the
    /// check is needed on both sides of the joint and along the whole face.
    convex_next_inward: Option<Vec2>,
    /// Whether the joint with the previous segment is an inside corner: the contour turns left
    /// there, away from the workpiece, by more than [`CONVEX_JOINT_RAD`] (false for the first
    /// segment).
    concave_prev: bool,
    /// Whether the joint with the previous segment is smooth: the contour turns there by at
    /// most [`CONVEX_JOINT_RAD`] either way (false for the first segment).
    smooth_prev: bool,
}

/// Turn at a joint above which it counts as a corner (0.06°): tangent joints of files written
/// with rounded coordinates stay smooth.
pub const CONVEX_JOINT_RAD: f64 = 1e-3;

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
            inv_length2: match *seg {
                Segment::Line { a, b } => 1.0 / (b - a).norm_squared(),
                Segment::Arc { .. } => 0.0,
            },
            convex_prev_inward: None,
            convex_next_inward: None,
            concave_prev: false,
            smooth_prev: false,
        }
    }
}

/// The segments within reach of a tool anywhere within [`NEAR_MARGIN_M`] of where they were
/// last gathered: the broad phase of the plant's contact query, gathered again only when the
/// tool has moved further (a contour of hundreds of segments then costs the plant a few of
/// them per substep). Holds room for every segment, so gathering never allocates.
#[derive(Clone, Debug, Default)]
pub(crate) struct NearSegments {
    /// Tool centre at the last gathering, m; `None`: never gathered.
    center: Option<Vec2>,
    /// The largest tool radius the gathering holds for, m (a query with a larger one gathers
    /// again).
    radius_m: f64,
    /// Segments whose bounding circle is within reach of a tool up to the margin away from
    /// `center`, in increasing order.
    indices: Vec<u32>,
}

/// How far the tool may move from where the near segments were gathered before they are
/// gathered again, m: 2 mm, over three ticks at the free-motion velocity limit (600 mm/s).
pub(crate) const NEAR_MARGIN_M: f64 = 2e-3;

/// How much larger a tool may be than the one the near segments were gathered for, m.
const NEAR_RADIUS_SLACK_M: f64 = 1e-3;

impl NearSegments {
    /// Room for every segment of `contour`.
    pub(crate) fn for_contour(contour: &Contour) -> Self {
        Self {
            center: None,
            radius_m: 0.0,
            indices: Vec::with_capacity(contour.segments.len()),
        }
    }

    /// Gathers again if the tool centre `c` (tool radius `r`) is further than the margin from
    /// the last gathering. Any segment a tool within the margin can touch passes the exact
    /// query's bounding-circle test, and so is gathered here: the triangle inequality.
    fn refresh(&mut self, contour: &Contour, c: &Vec2, r: f64) {
        if r <= self.radius_m
            && self
                .center
                .is_some_and(|c0| (c - c0).norm_squared() <= NEAR_MARGIN_M * NEAR_MARGIN_M)
        {
            return;
        }
        // Room for a tool up to a millimetre larger (the plant's query grows with the tool's
        // speed), and a nanometre more, so that rounding cannot drop a segment on the edge.
        self.radius_m = r + NEAR_RADIUS_SLACK_M;
        let reach = contour.reach_m(self.radius_m) + NEAR_MARGIN_M + 1e-9;
        self.indices.clear();
        for (i, k) in contour.cache.iter().enumerate() {
            let rb = k.bound_radius + reach;
            if (c - k.bound_center).norm_squared() <= rb * rb {
                self.indices.push(i as u32);
            }
        }
        self.center = Some(*c);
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

impl Contour {
    /// A contour of joined, validated segments with the roughness built by `roughness` from
    /// the contour's length.
    pub(crate) fn new(segments: Vec<Segment>, roughness: impl FnOnce(f64) -> Roughness) -> Self {
        let mut starts_m = Vec::with_capacity(segments.len());
        let mut acc = 0.0;
        for s in &segments {
            starts_m.push(acc);
            acc += s.length();
        }
        let roughness = roughness(acc);
        let mut cache: Vec<SegCache> = segments.iter().map(SegCache::of).collect();
        for i in 1..cache.len() {
            let (ta, tb) = (cache[i - 1].end_tangent, cache[i].start_tangent);
            let cross = ta.x * tb.y - ta.y * tb.x;
            cache[i].concave_prev = cross > libm::sin(CONVEX_JOINT_RAD);
            cache[i].smooth_prev = cross.abs() <= libm::sin(CONVEX_JOINT_RAD) && ta.dot(&tb) > 0.0;
            // Right turn (cross < 0): the joint bulges toward the tool.
            if cross < -libm::sin(CONVEX_JOINT_RAD) {
                cache[i].convex_prev_inward = Some(Vec2::new(ta.y, -ta.x));
                cache[i - 1].convex_next_inward = Some(Vec2::new(tb.y, -tb.x));
            }
        }
        Self {
            cache,
            roughness_max_m: roughness.components.iter().map(|c| c.0.abs()).sum(),
            segments,
            starts_m,
            length_m: acc,
            roughness,
        }
    }

    /// The segments, in order of travel.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Arc length at which each segment starts, m (the first is 0; the others are the
    /// junctions).
    pub fn segment_starts_m(&self) -> &[f64] {
        &self.starts_m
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
        let n = self.normal_at(s_m);
        atan2(n.y, n.x)
    }

    /// Inward unit normal of the nominal contour at arc length `s_m`.
    pub fn normal_at(&self, s_m: f64) -> Vec2 {
        let (i, u) = self.locate(s_m);
        self.segments[i].normal(u)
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
        self.contacts_among(0..self.segments.len(), c, r, out)
    }

    /// [`Contour::contacts`] over the segments `near` holds for a tool near `c`: the same
    /// contacts, bit for bit, at the cost of the few segments near the tool rather than all of
    /// them. Refreshes `near` first when the tool has left its margin.
    pub(crate) fn contacts_near(
        &self,
        near: &mut NearSegments,
        c: &Vec2,
        r: f64,
        out: &mut [Contact],
    ) -> usize {
        near.refresh(self, c, r);
        self.contacts_among(near.indices.iter().map(|&i| i as usize), c, r, out)
    }

    /// How far a segment's bounding circle may be from a tool centre and still be touched,
    /// for a tool of radius `r`, m.
    fn reach_m(&self, r: f64) -> f64 {
        r + self.roughness_max_m + 1e-4
    }

    /// The contacts with segments `indices` (increasing), as [`Contour::contacts`].
    fn contacts_among(
        &self,
        indices: impl Iterator<Item = usize>,
        c: &Vec2,
        r: f64,
        out: &mut [Contact],
    ) -> usize {
        let last = self.segments.len() - 1;
        let reach = self.reach_m(r);
        let mut n = 0;
        // The joint (index of the later segment) last reported, so that a joint reached from
        // both of its faces counts once.
        let mut reported_joint = None;
        // The last segment whose closest point was in its interior.
        let mut last_interior = None;
        // The segment of the last contact written.
        let mut last_contact = None;
        for i in indices {
            if n == out.len() {
                break;
            }
            let (seg, k) = (&self.segments[i], &self.cache[i]);
            let rb = k.bound_radius + reach;
            if (c - k.bound_center).norm_squared() > rb * rb {
                continue;
            }
            // Closest point p, its fraction u and the direction of travel there; for an arc, the
            // centre's distance from the arc's centre (0 for a line).
            let (u, p, t, arc_dist) = match *seg {
                Segment::Line { a, b } => {
                    let ab = b - a;
                    let u = ((c - a).dot(&ab) * k.inv_length2).clamp(0.0, 1.0);
                    (u, a + ab * u, k.start_tangent, 0.0)
                }
                Segment::Arc {
                    center,
                    radius,
                    sweep_rad,
                    ..
                } => {
                    // Off the circle's annulus, the arc is out of reach too.
                    let d = c - center;
                    let dn = d.norm();
                    if (dn - radius).abs() > reach {
                        continue;
                    }
                    let u = seg.closest(c);
                    if u <= 0.0 {
                        (0.0, k.start, k.start_tangent, dn)
                    } else if u >= 1.0 {
                        (1.0, k.end, k.end_tangent, dn)
                    } else {
                        let radial = d / dn;
                        (
                            u,
                            center + radial * radius,
                            Vec2::new(-radial.y, radial.x) * sweep_rad.signum(),
                            dn,
                        )
                    }
                }
            };
            // Whether the previous segment's closest point is in its interior.
            let previous_interior = last_interior == Some(i.wrapping_sub(1));
            last_interior = (u > 0.0 && u < 1.0).then_some(i);
            // A shared joint is reported once, by the later segment.
            if u >= 1.0 && i < last {
                continue;
            }
            // The joint is a contact of its own only where it is the nearest point of both
            // segments (a convex corner's own region, past the previous segment's end). Where
            // the previous segment's closest point is in its interior, that point is as near and
            // its contact is the tool's: counted as a point contact as well, the same overlap
            // was pushed twice (twice the force before a smooth joint or a corner, then half of
            // it at once as the tool went past). At an inside corner the joint's point contact
            // stands in for this segment's face before its start, and stays.
            if u <= 0.0 && previous_interior && !k.concave_prev {
                continue;
            }
            let (mut u, mut p, mut t) = (u, p, t);
            let inside_joint = |joint: Vec2, neighbour_in: Option<Vec2>| {
                neighbour_in.is_none_or(|n_in| (c - joint).dot(&n_in) > 0.0)
            };
            // Beside a convex joint the workpiece is the intersection of the two faces'
            // half-planes: a centre on the inner side of this face but outside the neighbour's
            // half-plane is outside the workpiece (a wedge sharper than 90° leans each face's
            // half-plane over the other face), and what it can touch there is the joint.
            let mut joint = (u <= 0.0).then_some(i);
            if u > 0.0 && u < 1.0 && (c - p).dot(&Vec2::new(t.y, -t.x)) > 0.0 {
                if !inside_joint(k.start, k.convex_prev_inward) {
                    (u, p, t, joint) = (0.0, k.start, k.start_tangent, Some(i));
                } else if !inside_joint(k.end, k.convex_next_inward) {
                    (u, p, t, joint) = (1.0, k.end, k.end_tangent, Some(i + 1));
                }
            }
            if let Some(j) = joint {
                if reported_joint == Some(j) {
                    continue;
                }
                reported_joint = Some(j);
            }
            let nin = Vec2::new(t.y, -t.x);
            let delta = c - p;
            let d = delta.norm();
            let interior = u > 0.0 && u < 1.0;
            // Signed clearance of the centre from the nominal surface (negative: centre inside),
            // the nominal outward normal, and for a point contact (a joint or an end) how fast
            // that normal turns per metre the centre moves across it (1/D).
            let (clear, nout_nominal, point_rate) = if interior || d < 1e-12 {
                (-delta.dot(&nin), -nin, 0.0)
            } else {
                let inside = delta.dot(&nin) > 0.0
                    && inside_joint(k.start, k.convex_prev_inward)
                    && inside_joint(k.end, k.convex_next_inward);
                let sgn = if inside { -1.0 } else { 1.0 };
                (sgn * d, delta / d * sgn, sgn / d)
            };
            if r - clear + self.roughness_max_m <= 0.0 {
                continue;
            }
            let s = self.starts_m[i] + u * k.length;
            let [h, dh, ddh, dddh] = self.roughness.at_with_derivatives(s);
            let pen = r - clear + h;
            if pen > 0.0 {
                // How fast the nominal normal turns per metre the centre moves across it, and
                // how far along the contour the contact point moves per metre (the roughness's
                // part of the turn).
                let (geo_rate, s_per_m) = match *seg {
                    _ if !interior => (point_rate, 0.0),
                    Segment::Line { .. } => (0.0, 1.0),
                    Segment::Arc {
                        radius, sweep_rad, ..
                    } => (-sweep_rad.signum() / arc_dist, radius / arc_dist),
                };
                // On a face, the contact point runs along it at s_per_m times the tool centre's
                // speed along the tangent, and reaches the nearer end after this far. (Not held
                // with the centre past the face, inside the workpiece, where a convex joint's
                // half-plane may take over.)
                let (s_rate, hold_m) = if interior && clear >= 0.0 {
                    let to_end_m = (u * k.length).min((1.0 - u) * k.length);
                    (t * s_per_m, to_end_m / s_per_m)
                } else {
                    (Vec2::zeros(), 0.0)
                };
                // The rough surface tilts the normal by its slope, by the angle atan(dh), which
                // changes along the surface at ddh / (1 + dh²) and that at the rate below.
                let tilted = nout_nominal - t * dh;
                let normal_out = tilted * (1.0 / tilted.norm());
                let across = Vec2::new(-normal_out.y, normal_out.x);
                let tilt = 1.0 / (1.0 + dh * dh);
                let tilt_rate = ddh * tilt;
                let normal_rate2 = if interior {
                    (dddh - 2.0 * dh * ddh * tilt_rate) * tilt
                } else {
                    0.0
                };
                // On a face, the nominal surface's tangent (the normal's turn and the penetration's
                // bend go with the contact point's run along the face, not with the tool's
                // approach); at a point contact, across the normal.
                let across_face = if interior {
                    Vec2::new(-nout_nominal.y, nout_nominal.x)
                } else {
                    across
                };
                let contact = Contact {
                    penetration_m: pen,
                    normal_out,
                    point: p,
                    s_m: s,
                    normal_rate: across_face * (geo_rate - tilt_rate * s_per_m),
                    s_rate,
                    normal_rate2,
                    pen_normal: if interior {
                        nout_nominal - s_rate * dh
                    } else {
                        normal_out
                    },
                    pen_curvature: geo_rate - ddh * s_per_m * s_per_m,
                    pen_dir: across_face,
                    hold_m,
                };
                // Across a smooth joint the two segments are one surface, and the tool touches it
                // once: where both claim the contact (segments that meet within the files'
                // 0.01 mm, near the joint, or a rounding either side of it), the deeper one
                // stands and the other is dropped, not added.
                if k.smooth_prev && n > 0 && last_contact == Some(i - 1) {
                    if pen > out[n - 1].penetration_m {
                        out[n - 1] = contact;
                        last_contact = Some(i);
                    }
                } else {
                    out[n] = contact;
                    n += 1;
                    last_contact = Some(i);
                }
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contour(segments: Vec<Segment>) -> Contour {
        Contour::new(segments, |len| Roughness::new(Vec::new(), len))
    }

    /// A step: a face along y = 0.47 m travelled toward −x, then a sharp right turn (convex, the
    /// workpiece is the block x > 0.04, y > 0.47) up the face x = 0.04.
    fn step() -> Contour {
        let corner = Vec2::new(0.04, 0.47);
        contour(vec![
            Segment::Line {
                a: Vec2::new(0.17, 0.47),
                b: corner,
            },
            Segment::Line {
                a: corner,
                b: Vec2::new(0.04, 0.67),
            },
        ])
    }

    /// Below the first face and short of the corner, the tool touches the first face only; the
    /// second face's half-plane alone would count it 23 mm deep inside (the bug that threw the
    /// tool off sharp outside corners).
    #[test]
    fn a_convex_corner_is_inside_only_where_both_faces_say_so() {
        let c = step();
        let mut out = [Contact::default(); 4];
        let r = 0.010;
        // Centre 9.8 mm below the first face, 9.2 mm short of the corner: 0.2 mm into it.
        let n = c.contacts(&Vec2::new(0.0492, 0.4602), r, &mut out);
        assert_eq!(n, 1, "{:?}", &out[..n]);
        assert!((out[0].penetration_m - 0.0002).abs() < 1e-9, "{:?}", out[0]);
        assert!((out[0].normal_out - Vec2::new(0.0, -1.0)).norm() < 1e-9);
        // Round the corner, off both faces: the corner point pushes out along the diagonal.
        let d = Vec2::new(-1.0, -1.0).normalize();
        let n = c.contacts(&(Vec2::new(0.04, 0.47) + d * 0.0095), r, &mut out);
        assert_eq!(n, 1);
        assert!((out[0].penetration_m - 0.0005).abs() < 1e-9, "{:?}", out[0]);
        assert!((out[0].normal_out - d).norm() < 1e-9);
        // Far below the corner, out of reach of both faces: nothing.
        assert_eq!(c.contacts(&Vec2::new(0.05, 0.40), r, &mut out), 0);
    }

    /// Two segments that meet smoothly are one surface: a tool over the joint touches it once,
    /// whether the segments overlap there by a few micrometres (files join within 0.01 mm) or
    /// its centre is just short of the joint (where the later segment's closest point is the
    /// joint itself), with the penetration the tool has.
    #[test]
    fn a_smooth_joint_is_touched_once() {
        let joint = Vec2::new(0.04, 0.47);
        let overlapping = contour(vec![
            Segment::Line {
                a: Vec2::new(0.17, 0.47),
                b: joint,
            },
            Segment::Line {
                a: joint + Vec2::new(5e-6, 0.0),
                b: Vec2::new(-0.09, 0.47),
            },
        ]);
        let joined = contour(vec![
            Segment::Line {
                a: Vec2::new(0.17, 0.47),
                b: joint,
            },
            Segment::Line {
                a: joint,
                b: Vec2::new(-0.09, 0.47),
            },
        ]);
        let r = 0.010;
        let mut out = [Contact::default(); 4];
        for c in [&overlapping, &joined] {
            for dx in [-3e-6, -1e-6, 0.0, 1e-6, 2e-6, 4e-6] {
                let n = c.contacts(&Vec2::new(0.04 + dx, 0.4602), r, &mut out);
                assert_eq!(n, 1, "dx {dx}: {:?}", &out[..n]);
                assert!((out[0].penetration_m - 0.0002).abs() < 1e-9, "{:?}", out[0]);
            }
        }
    }

    /// The broad phase changes nothing: along walks past every shipped piece (wavy: 60 mm arcs;
    /// the wedge: a 150° turn), each step a fraction of the margin and every 50th a jump of
    /// several margins, the near segments hold every segment the full query looks at closely
    /// and give its contacts bit for bit, and the walks do touch the surface.
    #[test]
    fn near_segments_give_the_contacts_of_the_full_query() {
        use crate::rig_params::PlantParams;
        let plant = PlantParams::shipped().unwrap();
        let (max, min) = plant.workpiece_reach_m();
        let r = plant.contact.tool_radius_m;
        for (name, _) in crate::workpiece::LIBRARY {
            let w = crate::Workpiece::shipped(name, max, min).unwrap().unwrap();
            let c = &w.contour;
            let mut near = NearSegments::for_contour(c);
            let (mut touched, mut gathered) = (0, 0);
            let steps = 4000;
            for k in 0..steps {
                // Along the contour, swinging in and out across the surface by ±1.5 mm.
                let s = c.length_m() * f64::from(k) / f64::from(steps);
                let n = c.normal_angle_at(s);
                let across = 1.5e-3 * libm::sin(f64::from(k) * 0.05);
                let off = if k % 50 == 49 { 7e-3 } else { 0.0 };
                let p = c.point_at(s) - Vec2::new(libm::cos(n), libm::sin(n)) * (r - across + off);
                let before = near.center;
                let (mut a, mut b) = ([Contact::default(); 4], [Contact::default(); 4]);
                let na = c.contacts(&p, r, &mut a);
                let nb = c.contacts_near(&mut near, &p, r, &mut b);
                assert_eq!((na, &a[..na]), (nb, &b[..nb]), "{name}, step {k}");
                // And every segment the full query would look at closely is among them.
                for (i, seg) in c.cache.iter().enumerate() {
                    let rb = seg.bound_radius + c.reach_m(r);
                    if (p - seg.bound_center).norm_squared() <= rb * rb {
                        assert!(near.indices.contains(&(i as u32)), "{name}, step {k}: {i}");
                    }
                }
                touched += usize::from(na > 0);
                gathered += usize::from(near.center != before);
            }
            assert!(
                touched > steps as usize / 4,
                "{name}: touched {touched} times"
            );
            // Gathered again at the jumps, not at every step.
            assert!(
                gathered < steps as usize / 4,
                "{name}: gathered {gathered} times"
            );
        }
    }

    /// A 30° wedge (the contour turns right by 150°): under the first face the second face's
    /// half-plane leans over the tool, past the tip the first face's does. All round the
    /// wedge, the deepest contact is as deep as the tool overlaps the nearest face, no deeper;
    /// where the tip is the nearest point, it is the one contact and pushes straight off.
    #[test]
    fn beside_a_sharp_wedge_no_face_counts_the_tool_deeper_than_it_is() {
        let tip = Vec2::new(0.04, 0.47);
        // Travel −x along the first face, then a right turn of 150°: along (cos 30°, sin 30°).
        let dir2 = Vec2::new(libm::cos(30f64.to_radians()), libm::sin(30f64.to_radians()));
        let c = contour(vec![
            Segment::Line {
                a: Vec2::new(0.17, 0.47),
                b: tip,
            },
            Segment::Line {
                a: tip,
                b: tip + dir2 * 0.09,
            },
        ]);
        let r = 0.010;
        let mut out = [Contact::default(); 4];
        // Centres 9.5 mm from the tip, every 10° outside the wedge (its faces at 0° and 30°).
        for away_deg in (4..36).map(|k| f64::from(k) * 10.0) {
            let a = away_deg.to_radians();
            let d = Vec2::new(libm::cos(a), libm::sin(a));
            let centre = tip + d * 0.0095;
            let n = c.contacts(&centre, r, &mut out);
            let nearest_m = c.closest_point(&centre).2;
            let deepest = out[..n].iter().map(|k| k.penetration_m).fold(0.0, f64::max);
            assert!(
                (deepest - (r - nearest_m)).abs() < 1e-9,
                "away {away_deg} deg: deepest {deepest}, overlap {}: {:?}",
                r - nearest_m,
                &out[..n]
            );
            // The tip's own region: between the faces' outward normals (120° to 270°).
            if (130.0..=260.0).contains(&away_deg) {
                assert_eq!(n, 1, "away {away_deg} deg: {:?}", &out[..n]);
                assert!((out[0].normal_out - d).norm() < 1e-9, "{:?}", out[0]);
            }
        }
    }
}
