//! The workpiece: a contour of line and arc segments read from a file, with rough edges, and
//! the fixture (start pose and approach) that goes with it.

mod contour;
mod file;
mod roughness;
mod segment;

pub use contour::{Contact, Contour};
pub use roughness::{ROUGHNESS_TABLE_STEP_M, Roughness};
pub use segment::Segment;

use crate::error::FileError;
use control::Vec2;
use serde::Deserialize;
use std::sync::LazyLock;

/// Where the run sequence puts the tool and where the approach heads, as a workpiece file gives
/// them (mm, base frame).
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

impl Fixture {
    /// The fixture in the controller's SI units.
    pub fn to_si(&self) -> control::Fixture {
        let m = |p: [f64; 2]| Vec2::new(p[0], p[1]) * 1e-3;
        control::Fixture {
            start_tip_m: m(self.start_tip_mm),
            approach_target_m: m(self.approach_target_mm),
            elbow_sign: self.elbow_sign,
        }
    }
}

/// A workpiece file: name, fixture and contour.
#[derive(Clone, Debug, PartialEq)]
pub struct Workpiece {
    /// Human-readable name.
    pub name: String,
    /// Where a run on it starts and approaches.
    pub fixture: Fixture,
    /// The contour.
    pub contour: Contour,
}

/// The shipped thesis workpiece, compiled in.
pub const THESIS_WORKPIECE_TOML: &str = include_str!("../../../assets/workpieces/thesis.toml");

/// The thesis workpiece, parsed once.
static THESIS: LazyLock<Result<Workpiece, FileError>> = LazyLock::new(|| {
    Workpiece::from_toml(
        "assets/workpieces/thesis.toml",
        THESIS_WORKPIECE_TOML,
        0.77,
        0.03,
    )
});

impl Workpiece {
    /// The thesis workpiece (`assets/workpieces/thesis.toml`, compiled in), parsed once. A
    /// unit test checks that it is valid; the error is there so that nothing can panic.
    pub fn thesis() -> Result<&'static Workpiece, &'static FileError> {
        THESIS.as_ref()
    }
}
