//! The workspace's geometry (the arm, the tool, the contact and its arrows): logged row by row
//! on a live stream, and gathered into columns on a file's ([`GeometryColumns`]).

use super::{RerunError, SIM_TIMELINE, colour, f32s};
use rerun::RecordingStream;
use sim::scene::{Arrow, ContactScene, Scene};

/// Entity path of the arm's links (base, elbow, tool centre).
pub const ARM_PATH: &str = "workspace/arm";
/// Entity path of the joints (base and elbow).
pub const JOINTS_PATH: &str = "workspace/joints";
/// Entity path of the tool's outline.
pub const TOOL_PATH: &str = "workspace/tool";
/// Entity path of the estimated contact point (while tracking).
pub const CONTACT_PATH: &str = "workspace/contact";

/// Segments of the tool's drawn outline (its points: one more, the circle closed).
const TOOL_SEGMENTS: usize = 48;
const ARM_RGB: [u8; 3] = [240, 240, 240];
const ARM_RADIUS: f32 = 3.0;
const JOINTS_RGB: [u8; 3] = [230, 160, 30];
const JOINTS_RADIUS: f32 = 6.0;
const TOOL_RGB: [u8; 3] = [240, 220, 60];
const CONTACT_RADIUS: f32 = 2.5;

/// The contact's arrows: entity path and colour, in the order of [`arrows`].
pub const ARROWS: [(&str, [u8; 3]); 5] = [
    ("workspace/normal/estimated", [230, 60, 60]),
    ("workspace/normal/true", [60, 190, 90]),
    ("workspace/velocity/reference", [140, 230, 140]),
    ("workspace/velocity/measured", [255, 120, 120]),
    ("workspace/force/measured", [80, 160, 255]),
];

fn arrows(c: &ContactScene) -> [Arrow; 5] {
    [
        c.normal_estimated,
        c.normal_true,
        c.velocity_reference,
        c.velocity_measured,
        c.force_measured,
    ]
}

/// Logs the scene as one row per entity at the stream's time (a live stream).
pub(super) fn log_rows(rec: &RecordingStream, sc: &Scene) -> Result<(), RerunError> {
    let arm: Vec<[f32; 2]> = sc.arm.iter().copied().map(f32s).collect();
    rec.log(
        ARM_PATH,
        &rerun::LineStrips2D::new([arm])
            .with_colors([colour(ARM_RGB)])
            .with_radii([ARM_RADIUS]),
    )?;
    rec.log(
        JOINTS_PATH,
        &rerun::Points2D::new([f32s(sc.arm[0]), f32s(sc.arm[1])])
            .with_radii([JOINTS_RADIUS])
            .with_colors([colour(JOINTS_RGB)]),
    )?;
    let tool: Vec<[f32; 2]> = sc
        .tool_outline(TOOL_SEGMENTS)
        .into_iter()
        .map(f32s)
        .collect();
    rec.log(
        TOOL_PATH,
        &rerun::LineStrips2D::new([tool]).with_colors([colour(TOOL_RGB)]),
    )?;
    if let Some(c) = sc.contact {
        rec.log(
            CONTACT_PATH,
            &rerun::Points2D::new([f32s(c.contact)]).with_radii([CONTACT_RADIUS]),
        )?;
        for ((path, rgb), a) in ARROWS.into_iter().zip(arrows(&c)) {
            rec.log(
                path,
                &rerun::Arrows2D::from_vectors([f32s(a.vector)])
                    .with_origins([f32s(a.origin)])
                    .with_colors([colour(rgb)]),
            )?;
        }
    }
    Ok(())
}

/// A file's geometry over one batch, as columns: sent with the batch's series
/// ([`GeometryColumns::send`]), one chunk per entity, with the colours and radii logged once,
/// static ([`GeometryColumns::log_styles`]).
///
/// Why: logged row by row, a file's geometry waited in rerun's chunk batcher for its 10 s flush
/// ([`super::FILE_BATCHER`]) as some 4,500 rows, each with its own component arrays and maps:
/// 4.6 MB of the heap at the batch's peak (docs/faults.md, "The soak"). Here a batch is a few
/// flat arrays of points, about 0.3 MB.
#[derive(Debug, Default)]
pub(super) struct GeometryColumns {
    times: Vec<f64>,
    /// Three points a row.
    arm: Vec<[f32; 2]>,
    /// Two points a row.
    joints: Vec<[f32; 2]>,
    /// `TOOL_SEGMENTS + 1` points a row.
    tool: Vec<[f32; 2]>,
    /// The rows with a contact (while tracking): their times, points and arrows.
    contact_times: Vec<f64>,
    contact: Vec<[f32; 2]>,
    origins: [Vec<[f32; 2]>; 5],
    vectors: [Vec<[f32; 2]>; 5],
}

