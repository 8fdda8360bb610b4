//! Line and arc segments of a contour, SI units.

use control::Vec2;
use control::math::{atan2, cos, sin};
use core::f64::consts::PI;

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

/// `floor(rel / 2π)`, bit for bit, without the division and the call where the answer is
/// plain: within a milliradian of a whole turn, or beyond two turns, it is computed; else it is
/// −1, 0 or 1 (an arc's angle from its start, [`Segment::closest`], is always within two turns).
#[inline]
fn whole_turns(rel: f64) -> f64 {
    const NEAR_TURN_RAD: f64 = 1e-3;
    let turn = 2.0 * PI;
    if rel > NEAR_TURN_RAD && rel < turn - NEAR_TURN_RAD {
        0.0
    } else if rel > turn + NEAR_TURN_RAD && rel < 2.0 * turn - NEAR_TURN_RAD {
        1.0
    } else if rel < -NEAR_TURN_RAD && rel > -turn + NEAR_TURN_RAD {
        -1.0
    } else {
        libm::floor(rel / turn)
    }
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
    pub(crate) fn closest(&self, p: &Vec2) -> f64 {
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
                rel -= 2.0 * PI * whole_turns(rel);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The shortcut gives `floor(rel / 2π)` bit for bit: on a fine grid over three turns either
    /// way, and right at the edges of its ranges.
    #[test]
    fn whole_turns_is_floor_of_turns() {
        let turn = 2.0 * PI;
        let mut values: Vec<f64> = (-300_000..=300_000).map(|k| f64::from(k) * 6e-5).collect();
        for k in -3..=3 {
            for e in [0.0, 1e-3, 1e-9, 1e-15, 1e-300] {
                let at = f64::from(k) * turn;
                values.extend([at - e, at + e, -(at - e), -(at + e)]);
                values.extend([libm::nextafter(at, f64::INFINITY), libm::nextafter(at, 0.0)]);
            }
        }
        for rel in values {
            assert_eq!(
                whole_turns(rel).to_bits(),
                libm::floor(rel / turn).to_bits(),
                "rel {rel:e}"
            );
        }
    }
}
