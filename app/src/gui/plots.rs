//! The plotters: one plot per plot group of the signal table, over a moving window of the
//! history, decimated to the plot's pixel width with minimum and maximum kept; two measurement
//! cursors with their readout; the plots' order and the layout menu.
//!
//! Cursors: with "cursors" ticked, two vertical lines (1 and 2) are drawn on every plot; a
//! click or a drag in a plot moves the nearer one there (the plots do not pan while cursors are
//! on), and the readout gives, for each trace of the shown plots, its value at each cursor
//! (the last tick at or before it), the difference and Δt. The cursors stay at their times of
//! the run; freeze the plots to measure a moving run.

use super::HISTORY_SECS;
use super::history::History;
use super::layout::{Layout, PlotEntry, PlotOrder};
use super::run::RunView;
use egui::Color32;
use egui_plot::{Legend, Line, Plot, VLine};
use sim::signals::{self, PlotGroup};

/// The plotters' settings.
pub struct PlotsPanel {
    /// Plot window, s.
    pub window_s: f64,
    /// Plots frozen (data still recorded).
    pub frozen: bool,
    /// The plots in drawing order, with whether each is shown.
    pub order: PlotOrder,
    /// Whether the plots draw the previous run.
    pub show_previous: bool,
    /// The measurement cursors' times, s of the run (`None`: cursors off).
    pub cursors: Option<[f64; 2]>,
}

impl Default for PlotsPanel {
    fn default() -> Self {
        Self {
            window_s: 30.0,
            frozen: false,
            order: PlotGroup::ALL.map(|g| (g, g.shown_by_default())),
            show_previous: true,
            cursors: None,
        }
    }
}

/// One trace's readout at the two cursors.
#[derive(Clone, Debug, PartialEq)]
pub struct CursorReading {
    /// The signal's name (its CSV column).
    pub signal: &'static str,
    /// The trace's legend label.
    pub label: &'static str,
    /// Its plot's unit.
    pub unit: &'static str,
    /// The value at cursor 1 and 2 (the last tick at or before each), `None` outside the
    /// history.
    pub at: [Option<f64>; 2],
}

impl CursorReading {
    /// Value at cursor 2 minus value at cursor 1.
    pub fn difference(&self) -> Option<f64> {
        Some(self.at[1]? - self.at[0]?)
    }
}

/// The readout of every trace of the shown plots at the cursors `c`, in drawing order.
pub fn cursor_readout(history: &History, order: &PlotOrder, c: [f64; 2]) -> Vec<CursorReading> {
    let mut out = Vec::new();
    for (g, _) in order.iter().filter(|(_, shown)| *shown) {
        for (i, (sig, p)) in signals::plotted()
            .enumerate()
            .filter(|(_, (_, p))| p.group == *g)
        {
            out.push(CursorReading {
                signal: sig.name,
                label: p.label,
                unit: g.unit(),
                at: c.map(|t| history.value_at(t, i)),
            });
        }
    }
    out
}

impl PlotsPanel {
    /// Whether plot group `g` is shown.
    pub fn shown(&self, g: PlotGroup) -> bool {
        self.order.iter().any(|(o, shown)| *o == g && *shown)
    }

    /// Shows or hides plot group `g`.
    pub fn set_shown(&mut self, g: PlotGroup, on: bool) {
        for (o, shown) in &mut self.order {
            if *o == g {
                *shown = on;
            }
        }
    }

    /// Moves the plot at `i` of the drawing order one place up (`-1`) or down (`1`).
    pub fn move_plot(&mut self, i: usize, by: isize) {
        let j = i as isize + by;
        if i < self.order.len() && (0..self.order.len() as isize).contains(&j) {
            self.order.swap(i, j as usize);
        }
    }

