//! The workpiece: a contour of line and arc segments read from a file, with rough edges, and
//! the fixture (start pose and approach) that goes with it.

mod contour;
mod file;
mod roughness;
mod segment;
mod svg;

pub use contour::{Contact, Contour};
pub use roughness::{ROUGHNESS_TABLE_STEP_M, Roughness};
pub use segment::Segment;
pub use svg::SVG_TOLERANCE_MM;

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

/// Distance along the first segment at which a derived fixture starts, mm.
pub const FIXTURE_ALONG_MM: f64 = 12.0;
/// Distance of a derived fixture's start off the edge, on the tool side, mm.
pub const FIXTURE_OFF_MM: f64 = 25.0;
/// Distance behind the edge of a derived fixture's approach target, mm.
pub const FIXTURE_BEHIND_MM: f64 = 35.0;

impl Fixture {
    /// The fixture of a workpiece file without `[fixture]`, made as the thesis piece's is: at
    /// [`FIXTURE_ALONG_MM`] along the first segment (or half its length if shorter), the tool
    /// starts [`FIXTURE_OFF_MM`] off the edge on the tool side and approaches along the normal
    /// toward a point [`FIXTURE_BEHIND_MM`] behind it; elbow up (q2 > 0).
    pub fn derived(first: &Segment) -> Self {
        let len_mm = first.length() * 1e3;
        let u = (FIXTURE_ALONG_MM / len_mm).min(0.5);
        let p = first.point(u) * 1e3;
        let n = first.normal(u); // from the tool side into the workpiece
        let at = |d: f64| [p.x + n.x * d, p.y + n.y * d];
        Self {
            start_tip_mm: at(-FIXTURE_OFF_MM),
            approach_target_mm: at(FIXTURE_BEHIND_MM),
            elbow_sign: 1.0,
        }
    }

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

/// The shipped workpieces (`assets/workpieces/*.toml`, compiled in): file stem and text, the
/// thesis piece first. Each file's first comment line says what it exercises.
pub const LIBRARY: &[(&str, &str)] = &[
    ("thesis", THESIS_WORKPIECE_TOML),
    (
        "straight",
        include_str!("../../../assets/workpieces/straight.toml"),
    ),
    (
        "convex-blob",
        include_str!("../../../assets/workpieces/convex-blob.toml"),
    ),
    ("wavy", include_str!("../../../assets/workpieces/wavy.toml")),
    (
        "inside-corner-60",
        include_str!("../../../assets/workpieces/inside-corner-60.toml"),
    ),
    (
        "outside-rounded-90",
        include_str!("../../../assets/workpieces/outside-rounded-90.toml"),
    ),
    (
        "step-90",
        include_str!("../../../assets/workpieces/step-90.toml"),
    ),
    (
        "wedge-30",
        include_str!("../../../assets/workpieces/wedge-30.toml"),
    ),
];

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

    /// A shipped workpiece by its name in [`LIBRARY`] (`"wavy"`), checked against the reach
    /// like a file; `None` if there is no such name.
    pub fn shipped(
        name: &str,
        reach_max_m: f64,
        reach_min_m: f64,
    ) -> Option<Result<Workpiece, FileError>> {
        let (stem, text) = LIBRARY.iter().find(|(stem, _)| *stem == name)?;
        Some(Self::from_toml(
            &format!("assets/workpieces/{stem}.toml"),
            text,
            reach_max_m,
            reach_min_m,
        ))
    }

    /// What a shipped workpiece exercises: its file's first comment line.
    pub fn library_summary(name: &str) -> Option<&'static str> {
        let (_, text) = LIBRARY.iter().find(|(stem, _)| *stem == name)?;
        text.lines()
            .next()
            .map(|l| l.trim_start_matches('#').trim())
    }
}
