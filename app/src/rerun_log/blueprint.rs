//! The Rerun layout: the 2D workspace beside plots laid out like the thesis's figures, one
//! per plot group of the signal table.

use super::RerunError;
use rerun::RecordingStream;
use sim::signals::PlotGroup;

/// Sends the blueprint: workspace on the left, a time-series view per plot group on the right.
pub fn send_blueprint(rec: &RecordingStream) -> Result<(), RerunError> {
    use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, TimeSeriesView, Vertical};
    let plots = Vertical::new(PlotGroup::ALL.iter().map(|g| {
        TimeSeriesView::new(g.title())
            .with_origin(format!("plots/{}", g.name()))
            .into()
    }));
    let root = Horizontal::new([
        Spatial2DView::new("workspace")
            .with_origin("workspace")
            .into(),
        plots.into(),
    ]);
    Blueprint::new(root).send(rec, rerun::blueprint::BlueprintActivation::default())?;
    Ok(())
}