    /// Takes what a layout says of the plots.
    pub fn take_layout(&mut self, l: &Layout) {
        if let Some(w) = l.window_s {
            self.window_s = w;
        }
        if let Some(p) = l.show_previous {
            self.show_previous = p;
        }
        if let Some(order) = l.plot_order() {
            self.order = order;
        }
        if let Some(on) = l.cursors {
            self.cursors = match (on, self.cursors) {
                (false, _) => None,
                (true, Some(c)) => Some(c),
                (true, None) => Some([self.window_s / 3.0, 2.0 * self.window_s / 3.0]),
            };
        }
    }

    /// The plots' part of the window's layout.
    pub fn layout(&self) -> Layout {
        Layout {
            window_s: Some(self.window_s),
            show_previous: Some(self.show_previous),
            cursors: Some(self.cursors.is_some()),
            plots: self
                .order
                .iter()
                .map(|(g, shown)| PlotEntry {
                    name: g.name().to_string(),
                    shown: *shown,
                })
                .collect(),
            ..Layout::default()
        }
    }

    /// Cursors at a third and two thirds of the plot window ending at `t1`.
    fn place_cursors(&mut self, t1: f64) {
        let t0 = t1 - self.window_s;
        self.cursors = Some([t0 + self.window_s / 3.0, t0 + 2.0 * self.window_s / 3.0]);
    }

    /// The plots of the run's history, the previous run faded behind them.
    pub fn ui(&mut self, ui: &mut egui::Ui, run: &RunView) {
        let t1 = run.history.latest_t().unwrap_or(0.0);
        ui.horizontal_wrapped(|ui| {
            let wl = ui.label("window");
            ui.add(
                egui::Slider::new(&mut self.window_s, 1.0..=HISTORY_SECS)
                    .suffix(" s")
                    .logarithmic(true),
            )
            .labelled_by(wl.id);
            ui.checkbox(&mut self.frozen, "freeze");
            let mut cursors = self.cursors.is_some();
            if ui
                .checkbox(&mut cursors, "cursors")
                .on_hover_text(
                    "two measurement cursors: click or drag in a plot to move the nearer",
                )
                .changed()
            {
                if cursors {
                    self.place_cursors(t1);
                } else {
                    self.cursors = None;
                }
            }
            if run.previous.is_some() {
                ui.checkbox(&mut self.show_previous, "previous run")
                    .on_hover_text(
                        "the run before the last Reset or the recording opened, faded, its Start \
                         lined up with this run's",
                    );
            }
            ui.label(format!("{} samples", run.history.len()));
            ui.separator();
            for (g, shown) in self.order.iter_mut() {
                ui.checkbox(shown, g.name()).on_hover_text(g.title());
            }
            ui.menu_button("order", |ui| self.order_ui(ui));
        });
        if self.cursors.is_some() {
            self.readout_ui(ui, &run.history);
        }
        let t0 = t1 - self.window_s;
        let buckets = (ui.available_width() as usize).clamp(100, 2000);
        let shown = self.order.iter().filter(|(_, s)| *s).count().max(1);
        let h = ((ui.available_height() - 10.0) / shown as f32).max(60.0);
        let link = ui.scope_id().with("time axis");
        let frozen = self.frozen;
        let mut moved_to = None;
        for (g, _) in self.order.iter().filter(|(_, shown)| *shown) {
            // The previous run, shifted so that its start lines up with this run's (before this
            // run starts, at its own times: both count from 0).
            let previous = run
                .previous
                .as_ref()
                .filter(|_| self.show_previous)
                .map(|p| {
                    let shift = run.run_start_s.unwrap_or(0.0) - p.start_s.unwrap_or(0.0);
                    (&p.history, shift)
                });
            let cursors = self.cursors;
            let r = Plot::new(g.name())
                .height(h)
                .legend(Legend::default())
                .link_axis(link, [true, false])
                .allow_drag(cursors.is_none())
                .y_axis_label(format!("{} [{}]", g.name(), g.unit()))
                .show(ui, |p| {
                    // Live, the window follows the data; frozen, the data are those of the
                    // time axis as it stands (zoomed or panned), however far the run has gone.
                    let (a, b) = if frozen {
                        let bounds = p.plot_bounds();
                        (bounds.min()[0], bounds.max()[0])
                    } else {
                        p.set_plot_bounds_x(t0..=t1.max(t0 + 1e-3));
                        (t0, t1)
                    };
                    for (i, (_, sp)) in signals::plotted()
                        .enumerate()
                        .filter(|(_, (_, sp))| sp.group == *g)
                    {
                        let [r, gr, bl] = sp.colour;
                        let colour = Color32::from_rgb(r, gr, bl);
                        if let Some((h, shift)) = previous {
                            let mut pts = h.decimated(a - shift, b - shift, buckets, i);
                            for q in &mut pts {
                                q[0] += shift;
                            }
                            p.line(
                                Line::new(format!("previous {}", sp.label), pts)
                                    .color(colour.gamma_multiply(0.5)),
                            );
                        }
                        p.line(
                            Line::new(sp.label, run.history.decimated(a, b, buckets, i))
                                .color(colour),
                        );
                    }
                    for x in cursors.into_iter().flatten() {
                        // No name: the cursors stay out of the legend.
                        p.vline(VLine::new("", x).color(Color32::from_rgb(255, 210, 80)));
                    }
                    let r = p.response();
                    (r.clicked() || r.dragged())
                        .then(|| p.pointer_coordinate())
                        .flatten()
                        .map(|c| c.x)
                });
            if let Some(x) = r.inner {
                moved_to = Some(x);
            }
        }
        if let (Some(x), Some(c)) = (moved_to, self.cursors.as_mut()) {
            let k = usize::from((x - c[1]).abs() < (x - c[0]).abs());
            c[k] = x;
        }
    }