impl GeometryColumns {
    /// Logs the entities' colours and radii, static (on every stream the file's rows go to).
    pub(super) fn log_styles(rec: &RecordingStream) -> Result<(), RerunError> {
        rec.log_static(
            ARM_PATH,
            &rerun::LineStrips2D::update_fields()
                .with_colors([colour(ARM_RGB)])
                .with_radii([ARM_RADIUS]),
        )?;
        rec.log_static(
            JOINTS_PATH,
            &rerun::Points2D::update_fields()
                .with_radii([JOINTS_RADIUS])
                .with_colors([colour(JOINTS_RGB)]),
        )?;
        rec.log_static(
            TOOL_PATH,
            &rerun::LineStrips2D::update_fields().with_colors([colour(TOOL_RGB)]),
        )?;
        rec.log_static(
            CONTACT_PATH,
            &rerun::Points2D::update_fields().with_radii([CONTACT_RADIUS]),
        )?;
        for (path, rgb) in ARROWS {
            rec.log_static(
                path,
                &rerun::Arrows2D::update_fields().with_colors([colour(rgb)]),
            )?;
        }
        Ok(())
    }

    /// Takes the scene of simulated time `time_s`.
    pub(super) fn push(&mut self, sc: &Scene, time_s: f64) {
        self.times.push(time_s);
        self.arm.extend(sc.arm.iter().copied().map(f32s));
        self.joints.extend([f32s(sc.arm[0]), f32s(sc.arm[1])]);
        self.tool
            .extend(sc.tool_outline(TOOL_SEGMENTS).into_iter().map(f32s));
        if let Some(c) = sc.contact {
            self.contact_times.push(time_s);
            self.contact.push(f32s(c.contact));
            for (k, a) in arrows(&c).into_iter().enumerate() {
                self.origins[k].push(f32s(a.origin));
                self.vectors[k].push(f32s(a.vector));
            }
        }
    }

    /// Sends what was taken since the last call, one chunk per entity, and forgets it.
    pub(super) fn send(&mut self, rec: &RecordingStream) -> Result<(), RerunError> {
        let n = self.times.len();
        if n > 0 {
            let time =
                || rerun::TimeColumn::new_duration_secs(SIM_TIMELINE, self.times.iter().copied());
            rec.send_columns(
                ARM_PATH,
                [time()],
                rerun::LineStrips2D::update_fields()
                    .with_strips(self.arm.chunks(3))
                    .columns_of_unit_batches()?,
            )?;
            rec.send_columns(
                JOINTS_PATH,
                [time()],
                rerun::Points2D::update_fields()
                    .with_positions(self.joints.iter())
                    .columns(std::iter::repeat_n(2, n))?,
            )?;
            rec.send_columns(
                TOOL_PATH,
                [time()],
                rerun::LineStrips2D::update_fields()
                    .with_strips(self.tool.chunks(TOOL_SEGMENTS + 1))
                    .columns_of_unit_batches()?,
            )?;
        }
        if !self.contact_times.is_empty() {
            let time = || {
                rerun::TimeColumn::new_duration_secs(
                    SIM_TIMELINE,
                    self.contact_times.iter().copied(),
                )
            };
            rec.send_columns(
                CONTACT_PATH,
                [time()],
                rerun::Points2D::update_fields()
                    .with_positions(self.contact.iter())
                    .columns_of_unit_batches()?,
            )?;
            for (k, (path, _)) in ARROWS.into_iter().enumerate() {
                rec.send_columns(
                    path,
                    [time()],
                    rerun::Arrows2D::update_fields()
                        .with_vectors(self.vectors[k].iter())
                        .with_origins(self.origins[k].iter())
                        .columns_of_unit_batches()?,
                )?;
            }
        }
        self.times.clear();
        self.arm.clear();
        self.joints.clear();
        self.tool.clear();
        self.contact_times.clear();
        self.contact.clear();
        for v in self.origins.iter_mut().chain(self.vectors.iter_mut()) {
            v.clear();
        }
        Ok(())
    }
}
