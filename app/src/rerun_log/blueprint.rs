//! The Rerun layout, drawn like the thesis's figures and the window: the 2D workspace with y
//! up (Figure 2.1: the base at the bottom, the workpiece above it), framed on the arm and the
//! workpiece, with the events and the run's metrics under it; on the right a time-series view
//! per plot group of the signal table, each showing the last [`PLOT_WINDOW_S`] seconds before
//! the time cursor, so that the plots follow a live run.
//!
//! The SDK's blueprint builder has no setter for a 2D view's visual bounds or a view's visible
//! time range in Rust (0.36), so the blueprint is written here archetype by archetype, as the
//! builder writes it, and sent with `RecordingStream::send_blueprint`.

use super::RerunError;
use rerun::RecordingStream;
use rerun::blueprint::components::{
    ColumnShare, ContainerKind, IncludedContent, PanelState, QueryExpression, RootContainer,
    RowShare, ViewClass,
};
use rerun::datatypes::{Range2D, TimeInt, TimeRange, TimeRangeBoundary, VisibleTimeRange};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, PanelBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint,
    VisibleTimeRanges, VisualBounds2D,
};
use sim::signals::PlotGroup;

/// Seconds of history each plot shows before the time cursor.
pub const PLOT_WINDOW_S: f64 = 30.0;

/// Entity that carries the y-up flip of the workspace (scale y by −1): the geometry under it
/// is logged in the base frame's millimetres, y away from the base; Rerun's 2D views draw y
/// down, so the flip makes them draw it as the window and the thesis do.
pub const WORKSPACE: &str = "workspace";

/// What the blueprint frames: the bounding box of the workspace to show, base frame, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Lower-left corner (x, y), mm.
    pub min_mm: [f64; 2],
    /// Upper-right corner (x, y), mm.
    pub max_mm: [f64; 2],
}

impl Frame {
    /// The box around the base, the workpiece's outline and the circle the elbow can reach
    /// (radius `upper_arm_mm` round the base, on the workpiece's side of it), padded by 8%
    /// (at least 20 mm).
    pub fn around(outline_mm: &[[f64; 2]], upper_arm_mm: f64) -> Self {
        let (mut min, mut max) = ([0.0f64, 0.0], [0.0f64, 0.0]);
        let elbow = [
            [-upper_arm_mm, 0.0],
            [upper_arm_mm, 0.0],
            [0.0, upper_arm_mm],
        ];
        for p in outline_mm.iter().chain(&elbow) {
            for k in 0..2 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        let pad = ((max[0] - min[0]).max(max[1] - min[1]) * 0.08).max(20.0);
        Self {
            min_mm: [min[0] - pad, min[1] - pad],
            max_mm: [max[0] + pad, max[1] + pad],
        }
    }
}

struct Builder<'a> {
    rec: &'a RecordingStream,
    next: u64,
    salt: u64,
}

/// A version-4 UUID built from `salt` and `n`: its bytes and its hyphenated text, which the
/// viewer reads back from the blueprint's entity paths.
fn uuid(salt: u64, n: u64) -> ([u8; 16], String) {
    let mut b = [0u8; 16];
    b[..8].copy_from_slice(&salt.to_be_bytes());
    b[8..].copy_from_slice(&n.to_be_bytes());
    b[6] = (b[6] & 0x0f) | 0x40;
    b[8] = (b[8] & 0x3f) | 0x80;
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    let text = format!(
        "{}-{}-{}-{}-{}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    );
    (b, text)
}

impl Builder<'_> {
    /// A fresh path for a container or view, and its id (unique per blueprint: the salt is
    /// random).
    fn path_and_id(&mut self, kind: &str) -> (String, [u8; 16]) {
        self.next += 1;
        let (bytes, text) = uuid(self.salt, self.next);
        (format!("{kind}/{text}"), bytes)
    }

    fn path(&mut self, kind: &str) -> String {
        self.path_and_id(kind).0
    }

    fn view(
        &mut self,
        class: &str,
        name: &str,
        origin: &str,
        contents: &[&str],
    ) -> Result<String, RerunError> {
        let path = self.path("view");
        self.rec.log(
            format!("{path}/ViewContents"),
            &ViewContents::new(contents.iter().map(|q| QueryExpression((*q).into()))),
        )?;
        self.rec.log(
            path.as_str(),
            &ViewBlueprint::new(ViewClass(class.into()))
                .with_display_name(name)
                .with_space_origin(origin),
        )?;
        Ok(path)
    }

    fn container(
        &mut self,
        kind: ContainerKind,
        children: &[String],
        shares: &[f32],
    ) -> Result<(String, [u8; 16]), RerunError> {
        let (path, id) = self.path_and_id("container");
        let mut c = ContainerBlueprint::new(kind)
            .with_contents(children.iter().map(|p| IncludedContent(p.as_str().into())));
        c = match kind {
            ContainerKind::Horizontal => {
                c.with_col_shares(shares.iter().map(|&s| ColumnShare(s.into())))
            }
            _ => c.with_row_shares(shares.iter().map(|&s| RowShare(s.into()))),
        };
        self.rec.log(path.as_str(), &c)?;
        Ok((path, id))
    }
}

