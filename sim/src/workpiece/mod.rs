//! The workpiece: a contour of line and arc segments read from a file, with rough edges, and
//! the fixture (start pose and approach) that goes with it.

mod contour;
mod file;
mod roughness;
mod segment;
mod svg;

pub(crate) use contour::NearSegments;
pub use contour::{Contact, Contour};
pub use roughness::{ROUGHNESS_TABLE_STEP_M, Roughness};
pub use segment::Segment;
pub use svg::SVG_TOLERANCE_MM;

use crate::error::{self, FileError};
use crate::rig_params::PlantParams;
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

/// Clearance the tool keeps from the workpiece along the joint move to the start pose, m.
pub const START_MOVE_CLEARANCE_M: f64 = 1e-3;

/// Points of the joint move checked by [`Workpiece::check_start_move`] (the move is sampled
/// every 0.25% of the way: under 2 mm of tool travel for the thesis piece's move).
pub const START_MOVE_SAMPLES: usize = 400;

/// Distance along the first segment at which a derived fixture starts, mm.
pub const FIXTURE_ALONG_MM: f64 = 12.0;
/// Distance of a derived fixture's start off the edge, on the tool side, mm.
pub const FIXTURE_OFF_MM: f64 = 25.0;
/// Distance behind the edge of a derived fixture's approach target, mm.
pub const FIXTURE_BEHIND_MM: f64 = 35.0;

