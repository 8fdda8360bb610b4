//! The workspace view: workpiece, arm, tool, contact, normals, velocity vectors, path, drawn
//! from the same [`Scene`] that Rerun logs.

use super::top_bar::{AMBER, GREEN, RED};
use super::{ActionError, Command, StatusLine, Workbench};
use crate::telemetry::ViewerTarget;
use egui::Color32;
use egui_plot::{Arrows, Legend, Line, Plot, Points};
use sim::scene::{Arrow, Scene};
use sim::{RunSetup, Workpiece};
use std::path::PathBuf;
use std::sync::Arc;

impl Workbench {
    pub(super) fn workspace_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Workspace");
        self.workpiece_ui(ui);
        let scene = self
            .last
            .map(|s| Scene::of(&s, &self.plant.arm, self.plant.contact.tool_radius_m));
        let outline = self.outline_mm.clone();
        let path = self.path.points().to_vec();
        Plot::new("xy")
            .data_aspect(1.0)
            .height(380.0)
            .legend(Legend::default().position(egui_plot::Corner::LeftBottom))
            .x_axis_label("x [mm]")
            .y_axis_label("y [mm]")
            .show(ui, |p| {
                p.line(
                    Line::new("workpiece", outline)
                        .color(Color32::GRAY)
                        .width(2.5),
                );
                p.line(Line::new("path", path).color(Color32::LIGHT_BLUE));
                let Some(sc) = scene else { return };
                p.line(
                    Line::new("arm", sc.arm.to_vec())
                        .color(Color32::WHITE)
                        .width(4.0),
                );
                p.points(
                    Points::new("joints", vec![sc.arm[0], sc.arm[1]])
                        .radius(5.0)
                        .color(AMBER),
                );
                p.line(Line::new("tool", sc.tool_outline(48)).color(Color32::YELLOW));
                if let Some(c) = sc.contact {
                    let arrows = [
                        ("normal (estimated)", c.normal_estimated, RED),
                        ("normal (true)", c.normal_true, GREEN),
                        ("v_ref", c.velocity_reference, Color32::LIGHT_GREEN),
                        ("v measured", c.velocity_measured, Color32::LIGHT_RED),
                    ];
                    for (name, a, colour) in arrows {
                        p.arrows(arrow(name, &a).color(colour));
                    }
                }
            });
    }
}

impl Workbench {
    /// Puts a shipped workpiece (by name) on the rig; see [`Workbench::set_workpiece`].
    pub fn load_shipped_workpiece(&mut self, name: &str) -> Result<(), ActionError> {
        let (max, min) = self.plant.workpiece_reach_m();
        let wp = Workpiece::shipped(name, max, min).ok_or_else(|| {
            ActionError::Workpiece(sim::FileError::Invalid {
                file: "workpiece".into(),
                field: "name".into(),
                value: name.into(),
                reason: "no shipped workpiece of that name".into(),
            })
        })??;
        wp.check_start_move(&format!("assets/workpieces/{name}.toml"), &self.plant)?;
        self.set_workpiece(Arc::new(wp), name.to_string())
    }

    /// Puts the workpiece of a file on the rig; see [`Workbench::set_workpiece`].
    pub fn load_workpiece_file(&mut self, path: &str) -> Result<(), ActionError> {
        let (max, min) = self.plant.workpiece_reach_m();
        let wp = Workpiece::load(&PathBuf::from(path), max, min)?;
        wp.check_start_move(path, &self.plant)?;
        self.set_workpiece(Arc::new(wp), path.to_string())
    }

    /// Puts another workpiece on the rig: the loop and the telemetry thread are restarted on it
    /// (a recording in progress is completed first), idle at the home pose with the parameter
    /// set in force and the time scale kept. The run so far becomes the previous run.
    pub fn set_workpiece(&mut self, wp: Arc<Workpiece>, choice: String) -> Result<(), ActionError> {
        self.rt.shutdown();
        self.telemetry.shutdown();
        for n in self.telemetry.take_notices() {
            self.log_level(self.now_s(), n.level, n.text);
        }
        // A viewer spawned at launch is still there: connect to it instead of spawning another.
        let viewer = match &self.viewer {
            ViewerTarget::Spawn => ViewerTarget::Connect(self.viewer_url.clone()),
            v => v.clone(),
        };
        let setup = RunSetup::new(self.applied, self.plant, wp.clone(), self.seed)
            .with_faults(self.fault_plan);
        let (rt, telemetry) =
            super::spawn_threads(setup, self.realtime, viewer.clone(), self.geometry_hz)
                .map_err(ActionError::Restart)?;
        self.rt = rt;
        self.telemetry = telemetry;
        self.viewer = viewer;
        self.outline_mm = sim::scene::outline_mm(&wp.contour);
        self.workpiece = wp;
        self.workpiece_choice = choice;
        self.sent_version = 0;
        self.applied_version = 0;
        self.paused = false;
        if self.time_scale != 1.0 {
            self.command(Command::SetTimeScale(self.time_scale));
        }
        let text = format!("workpiece: {}", self.workpiece.name);
        self.log(self.now_s(), text);
        Ok(())
    }

    /// The workpiece selector: the shipped library, or a file (TOML). Loading one restarts the
    /// rig on it, idle; bad files get the command line's errors.
    fn workpiece_ui(&mut self, ui: &mut egui::Ui) {
        let mut chosen: Option<&'static str> = None;
        ui.horizontal(|ui| {
            let l = ui.label("workpiece");
            egui::ComboBox::from_id_salt("workpiece")
                .selected_text(self.workpiece_choice.clone())
                .show_ui(ui, |ui| {
                    for (name, _) in sim::WORKPIECES {
                        let r = ui.selectable_label(self.workpiece_choice == *name, *name);
                        let r = match sim::Workpiece::library_summary(name) {
                            Some(what) => r.on_hover_text(what),
                            None => r,
                        };
                        if r.clicked() {
                            chosen = Some(name);
                        }
                    }
                })
                .response
                .labelled_by(l.id)
                .on_hover_text("Loading a workpiece resets the rig to idle on it");
        });
        if let Some(name) = chosen {
            self.workpiece_message = Some(match self.load_shipped_workpiece(name) {
                Ok(()) => StatusLine::ok(format!("workpiece {name} loaded: press Start")),
                Err(e) => StatusLine::error(&e),
            });
        }
        ui.horizontal(|ui| {
            let l = ui.label("workpiece file");
            ui.add(egui::TextEdit::singleline(&mut self.workpiece_path).desired_width(180.0))
                .labelled_by(l.id);
            if ui.button("Load file").clicked() {
                let path = self.workpiece_path.trim().to_string();
                self.workpiece_message = Some(match self.load_workpiece_file(&path) {
                    Ok(()) => StatusLine::ok(format!("workpiece {path} loaded: press Start")),
                    Err(e) => StatusLine::error(&e),
                });
            }
        });
        if let Some(m) = &self.workpiece_message {
            ui.label(super::top_bar::status_text(m));
        }
    }
}

fn arrow(name: &str, a: &Arrow) -> Arrows<'static> {
    Arrows::new(name.to_string(), vec![a.origin], vec![a.tip()])
}
