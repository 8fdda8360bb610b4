//! The plotters: one plot per plot group of the signal table, over a moving window of the
//! history, decimated to the plot's pixel width with minimum and maximum kept.

use super::HISTORY_SECS;
use super::run::RunView;
use egui::Color32;
use egui_plot::{Legend, Line, Plot};
use sim::signals::{self, PlotGroup};

/// The plotters' settings.
pub struct PlotsPanel {
    /// Plot window, s.
    pub window_s: f64,
    /// Plots frozen (data still recorded).
    pub frozen: bool,
    /// Which plots are shown, in [`PlotGroup::ALL`] order.
    pub shown_plots: [bool; PlotGroup::ALL.len()],
    /// Whether the plots draw the previous run.
    pub show_previous: bool,
}

impl Default for PlotsPanel {
    fn default() -> Self {
        Self {
            window_s: 30.0,
            frozen: false,
            shown_plots: PlotGroup::ALL.map(PlotGroup::shown_by_default),
            show_previous: true,
        }
    }
}

impl PlotsPanel {
    /// The plots of the run's history, the previous run faded behind them.
    pub fn ui(&mut self, ui: &mut egui::Ui, run: &RunView) {
        ui.horizontal_wrapped(|ui| {
            let wl = ui.label("window");
            ui.add(
                egui::Slider::new(&mut self.window_s, 1.0..=HISTORY_SECS)
                    .suffix(" s")
                    .logarithmic(true),
            )
            .labelled_by(wl.id);
            ui.checkbox(&mut self.frozen, "freeze");
            if run.previous.is_some() {
                ui.checkbox(&mut self.show_previous, "previous run")
                    .on_hover_text(
                        "the run before the last Reset, faded, its Start lined up with this run's",
                    );
            }
            ui.label(format!("{} samples", run.history.len()));
            ui.separator();
            for (g, shown) in PlotGroup::ALL.iter().zip(self.shown_plots.iter_mut()) {
                ui.checkbox(shown, g.name()).on_hover_text(g.title());
            }
        });
        let t1 = run.history.latest_t().unwrap_or(0.0);
        let t0 = t1 - self.window_s;
        let buckets = (ui.available_width() as usize).clamp(100, 2000);
        let shown = self.shown_plots.iter().filter(|s| **s).count().max(1);
        let h = ((ui.available_height() - 10.0) / shown as f32).max(60.0);
        let link = ui.scope_id().with("time axis");
        let frozen = self.frozen;
        for (g, _) in PlotGroup::ALL
            .iter()
            .zip(self.shown_plots)
            .filter(|(_, shown)| *shown)
        {
            // The previous run, shifted so that its start lines up with this run's (drawn once
            // this run has started).
            let previous = run
                .previous
                .as_ref()
                .filter(|_| self.show_previous)
                .and_then(|p| Some((&p.history, run.run_start_s? - p.start_s?)));
            let mut data: Vec<(String, Color32, Vec<[f64; 2]>)> = Vec::new();
            for (i, (_, p)) in signals::plotted()
                .enumerate()
                .filter(|(_, (_, p))| p.group == *g)
            {
                let [r, gr, b] = p.colour;
                let colour = Color32::from_rgb(r, gr, b);
                if let Some((h, shift)) = previous {
                    let mut pts = h.decimated(t0 - shift, t1 - shift, buckets, i);
                    for q in &mut pts {
                        q[0] += shift;
                    }
                    data.push((
                        format!("previous {}", p.label),
                        colour.gamma_multiply(0.5),
                        pts,
                    ));
                }
                data.push((
                    p.label.to_string(),
                    colour,
                    run.history.decimated(t0, t1, buckets, i),
                ));
            }
            Plot::new(g.name())
                .height(h)
                .legend(Legend::default())
                .link_axis(link, [true, false])
                .y_axis_label(format!("{} [{}]", g.name(), g.unit()))
                .show(ui, |p| {
                    if !frozen {
                        p.set_plot_bounds_x(t0..=t1.max(t0 + 1e-3));
                    }
                    for (label, colour, pts) in data {
                        p.line(Line::new(label, pts).color(colour));
                    }
                });
        }
    }
}
