//! Drawing the workbench: top bar, instrument panel, workspace view, displays and plotters.

use super::fields::{FIELDS, FieldState, parse_entry};
use super::{Workbench, history::Row};
use crate::rt::Command;
use control::{Phase, TangentController};
use egui::{Color32, RichText};
use egui_plot::{Arrows, Legend, Line, Plot, Points};

const RED: Color32 = Color32::from_rgb(220, 50, 50);
const AMBER: Color32 = Color32::from_rgb(230, 160, 30);
const GREEN: Color32 = Color32::from_rgb(60, 170, 80);

impl Workbench {
    /// The whole window.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("buttons").show(ui, |ui| self.top_bar_ui(ui));
        egui::Panel::left("instruments")
            .default_size(350.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.instrument_panel_ui(ui));
            });
        egui::Panel::right("workspace")
            .default_size(440.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.workspace_ui(ui);
                    self.displays_ui(ui);
                });
            });
        egui::CentralPanel::default().show(ui, |ui| self.plots_ui(ui));
    }

    fn top_bar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            if ui
                .button("Start")
                .on_hover_text("bias capture, move to start, approach, track")
                .clicked()
            {
                self.command(Command::Start);
            }
            let pause_label = if self.paused { "Resume" } else { "Pause" };
            if ui.button(pause_label).clicked() {
                self.command(if self.paused {
                    Command::Resume
                } else {
                    Command::Pause
                });
            }
            if ui
                .button("Stop")
                .on_hover_text("brake the arm to rest")
                .clicked()
            {
                self.command(Command::Stop);
            }
            let estop = egui::Button::new(
                RichText::new("EMERGENCY STOP")
                    .color(Color32::WHITE)
                    .strong(),
            )
            .fill(RED);
            if ui.add(estop).on_hover_text("drives off at once").clicked() {
                self.command(Command::EmergencyStop);
            }
            if ui
                .button("Reset")
                .on_hover_text("back to the home pose, idle")
                .clicked()
            {
                self.command(Command::Reset);
            }
            ui.separator();
            if self.streaming.recording.is_some() {
                if ui
                    .add(egui::Button::new(
                        RichText::new("Stop recording").color(RED),
                    ))
                    .clicked()
                {
                    self.stop_recording();
                }
            } else if ui
                .button("Record")
                .on_hover_text("write .rrd and .csv of every tick into the folder of the Rerun box")
                .clicked()
            {
                self.start_recording();
            }
            ui.separator();
            let scale_label = ui.label("time scale");
            let mut scale = self.time_scale;
            egui::ComboBox::from_id_salt("time scale")
                .selected_text(format!("{scale}×"))
                .show_ui(ui, |ui| {
                    for s in [0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0] {
                        ui.selectable_value(&mut scale, s, format!("{s}×"));
                    }
                })
                .response
                .labelled_by(scale_label.id);
            if scale != self.time_scale {
                self.command(Command::SetTimeScale(scale));
            }
            ui.separator();
            let (phase, stop) = self
                .last
                .map_or((Phase::Idle, None), |s| (s.tel.phase, s.tel.stop));
            ui.label("phase:");
            ui.label(RichText::new(phase.label()).strong());
            if self.paused {
                ui.label(RichText::new("PAUSED").color(AMBER).strong());
            }
            ui.separator();
            match (stop, &self.loop_fault) {
                (_, Some(f)) => ui.label(RichText::new(format!("FAULT: {f}")).color(RED).strong()),
                (Some(s @ control::SafetyStop::EndOfContour), None) => {
                    ui.label(RichText::new(format!("done: {s}")).color(GREEN).strong())
                }
                (Some(s), None) => {
                    ui.label(RichText::new(format!("STOPPED: {s}")).color(RED).strong())
                }
                (None, None) => ui.label(RichText::new("safety: ok").color(GREEN)),
            };
            ui.separator();
            ui.label(format!("{:.0} fps", self.fps));
        });
    }

    fn instrument_panel_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Instrument panel");
        ui.horizontal(|ui| {
            let label = ui.label("tangent controller");
            let mut c = self.edited.velocity.controller;
            egui::ComboBox::from_id_salt("tangent controller")
                .selected_text(c.label())
                .show_ui(ui, |ui| {
                    for t in [
                        TangentController::PDob,
                        TangentController::DynamicsPi,
                        TangentController::ConventionalPi,
                    ] {
                        ui.selectable_value(&mut c, t, t.label());
                    }
                })
                .response
                .labelled_by(label.id);
            if c != self.edited.velocity.controller {
                let mut p = self.edited;
                p.velocity.controller = c;
                if let Err(e) = self.apply(p) {
                    self.file_message = Some(Err(e));
                }
            }
        });
        ui.spacing_mut().slider_width = 90.0;
        egui::Grid::new("fields")
            .num_columns(4)
            .spacing([6.0, 4.0])
            .show(ui, |ui| {
                for (i, spec) in FIELDS.iter().enumerate() {
                    let label = ui.label(spec.label).on_hover_text(spec.help);
                    let mut v = (spec.get)(&self.edited);
                    let mut commit: Option<f64> = None;
                    let slider = ui
                        .add(egui::Slider::new(&mut v, spec.lo..=spec.hi).show_value(false))
                        .labelled_by(label.id);
                    if slider.changed() {
                        commit = Some(v);
                    }
                    let st: &mut FieldState = &mut self.fields[i];
                    let text = ui
                        .add_sized([80.0, 18.0], egui::TextEdit::singleline(&mut st.text))
                        .labelled_by(label.id);
                    if text.lost_focus() {
                        match parse_entry(spec, &st.text) {
                            Ok(x) => commit = Some(x),
                            Err(e) => st.error = Some(e),
                        }
                    }
                    ui.label(spec.unit);
                    ui.end_row();
                    if let Some(x) = commit {
                        let mut p = self.edited;
                        (spec.set)(&mut p, x);
                        if p != self.edited {
                            if let Err(e) = self.apply(p) {
                                self.fields[i].error = Some(e);
                            }
                        } else {
                            let edited = self.edited;
                            self.fields[i].reset(spec, &edited);
                        }
                    }
                    if let Some(e) = &self.fields[i].error {
                        ui.label("");
                        ui.label(RichText::new(format!("refused: {e}")).color(RED));
                        ui.end_row();
                    }
                }
            });
        ui.horizontal(|ui| {
            if self.pending() {
                ui.label(
                    RichText::new(format!(
                        "pending: set {} sent, set {} in force",
                        self.sent_version, self.applied_version
                    ))
                    .color(AMBER),
                );
            } else {
                ui.label(
                    RichText::new(format!("applied: set {} in force", self.applied_version))
                        .color(GREEN),
                );
            }
        });
        ui.separator();
        ui.heading("Parameter sets");
        ui.horizontal(|ui| {
            let preset_label = ui.label("preset");
            let mut chosen: Option<&'static str> = None;
            egui::ComboBox::from_id_salt("preset")
                .selected_text(self.loaded.meta.label.clone())
                .show_ui(ui, |ui| {
                    for name in Workbench::preset_names() {
                        if ui.selectable_label(false, name).clicked() {
                            chosen = Some(name);
                        }
                    }
                })
                .response
                .labelled_by(preset_label.id);
            if let Some(name) = chosen {
                self.file_message = Some(
                    self.load_preset(name)
                        .map(|()| format!("loaded preset {name}")),
                );
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("file");
            ui.add(egui::TextEdit::singleline(&mut self.file_path).desired_width(200.0))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Load").clicked() {
                let path = self.file_path.clone();
                self.file_message = Some(self.load_file(&path).map(|()| format!("loaded {path}")));
            }
            let overwrite_id = ui.scope_id().with("overwrite");
            let mut overwrite = ui.data(|d| d.get_temp::<bool>(overwrite_id).unwrap_or(false));
            if ui.button("Save").clicked() {
                let path = self.file_path.clone();
                self.file_message = Some(
                    self.save_file(&path, overwrite)
                        .map(|()| format!("saved {path}")),
                );
            }
            ui.checkbox(&mut overwrite, "overwrite");
            ui.data_mut(|d| d.insert_temp(overwrite_id, overwrite));
        });
        match &self.file_message {
            Some(Ok(m)) => {
                ui.label(RichText::new(m).color(GREEN));
            }
            Some(Err(e)) => {
                ui.label(RichText::new(format!("error: {e}")).color(RED));
            }
            None => {}
        }
        ui.separator();
        self.rerun_ui(ui);
        ui.separator();
        ui.label(RichText::new(format!("differs from \"{}\":", self.loaded.meta.label)).strong());
        let diffs = self.differences();
        if diffs.is_empty() {
            ui.label("nothing");
        } else {
            egui::Grid::new("diffs").show(ui, |ui| {
                for (label, base, now, unit) in diffs {
                    ui.label(label);
                    ui.label(format!("{base} -> {now} {unit}"));
                    ui.end_row();
                }
            });
        }
    }

    fn rerun_ui(&mut self, ui: &mut egui::Ui) {
        use crate::telemetry::ViewerTarget;
        ui.heading("Rerun");
        let st = self.streaming.clone();
        ui.horizontal(|ui| {
            if ui.button("No viewer").clicked() {
                self.set_viewer(ViewerTarget::None);
            }
            if ui
                .button("Spawn viewer")
                .on_hover_text("starts `rerun` from PATH (pip install rerun-sdk==0.36.3)")
                .clicked()
            {
                self.set_viewer(ViewerTarget::Spawn);
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("viewer URL");
            ui.add(egui::TextEdit::singleline(&mut self.viewer_url).desired_width(150.0))
                .labelled_by(l.id);
            if ui.button("Connect").clicked() {
                let url = self.viewer_url.trim().to_string();
                self.set_viewer(ViewerTarget::Connect(url));
            }
        });
        let live = if st.viewer.is_empty() || st.viewer == "none" {
            RichText::new("live: none").color(Color32::GRAY)
        } else if st.connected {
            RichText::new(format!("live: {} (connected)", st.viewer)).color(GREEN)
        } else {
            RichText::new(format!("live: {} (not connected, retrying)", st.viewer)).color(AMBER)
        };
        ui.label(live);
        ui.label(format!(
            "live ticks sent {}, dropped {}; window drops {}; telemetry thread {:.1}% of a core",
            st.live_sent,
            st.live_drops,
            st.window_drops,
            st.busy_fraction * 100.0
        ));
        ui.horizontal(|ui| {
            let l = ui.label("geometry rate");
            let mut hz = self.geometry_hz;
            if ui
                .add(
                    egui::Slider::new(&mut hz, 1.0..=1000.0)
                        .logarithmic(true)
                        .suffix(" Hz"),
                )
                .labelled_by(l.id)
                .drag_stopped()
            {
                self.set_geometry_hz(hz);
            }
            self.geometry_hz = hz;
        });
        ui.horizontal(|ui| {
            let l = ui.label("record to folder");
            ui.add(egui::TextEdit::singleline(&mut self.record_dir).desired_width(150.0))
                .labelled_by(l.id);
        });
        if let Some((rrd, _)) = &st.recording {
            ui.label(
                RichText::new(format!(
                    "REC {} ({} ticks)",
                    rrd.display(),
                    st.recorded_ticks
                ))
                .color(RED),
            );
        }
        if st.recording_gaps > 0 {
            ui.label(
                RichText::new(format!(
                    "recording has {} gaps in its tick sequence",
                    st.recording_gaps
                ))
                .color(RED),
            );
        }
        if let Some(e) = self.events.iter().rev().find(|e| {
            e.text.starts_with("error:")
                || e.text.starts_with("recorded")
                || e.text.starts_with("recording")
        }) {
            let color = if e.text.starts_with("error:") {
                RED
            } else {
                GREEN
            };
            ui.label(RichText::new(&e.text).color(color));
        }
    }

    fn workspace_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Workspace");
        let arm = self.plant.arm;
        let r_tool = self.plant.contact.tool_radius_m;
        let contour = contour_points_mm(&self.workpiece);
        let last = self.last;
        let path: Vec<[f64; 2]> = self.path.iter().map(|p| [p[0] * 1e3, p[1] * 1e3]).collect();
        Plot::new("xy")
            .data_aspect(1.0)
            .height(380.0)
            .legend(Legend::default().position(egui_plot::Corner::LeftBottom))
            .x_axis_label("x [mm]")
            .y_axis_label("y [mm]")
            .show(ui, |p| {
                p.line(
                    Line::new("workpiece", contour)
                        .color(Color32::GRAY)
                        .width(2.5),
                );
                p.line(Line::new("path", path).color(Color32::LIGHT_BLUE));
                let Some(s) = last else { return };
                let t = &s.tel;
                let (q1, q2) = (t.q1_rad, t.q2_rad);
                let elbow = [arm.l1 * q1.cos() * 1e3, arm.l1 * q1.sin() * 1e3];
                let tip = [t.tip_x_m * 1e3, t.tip_y_m * 1e3];
                let _ = q2;
                p.line(
                    Line::new("arm", vec![[0.0, 0.0], elbow, tip])
                        .color(Color32::WHITE)
                        .width(4.0),
                );
                p.points(
                    Points::new("joints", vec![[0.0, 0.0], elbow])
                        .radius(5.0)
                        .color(AMBER),
                );
                let circle: Vec<[f64; 2]> = (0..=48)
                    .map(|k| {
                        let a = k as f64 / 48.0 * std::f64::consts::TAU;
                        [
                            tip[0] + r_tool * 1e3 * a.cos(),
                            tip[1] + r_tool * 1e3 * a.sin(),
                        ]
                    })
                    .collect();
                p.line(Line::new("tool", circle).color(Color32::YELLOW));
                if t.phase == Phase::Tracking {
                    let n = [t.theta_n_rad.cos(), t.theta_n_rad.sin()];
                    let contact = [tip[0] + n[0] * r_tool * 1e3, tip[1] + n[1] * r_tool * 1e3];
                    let nt = [s.truth.normal_rad.cos(), s.truth.normal_rad.sin()];
                    p.arrows(
                        Arrows::new(
                            "normal (estimated)",
                            vec![contact],
                            vec![[contact[0] + 30.0 * n[0], contact[1] + 30.0 * n[1]]],
                        )
                        .color(RED),
                    );
                    p.arrows(
                        Arrows::new(
                            "normal (true)",
                            vec![contact],
                            vec![[contact[0] + 30.0 * nt[0], contact[1] + 30.0 * nt[1]]],
                        )
                        .color(GREEN),
                    );
                    // Velocity vectors: 1 mm/s drawn as 5 mm.
                    let k = 5e3;
                    p.arrows(
                        Arrows::new(
                            "v_ref",
                            vec![tip],
                            vec![[tip[0] + k * t.v_ref_x_m_s, tip[1] + k * t.v_ref_y_m_s]],
                        )
                        .color(Color32::LIGHT_GREEN),
                    );
                    p.arrows(
                        Arrows::new(
                            "v measured",
                            vec![tip],
                            vec![[tip[0] + k * t.tip_vx_m_s, tip[1] + k * t.tip_vy_m_s]],
                        )
                        .color(Color32::LIGHT_RED),
                    );
                }
            });
    }

    fn displays_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Displays");
        let Some(s) = self.last else {
            ui.label("no samples yet");
            return;
        };
        let t = &s.tel;
        egui::Grid::new("displays")
            .num_columns(4)
            .striped(true)
            .show(ui, |ui| {
                row(
                    ui,
                    "normal force",
                    format!("{:7.2} N", t.force_normal_n),
                    "f_ref",
                    format!("{:7.2} N", t.f_ref_n),
                );
                row(
                    ui,
                    "tangent vel.",
                    format!("{:7.2} mm/s", t.tangent_velocity_m_s * 1e3),
                    "v_c",
                    format!("{:7.2} mm/s", t.v_c_m_s * 1e3),
                );
                row(
                    ui,
                    "θ_n",
                    format!("{:7.2}°", t.theta_n_rad.to_degrees()),
                    "θ_n true",
                    format!("{:7.2}°", s.truth.normal_rad.to_degrees()),
                );
                row(
                    ui,
                    "t·F_dis (estimate)",
                    format!("{:7.2} N", t.tangent_disturbance_n),
                    "f_t",
                    format!("{:7.2} N", t.f_t_n),
                );
                row(
                    ui,
                    "τ1",
                    format!("{:7.2} N m", t.tau1_nm),
                    "τ2",
                    format!("{:7.2} N m", t.tau2_nm),
                );
                row(
                    ui,
                    "contact",
                    if t.in_contact > 0.0 {
                        "yes".into()
                    } else {
                        "no".into()
                    },
                    "θ_n update",
                    if t.estimator_updating > 0.0 {
                        "on".into()
                    } else {
                        "off".into()
                    },
                );
                row(
                    ui,
                    "sim time",
                    format!("{:8.3} s", t.time_s),
                    "end reached",
                    if s.end_reached {
                        "yes".into()
                    } else {
                        "no".into()
                    },
                );
            });
        ui.heading("Loop health");
        let st = self.stats;
        egui::Grid::new("health")
            .num_columns(4)
            .striped(true)
            .show(ui, |ui| {
                row(
                    ui,
                    "rate",
                    format!("{:.0} Hz", st.achieved_rate_hz),
                    "scheduler",
                    st.scheduler.to_string(),
                );
                row(
                    ui,
                    "lateness p50/p99",
                    format!(
                        "{:.0}/{:.0} µs",
                        st.wake_lateness_p50_us, st.wake_lateness_p99_us
                    ),
                    "max",
                    format!("{:.0} µs", st.wake_lateness_max_us),
                );
                row(
                    ui,
                    "compute p50/p99",
                    format!(
                        "{:.0}/{:.0} µs",
                        st.tick_compute_p50_us, st.tick_compute_p99_us
                    ),
                    "max",
                    format!("{:.0} µs", st.tick_compute_max_us),
                );
                row(
                    ui,
                    "overruns",
                    st.overruns.to_string(),
                    "missed ticks",
                    st.missed_ticks.to_string(),
                );
                row(
                    ui,
                    "telemetry drops",
                    st.telemetry_drops.to_string(),
                    "tick allocations",
                    st.tick_allocations.to_string(),
                );
            });
        ui.heading("Events");
        for e in self.events.iter().rev().take(8) {
            ui.label(RichText::new(format!("{:8.3} s  {}", e.time_s, e.text)).small());
        }
    }

    fn plots_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let wl = ui.label("window");
            ui.add(
                egui::Slider::new(&mut self.window_s, 1.0..=super::HISTORY_SECS)
                    .suffix(" s")
                    .logarithmic(true),
            )
            .labelled_by(wl.id);
            ui.checkbox(&mut self.frozen, "freeze");
            ui.label(format!("{} samples", self.history.len()));
        });
        let t1 = self.history.latest_t().unwrap_or(0.0);
        let t0 = t1 - self.window_s;
        let buckets = (ui.available_width() as usize).clamp(100, 2000);
        let h = ((ui.available_height() - 10.0) / 5.0).max(60.0);
        let link = ui.scope_id().with("time axis");
        type Series<'a> = (&'a str, Color32, fn(&Row) -> f32);
        let plots: [(&str, &str, [Series; 2]); 5] = [
            (
                "force",
                "N",
                [
                    ("n·F_m", Color32::LIGHT_BLUE, |r| r.force_n),
                    ("f_ref", Color32::GRAY, |r| r.f_ref_n),
                ],
            ),
            (
                "velocity",
                "mm/s",
                [
                    ("t·v (measured)", Color32::LIGHT_RED, |r| r.vel_mm_s),
                    ("v_c", Color32::GRAY, |r| r.v_c_mm_s),
                ],
            ),
            (
                "theta_n",
                "deg",
                [
                    ("θ_n", RED, |r| r.theta_deg),
                    ("θ_n true", GREEN, |r| r.theta_true_deg),
                ],
            ),
            (
                "disturbance",
                "N",
                [
                    ("t·F_dis (estimate)", AMBER, |r| r.dis_n),
                    ("", Color32::TRANSPARENT, |_| f32::NAN),
                ],
            ),
            (
                "torques",
                "N m",
                [
                    ("τ1", Color32::LIGHT_BLUE, |r| r.tau1),
                    ("τ2", Color32::LIGHT_GREEN, |r| r.tau2),
                ],
            ),
        ];
        let frozen = self.frozen;
        for (name, unit, series) in plots {
            let data: Vec<(String, Color32, Vec<[f64; 2]>)> = series
                .iter()
                .filter(|(label, ..)| !label.is_empty())
                .map(|(label, color, f)| {
                    (
                        label.to_string(),
                        *color,
                        self.history.decimated(t0, t1, buckets, f),
                    )
                })
                .collect();
            Plot::new(name)
                .height(h)
                .legend(Legend::default())
                .link_axis(link, [true, false])
                .y_axis_label(format!("{name} [{unit}]"))
                .show(ui, |p| {
                    if !frozen {
                        p.set_plot_bounds_x(t0..=t1.max(t0 + 1e-3));
                    }
                    for (label, color, pts) in data {
                        p.line(Line::new(label, pts).color(color));
                    }
                });
        }
    }
}

fn contour_points_mm(w: &sim::Workpiece) -> Vec<[f64; 2]> {
    let c = &w.contour;
    let n = 400;
    (0..=n)
        .map(|k| c.point_at(c.length_m() * k as f64 / n as f64))
        .map(|p| [p.x * 1e3, p.y * 1e3])
        .collect()
}

/// One row of a four-column display grid: name, value, name, value.
fn row(ui: &mut egui::Ui, a: &str, b: String, c: &str, d: String) {
    ui.label(a);
    ui.label(RichText::new(b).monospace());
    ui.label(c);
    ui.label(RichText::new(d).monospace());
    ui.end_row();
}
