//! The workspace view: workpiece, arm, tool, contact, normals, velocity vectors, path, drawn
//! from the same [`Scene`] that Rerun logs, and the shape the controller measured (the
//! telemetry thread's, as the metrics are), which the operator can save as a workpiece file.

use super::run::RunView;
use super::top_bar::{AMBER, GREEN, RED};
use super::{ActionError, StatusLine};
use egui::Color32;
use egui_plot::{Arrows, Legend, Line, Plot, Points};
use sim::scene::{Arrow, Scene};
use sim::{PlantParams, RecoveredShape, Workpiece};
use std::path::PathBuf;
use std::sync::Arc;

/// A workpiece the operator asked for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WorkpieceRequest {
    /// A shipped one, by name.
    Shipped(&'static str),
    /// A file (TOML or SVG).
    File(String),
}

/// The workspace view and the workpiece on the rig.
pub struct WorkspacePanel {
    /// The workpiece on the rig.
    pub workpiece: Arc<Workpiece>,
    /// The rig's parameters.
    pub plant: PlantParams,
    /// The workpiece's edge, mm (computed once).
    outline_mm: Vec<[f64; 2]>,
    /// The workpiece selector's choice: a shipped name or the file loaded.
    pub workpiece_choice: String,
    /// Path field of the workpiece box.
    pub workpiece_path: String,
    /// Result of the last workpiece load.
    pub workpiece_message: Option<StatusLine>,
    /// Path field of the measured shape's Save (`.toml` or `.svg`).
    pub shape_path: String,
    /// Result of the last Save of the measured shape.
    pub shape_message: Option<StatusLine>,
}

impl WorkspacePanel {
    /// The view of `workpiece` on the rig `plant`.
    pub fn new(workpiece: Arc<Workpiece>, plant: PlantParams) -> Self {
        Self {
            outline_mm: sim::scene::outline_mm(&workpiece.contour),
            workpiece_choice: shipped_name(&workpiece),
            workpiece,
            plant,
            workpiece_path: String::from("piece.toml"),
            workpiece_message: None,
            shape_path: String::from("measured-shape.toml"),
            shape_message: None,
        }
    }

    /// The workpiece is on the rig now (the loop restarted on it), chosen as `choice`.
    pub fn put(&mut self, wp: Arc<Workpiece>, choice: String) {
        self.outline_mm = sim::scene::outline_mm(&wp.contour);
        self.workpiece = wp;
        self.workpiece_choice = choice;
    }

    /// A shipped workpiece by name, checked as the command line checks it.
    pub fn shipped(&self, name: &str) -> Result<Arc<Workpiece>, ActionError> {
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
        Ok(Arc::new(wp))
    }

    /// The workpiece of a file, checked as the command line checks it.
    pub fn from_file(&self, path: &str) -> Result<Arc<Workpiece>, ActionError> {
        let (max, min) = self.plant.workpiece_reach_m();
        let wp = Workpiece::load(&PathBuf::from(path), max, min)?;
        wp.check_start_move(path, &self.plant)?;
        Ok(Arc::new(wp))
    }

    /// The workspace: the workpiece box, then workpiece, arm, tool, contact, normals,
    /// velocity vectors and path, drawn from the same [`Scene`] that Rerun logs. Returns the
    /// workpiece the operator asked for, if any (the workbench loads it).
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        run: &RunView,
        shape: Option<&RecoveredShape>,
    ) -> Option<WorkpieceRequest> {
        ui.heading("Workspace");
        let request = self.workpiece_ui(ui);
        self.shape_ui(ui, shape);
        let shape_mm: Vec<[f64; 2]> = shape
            .map(|s| s.points_m.iter().map(|p| [p.x * 1e3, p.y * 1e3]).collect())
            .unwrap_or_default();
        let scene = run
            .last
            .map(|s| Scene::of(&s, &self.plant.arm, self.plant.contact.tool_radius_m));
        let outline = self.outline_mm.clone();
        let path = run.path.points().to_vec();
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
                p.line(
                    Line::new("shape (measured)", shape_mm)
                        .color(AMBER)
                        .width(1.5),
                );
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
        request
    }

    /// The measured shape's figures and its Save as a workpiece file.
    fn shape_ui(&mut self, ui: &mut egui::Ui, shape: Option<&RecoveredShape>) {
        let points = shape.map_or(0, |s| s.points_m.len());
        let err = |e: Option<f64>| e.map_or("-".to_string(), |e| format!("{e:.3}"));
        ui.add(
            egui::Label::new(format!(
                "measured shape: {points} points, error {} mm RMS, {} mm max (truth)",
                err(shape.and_then(|s| s.error_rms_mm)),
                err(shape.and_then(|s| s.error_max_mm)),
            ))
            .wrap(),
        )
        .on_hover_text(
            "The tool centre moved by the tool radius along the estimated normal, a point every \
             0.25 mm while in contact; the error is its distance from the true contour",
        );
        ui.horizontal(|ui| {
            let l = ui.label("shape file");
            ui.add(egui::TextEdit::singleline(&mut self.shape_path).desired_width(180.0))
                .labelled_by(l.id);
            let save = ui
                .add_enabled(points >= 2, egui::Button::new("Save shape"))
                .on_hover_text("Writes the measured shape as a workpiece file (.toml or .svg) that Load file and --workpiece read; the file must not exist");
            if save.clicked()
                && let Some(shape) = shape
            {
                let path = PathBuf::from(self.shape_path.trim());
                let header = shape.header(
                    &self.workpiece.name,
                    "the contourlab window",
                    &crate::today(),
                );
                self.shape_message = Some(
                    match shape.write_file(&path, &self.workpiece, &header, &self.plant) {
                        Ok(lines) => StatusLine::ok(format!(
                            "wrote the measured shape ({points} points, {lines} lines) to {}",
                            path.display()
                        )),
                        Err(e) => StatusLine::error(&e),
                    },
                );
            }
        });
        if let Some(m) = &self.shape_message {
            ui.label(super::top_bar::status_text(m));
        }
    }

    /// The workpiece selector: the shipped library, or a file (TOML). Loading one restarts the
    /// rig on it, idle; bad files get the command line's errors.
    fn workpiece_ui(&mut self, ui: &mut egui::Ui) -> Option<WorkpieceRequest> {
        let mut request = None;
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
            request = Some(WorkpieceRequest::Shipped(name));
        }
        ui.horizontal(|ui| {
            let l = ui.label("workpiece file");
            ui.add(egui::TextEdit::singleline(&mut self.workpiece_path).desired_width(180.0))
                .labelled_by(l.id);
            if ui.button("Load file").clicked() {
                request = Some(WorkpieceRequest::File(
                    self.workpiece_path.trim().to_string(),
                ));
            }
        });
        if let Some(m) = &self.workpiece_message {
            ui.label(super::top_bar::status_text(m));
        }
        request
    }
}

/// The name in the shipped library of a workpiece, else its own name (a file's).
fn shipped_name(workpiece: &Workpiece) -> String {
    sim::WORKPIECES
        .iter()
        .find(|(name, _)| {
            Workpiece::shipped(name, f64::INFINITY, 0.0)
                .and_then(Result::ok)
                .is_some_and(|w| w == *workpiece)
        })
        .map_or_else(|| workpiece.name.clone(), |(name, _)| (*name).to_string())
}

fn arrow(name: &str, a: &Arrow) -> Arrows<'static> {
    Arrows::new(name.to_string(), vec![a.origin], vec![a.tip()])
}