/// Sends the blueprint for a workspace framed on `frame`, and the y-up flip of
/// `WORKSPACE` (static, into `rec` itself).
pub fn send_blueprint(rec: &RecordingStream, frame: &Frame) -> Result<(), RerunError> {
    rec.log_static(
        WORKSPACE,
        &rerun::Transform3D::from_scale([1.0f32, -1.0, 1.0]),
    )?;
    let (bp, storage) = rerun::RecordingStreamBuilder::new(super::APP_ID)
        .blueprint()
        .memory()?;
    // Required for the viewer to see blueprint data.
    bp.set_time_sequence("blueprint", 0);
    let mut b = Builder {
        rec: &bp,
        next: 0,
        salt: rand_salt(),
    };
    let workspace = b.view("2D", "workspace (y up)", "/", &["+ /workspace/**"])?;
    // The frame in the view's (flipped) space: y becomes −y.
    bp.log(
        format!("{workspace}/VisualBounds2D"),
        &VisualBounds2D::new(rerun::blueprint::components::VisualBounds2D(Range2D {
            x_range: [frame.min_mm[0], frame.max_mm[0]].into(),
            y_range: [-frame.max_mm[1], -frame.min_mm[1]].into(),
        })),
    )?;
    let events = b.view(
        "TextLog",
        "events",
        "/events",
        &["+ /events/**", "+ /events"],
    )?;
    let metrics = b.view("TextDocument", "metrics", "/metrics", &["+ /metrics"])?;
    let (left, _) = b.container(
        ContainerKind::Vertical,
        &[workspace, events, metrics],
        &[6.0, 2.0, 2.0],
    )?;
    let window = VisibleTimeRange {
        timeline: super::SIM_TIMELINE.into(),
        range: TimeRange {
            start: TimeRangeBoundary::CursorRelative(TimeInt((-PLOT_WINDOW_S * 1e9) as i64)),
            end: TimeRangeBoundary::CursorRelative(TimeInt(0)),
        },
    };
    let mut plots = Vec::new();
    for g in PlotGroup::ALL {
        let origin = format!("/plots/{}", g.name());
        let query = format!("+ {origin}/**");
        let v = b.view("TimeSeries", g.title(), &origin, &[query.as_str()])?;
        bp.log(
            format!("{v}/VisibleTimeRanges"),
            &VisibleTimeRanges::new([window.clone()]),
        )?;
        plots.push(v);
    }
    // The side panels folded: the views get the page (they unfold with one click).
    for panel in ["blueprint_panel", "selection_panel"] {
        bp.log(
            panel,
            &PanelBlueprint::new().with_state(PanelState::Collapsed),
        )?;
    }
    let shares = vec![1.0; plots.len()];
    let (right, _) = b.container(ContainerKind::Vertical, &plots, &shares)?;
    let (_, root) = b.container(ContainerKind::Horizontal, &[left, right], &[1.0, 1.0])?;
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(rerun::datatypes::Uuid { bytes: root })),
    )?;
    bp.flush_blocking()?;
    let msgs = storage.take();
    // The memory sink holds its own stream (rerun 0.36): without swapping it out, the stream
    // and its two threads outlive this function, one per logger (each live viewer connection
    // leaked ~1 MiB and two threads, seen in `contourlab soak`).
    bp.disconnect();
    drop(storage);
    let blueprint_id = msgs
        .iter()
        .find_map(|m| match m {
            rerun::log::LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
            _ => None,
        })
        .ok_or("blueprint stream without store info")?;
    rec.send_blueprint(
        msgs,
        rerun::external::re_log_types::BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}

fn rand_salt() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(std::process::id().into());
    h.finish()
}

#[cfg(test)]
mod tests {
    #[test]
    fn ids_are_hyphenated_version_4_uuids() {
        let (b, t) = super::uuid(0x0123_4567_89ab_cdef, 1);
        assert_eq!(t, "01234567-89ab-4def-8000-000000000001");
        assert_eq!(b[6] >> 4, 4);
    }
}