    /// The plots' order, with a button to move each up or down.
    fn order_ui(&mut self, ui: &mut egui::Ui) {
        let mut moved = None;
        egui::Grid::new("plot order").show(ui, |ui| {
            for (i, (g, shown)) in self.order.iter_mut().enumerate() {
                ui.checkbox(shown, g.name());
                if ui.small_button("up").clicked() {
                    moved = Some((i, -1));
                }
                if ui.small_button("down").clicked() {
                    moved = Some((i, 1));
                }
                ui.end_row();
            }
        });
        if let Some((i, by)) = moved {
            self.move_plot(i, by);
        }
    }

    /// The cursors' times and, per trace of the shown plots, the values at both, their
    /// difference and Δt.
    fn readout_ui(&mut self, ui: &mut egui::Ui, history: &History) {
        let Some(c) = self.cursors.as_mut() else {
            return;
        };
        ui.horizontal(|ui| {
            for (k, t) in c.iter_mut().enumerate() {
                let l = ui.label(format!("cursor {}", k + 1));
                ui.add(
                    egui::DragValue::new(t)
                        .speed(0.01)
                        .suffix(" s")
                        .max_decimals(3),
                )
                .labelled_by(l.id);
            }
            ui.label(format!("Δt {:.3} s", c[1] - c[0]));
        });
        let c = *c;
        let readout = cursor_readout(history, &self.order, c);
        egui::CollapsingHeader::new("cursor readout")
            .default_open(true)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .max_height(140.0)
                    .show(ui, |ui| {
                        egui::Grid::new("cursor readout grid")
                            .striped(true)
                            .num_columns(4)
                            .show(ui, |ui| {
                                ui.strong("trace");
                                ui.strong(format!("at {:.3} s", c[0]));
                                ui.strong(format!("at {:.3} s", c[1]));
                                ui.strong("difference");
                                ui.end_row();
                                let v = |x: Option<f64>, unit: &str| {
                                    x.map_or("-".to_string(), |x| format!("{x:.4} {unit}"))
                                };
                                for r in readout {
                                    ui.label(r.label);
                                    ui.label(v(r.at[0], r.unit));
                                    ui.label(v(r.at[1], r.unit));
                                    ui.label(v(r.difference(), r.unit));
                                    ui.end_row();
                                }
                            });
                    });
            });
    }
}
