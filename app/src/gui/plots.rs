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
    /// The cursor a drag moves (chosen, the nearer, when the drag starts).
    dragging: Option<usize>,
    /// The time axis as last drawn, s.
    shown_x: (f64, f64),
}

/// What the pointer did to the cursors in a plot this frame.
#[derive(Clone, Copy)]
enum CursorAction {
    /// A click: the nearer cursor goes there.
    Click(f64),
    /// A drag began there: the nearer cursor is taken.
    DragStart(f64),
    /// A drag goes on there.
    Drag(f64),
}

impl Default for PlotsPanel {
    fn default() -> Self {
        Self {
            window_s: 30.0,
            frozen: false,
            order: PlotGroup::ALL.map(|g| (g, g.shown_by_default())),
            show_previous: true,
            cursors: None,
            dragging: None,
            shown_x: (0.0, 30.0),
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
                (true, None) => Some(self.cursors_in_view()),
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

    /// Cursors at a third and two thirds of the time axis as last drawn.
    fn cursors_in_view(&self) -> [f64; 2] {
        let (a, b) = self.shown_x;
        [a + (b - a) / 3.0, a + 2.0 * (b - a) / 3.0]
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
                    self.cursors = Some(self.cursors_in_view());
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
        let mut moved = None;
        let mut shown_x = self.shown_x;
        for (g, _) in self.order.iter().filter(|(_, shown)| *shown) {
            // The previous run, shifted so that its start lines up with this run's Start (before
            // this run starts, with the rig's time since its reset: both count from 0).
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
                .allow_scroll(cursors.is_none())
                .allow_boxed_zoom(cursors.is_none())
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
                    let x = p.pointer_coordinate().map(|c| c.x);
                    let primary = egui::PointerButton::Primary;
                    let action = if r.drag_started_by(primary) {
                        x.map(CursorAction::DragStart)
                    } else if r.dragged_by(primary) {
                        x.map(CursorAction::Drag)
                    } else if r.clicked_by(primary) {
                        x.map(CursorAction::Click)
                    } else {
                        None
                    };
                    (action, (a, b))
                });
            let (action, x_range) = r.inner;
            shown_x = x_range;
            if action.is_some() {
                moved = action;
            }
        }
        self.shown_x = shown_x;
        if let Some(c) = self.cursors.as_mut() {
            let nearer = |c: &[f64; 2], x: f64| usize::from((x - c[1]).abs() < (x - c[0]).abs());
            match moved {
                Some(CursorAction::Click(x)) => c[nearer(c, x)] = x,
                Some(CursorAction::DragStart(x)) => {
                    let k = nearer(c, x);
                    self.dragging = Some(k);
                    c[k] = x;
                }
                Some(CursorAction::Drag(x)) => {
                    let k = *self.dragging.get_or_insert_with(|| nearer(c, x));
                    c[k] = x;
                }
                None => self.dragging = None,
            }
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