impl Fixture {
    /// The fixture of a workpiece file without `[fixture]`, made as the thesis piece's is: at
    /// `FIXTURE_ALONG_MM` (12 mm) along the first segment (or half its length if shorter), the
    /// tool starts `FIXTURE_OFF_MM` (25 mm) off the edge on the tool side and approaches along
    /// the normal toward a point `FIXTURE_BEHIND_MM` (35 mm) behind it; elbow up (q2 > 0).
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
    (
        "thesis-convex-corners",
        include_str!("../../../assets/workpieces/thesis-convex-corners.toml"),
    ),
    (
        "close-corners-30mm",
        include_str!("../../../assets/workpieces/close-corners-30mm.toml"),
    ),
    (
        "close-corners-5mm",
        include_str!("../../../assets/workpieces/close-corners-5mm.toml"),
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

    /// A workpiece by what a user names on a command line or in a targets file: the file
    /// `spec` if it exists (TOML or SVG), else the shipped workpiece of that name (`wavy`), else
    /// the file again if `spec` has an extension (so that the error is the file's); checked
    /// against `plant`'s reach and start move ([`Workpiece::check_start_move`]). Returns the
    /// workpiece and the file it stands for, or `None` when `spec` is neither a file nor a
    /// shipped name (the caller says where the name came from).
    pub fn by_name_or_file(
        spec: &std::path::Path,
        plant: &PlantParams,
    ) -> Option<Result<(Self, String), FileError>> {
        let (max, min) = plant.workpiece_reach_m();
        let shipped = spec
            .to_str()
            .filter(|name| !spec.exists() && spec.extension().is_none() && !name.is_empty())
            .and_then(|name| Some((Self::shipped(name, max, min)?, name)));
        let loaded = match shipped {
            Some((w, name)) => w.map(|w| (w, format!("assets/workpieces/{name}.toml"))),
            None if spec.exists() || spec.extension().is_some() => {
                Self::load(spec, max, min).map(|w| (w, spec.display().to_string()))
            }
            None => return None,
        };
        Some(loaded.and_then(|(w, file)| {
            w.check_start_move(&file, plant)?;
            Ok((w, file))
        }))
    }

    /// Checks the setup before anything moves: the tool at the rig's home pose, along the
    /// joint move to this workpiece's start pose (a straight line in joint space, as the
    /// supervisor's sequencer plans it) and at the start pose keeps `START_MOVE_CLEARANCE_M` (1 mm)
    /// clear of the workpiece (its rough surface included). `file` names the workpiece in the
    /// error, which names the fixture's start and where along the move the tool would touch.
    /// Only the tool is checked, not the links: the arm moves above the workpiece's plane, the
    /// tool in it.
    pub fn check_start_move(&self, file: &str, plant: &PlantParams) -> Result<(), FileError> {
        let f = self.fixture;
        let start = Vec2::new(f.start_tip_mm[0], f.start_tip_mm[1]) * 1e-3;
        let field = "fixture.start_tip_mm";
        let value = format!("[{:.1}, {:.1}]", f.start_tip_mm[0], f.start_tip_mm[1]);
        let Some(q_start) = plant.arm.inverse_kinematics(&start, f.elbow_sign) else {
            return Err(error::invalid(file, field, value, "out of the arm's reach"));
        };
        let q_home = plant.home_deg.map(f64::to_radians);
        let r = plant.contact.tool_radius_m + START_MOVE_CLEARANCE_M;
        let mut contacts = [Contact::default(); 4];
        for k in 0..=START_MOVE_SAMPLES {
            let u = k as f64 / START_MOVE_SAMPLES as f64;
            let q = [
                q_home[0] + (q_start[0] - q_home[0]) * u,
                q_home[1] + (q_start[1] - q_home[1]) * u,
            ];
            let tip = plant.arm.tip(&q);
            if self.contour.contacts(&tip, r, &mut contacts) > 0 {
                let where_ = match k {
                    0 => "at the home pose".to_string(),
                    k if k == START_MOVE_SAMPLES => "at the start pose".to_string(),
                    _ => format!("{:.0}% of the way", u * 100.0),
                };
                return Err(error::invalid(
                    file,
                    field,
                    value,
                    format!(
                        "the joint move from the home pose [{:.0}, {:.0}] deg to this start \
                         passes through the workpiece: the tool (radius {:.0} mm, {:.0} mm \
                         clearance) touches it at ({:.1}, {:.1}) mm, {where_}; put the start \
                         (or the workpiece) where the move stays clear",
                        plant.home_deg[0],
                        plant.home_deg[1],
                        plant.contact.tool_radius_m * 1e3,
                        START_MOVE_CLEARANCE_M * 1e3,
                        tip.x * 1e3,
                        tip.y * 1e3
                    ),
                ));
            }
        }
        Ok(())
    }

    /// What a shipped workpiece exercises: its file's first comment line.
    pub fn library_summary(name: &str) -> Option<&'static str> {
        let (_, text) = LIBRARY.iter().find(|(stem, _)| *stem == name)?;
        text.lines()
            .next()
            .map(|l| l.trim_start_matches('#').trim())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> PlantParams {
        PlantParams::shipped().expect("shipped rig")
    }

    /// Every shipped piece's start move is clear: the check refuses nothing that runs.
    #[test]
    fn the_shipped_pieces_start_moves_are_clear() {
        let plant = rig();
        let (max, min) = plant.workpiece_reach_m();
        for (name, _) in LIBRARY {
            let wp = Workpiece::shipped(name, max, min)
                .expect("listed")
                .expect("valid");
            wp.check_start_move(name, &plant)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    /// A block (x 120-250 mm, y 250-450 mm) between the home pose's tool (26, 385 mm) and a
    /// start to its right: the move would drive the tool through it; refused, naming the file,
    /// the fixture's start and where the tool would touch. The same block with the start on
    /// the home side is accepted.
    #[test]
    fn a_start_move_through_the_workpiece_is_refused() {
        let plant = rig();
        let (max, min) = plant.workpiece_reach_m();
        let block = |start: [f64; 2], target: [f64; 2]| {
            format!(
                "name = \"block\"\n[fixture]\nstart_tip_mm = [{}, {}]\n\
                 approach_target_mm = [{}, {}]\nelbow_sign = 1\n\
                 [[segment]]\nkind = \"line\"\nfrom_mm = [120, 250]\nto_mm = [120, 450]\n\
                 [[segment]]\nkind = \"line\"\nfrom_mm = [120, 450]\nto_mm = [250, 450]\n\
                 [[segment]]\nkind = \"line\"\nfrom_mm = [250, 450]\nto_mm = [250, 250]\n",
                start[0], start[1], target[0], target[1]
            )
        };
        let far = Workpiece::from_toml(
            "block.toml",
            &block([300.0, 350.0], [215.0, 350.0]),
            max,
            min,
        )
        .expect("valid file");
        let e = far
            .check_start_move("block.toml", &plant)
            .expect_err("the move crosses the block")
            .to_string();
        assert!(
            e.contains("block.toml")
                && e.contains("fixture.start_tip_mm")
                && e.contains("[300.0, 350.0]")
                && e.contains("passes through the workpiece"),
            "{e}"
        );
        let near = Workpiece::from_toml(
            "block.toml",
            &block([95.0, 350.0], [150.0, 350.0]),
            max,
            min,
        )
        .expect("valid file");
        near.check_start_move("block.toml", &plant)
            .unwrap_or_else(|e| panic!("home side: {e}"));
    }
}
