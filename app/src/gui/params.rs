//! The instrument panel, generated from the parameter table (`control::PARAMS`): a slider and
//! a numeric entry per parameter, the tangent law, and the parameter-set box (presets, load,
//! save, what differs). [`ParamsPanel`] owns the sets: the one loaded, the one on the panel,
//! the one in force, and sends whole validated sets through the link.
//!
//! A slider never changes a value the user did not touch: its range is only the dragging
//! range (the table's `slider`), separate from the accepted range (`min..=max`); it does not
//! clamp (`SliderClamping::Never`), and its value is committed only when the user drags,
//! clicks or keys it. A loaded K_v = 1000 (accepted up to 10000, slider to 500) stays 1000.

use super::link::Link;
use super::log::EventLog;
use super::{ActionError, StatusLine};
use crate::rt::Command;
use control::{ControllerParams, PARAMS, Panel, ParamError, ParamSpec, TangentController};
use egui::RichText;
use sim::{PRESETS, RunConfig};
use std::path::PathBuf;

/// What one field holds between frames.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldState {
    /// The text being typed.
    pub text: String,
    /// Why the last entry was refused, if it was.
    pub error: Option<String>,
}

impl FieldState {
    pub(crate) fn new(spec: &ParamSpec, p: &ControllerParams) -> Self {
        Self {
            text: format_value((spec.get)(p)),
            error: None,
        }
    }

    pub(crate) fn reset(&mut self, spec: &ParamSpec, p: &ControllerParams) {
        self.text = format_value((spec.get)(p));
        self.error = None;
    }
}

/// Shortest text that reads back as the same value.
pub(crate) fn format_value(v: f64) -> String {
    format!("{v}")
}

/// Why a typed entry is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EntryError {
    /// Not a number at all.
    #[error("{0:?} is not a number")]
    NotANumber(String),
    /// NaN.
    #[error("NaN is not a value")]
    NaN,
    /// An infinity.
    #[error("{0} is not finite")]
    NotFinite(String),
    /// Outside the parameter's accepted range.
    #[error("{value} is outside [{min}, {max}] {unit}")]
    OutOfRange {
        /// The value typed.
        value: f64,
        /// Smallest accepted.
        min: f64,
        /// Largest accepted.
        max: f64,
        /// Its unit.
        unit: &'static str,
    },
}

/// Parses what the operator typed into a field: a finite number within the accepted range.
pub fn parse_entry(spec: &ParamSpec, text: &str) -> Result<f64, EntryError> {
    let t = text.trim();
    let v: f64 = t
        .parse()
        .map_err(|_| EntryError::NotANumber(t.to_string()))?;
    if v.is_nan() {
        return Err(EntryError::NaN);
    }
    if !v.is_finite() {
        return Err(EntryError::NotFinite(t.to_string()));
    }
    if !spec.accepts(v) {
        return Err(EntryError::OutOfRange {
            value: v,
            min: spec.min,
            max: spec.max,
            unit: spec.unit,
        });
    }
    Ok(v)
}

/// The parameter sets of the window and the instrument panel that edits them.
pub struct ParamsPanel {
    /// The set loaded from a preset or file (what "differs" compares against).
    pub loaded: RunConfig,
    /// The set on the panel (validated; sent to the loop as a whole).
    pub edited: ControllerParams,
    /// The set in force, as its `params` event told.
    pub applied: ControllerParams,
    /// Version of the last set sent.
    pub sent_version: u64,
    /// Version in force, as its `params` event told.
    pub applied_version: u64,
    fields: Vec<FieldState>,
    /// Path field of the parameter-file box.
    pub file_path: String,
    /// Result of the last load/save or refused panel action.
    pub file_message: Option<StatusLine>,
}

impl ParamsPanel {
    /// The panel on `loaded`, which the loop runs with (version 0).
    pub fn new(loaded: RunConfig) -> Self {
        let params = loaded.params;
        Self {
            loaded,
            edited: params,
            applied: params,
            sent_version: 0,
            applied_version: 0,
            fields: PARAMS.iter().map(|f| FieldState::new(f, &params)).collect(),
            file_path: String::from("params.toml"),
            file_message: None,
        }
    }

    /// Whether a sent set is not yet reported in force.
    pub fn pending(&self) -> bool {
        self.sent_version != self.applied_version
    }

    /// A set took effect (its `params` event).
    pub fn in_force(&mut self, version: u64, params: &ControllerParams) {
        self.applied = *params;
        self.applied_version = version;
    }

    /// The loop restarted with the set in force as its version 0.
    pub fn restarted(&mut self) {
        self.sent_version = 0;
        self.applied_version = 0;
    }

    /// Validates a whole set and sends it; on error nothing is sent and the reason is
    /// returned. The edits (old → new) go to the event log now as the operator's; the set's
    /// `params` event says when it took effect, in the log, in Rerun and in recordings.
    pub fn apply(
        &mut self,
        candidate: ControllerParams,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ParamError> {
        candidate.validate()?;
        let before = self.edited;
        self.edited = candidate;
        self.sent_version += 1;
        for (spec, st) in PARAMS.iter().zip(self.fields.iter_mut()) {
            if (spec.get)(&before).to_bits() != (spec.get)(&candidate).to_bits() {
                st.reset(spec, &candidate);
            }
        }
        for c in before.changes(&candidate) {
            log.info(now_s, format!("edit {c}"));
        }
        link.command(
            Command::Apply {
                version: self.sent_version,
                params: candidate,
            },
            log,
            now_s,
        );
        Ok(())
    }

    /// Loads a shipped preset and sends it.
    pub fn load_preset(
        &mut self,
        name: &str,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ActionError> {
        let cfg = RunConfig::preset(name)?;
        self.load(cfg, format!("preset {name}"), link, log, now_s)
    }

    /// Loads a parameter file and sends it; a bad file changes nothing and says why.
    pub fn load_file(
        &mut self,
        path: &str,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ActionError> {
        let cfg = RunConfig::load(&PathBuf::from(path))?;
        self.load(cfg, format!("file {path}"), link, log, now_s)
    }

    fn load(
        &mut self,
        cfg: RunConfig,
        what: String,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ActionError> {
        self.apply(cfg.params, link, log, now_s)?;
        self.loaded = cfg;
        log.info(now_s, format!("loaded {what}"));
        Ok(())
    }

    /// Saves the panel's set as a parameter file (refuses to overwrite unless `overwrite`).
    pub fn save_file(
        &mut self,
        path: &str,
        overwrite: bool,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ActionError> {
        let p = PathBuf::from(path);
        if p.exists() && !overwrite {
            return Err(ActionError::Exists { path: path.into() });
        }
        let text = sim::to_toml(&self.loaded.meta.label, &self.edited).map_err(|source| {
            ActionError::Serialise {
                path: path.into(),
                source,
            }
        })?;
        std::fs::write(&p, text).map_err(|source| ActionError::Write {
            path: path.into(),
            source,
        })?;
        log.info(now_s, format!("saved {path}"));
        Ok(())
    }

    /// Values on the panel that differ from the loaded set: (what, loaded, panel with unit).
    pub fn differences(&self) -> Vec<(String, String, String)> {
        self.loaded
            .params
            .changes(&self.edited)
            .map(|c| match c {
                control::ParamChange::Number { spec, old, new } => (
                    spec.symbol.to_string(),
                    format!("{old}"),
                    format!("{new} {}", spec.unit),
                ),
                control::ParamChange::Controller { old, new } => (
                    "tangent controller".into(),
                    old.label().into(),
                    new.label().into(),
                ),
                control::ParamChange::Flag { path, old, new } => {
                    (path.to_string(), old.to_string(), new.to_string())
                }
            })
            .collect()
    }

    /// The instrument panel: the tangent law, the main block, "all parameters", and whether
    /// the set sent is in force.
    pub fn instruments_ui(
        &mut self,
        ui: &mut egui::Ui,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) {
        ui.heading("Instrument panel");
        self.controller_ui(ui, link, log, now_s);
        ui.spacing_mut().slider_width = 90.0;
        egui::Grid::new("fields")
            .num_columns(4)
            .spacing([6.0, 4.0])
            .show(ui, |ui| self.fields_ui(ui, Panel::Main, link, log, now_s));
        egui::CollapsingHeader::new("all parameters")
            .default_open(false)
            .show(ui, |ui| {
                egui::Grid::new("more fields")
                    .num_columns(4)
                    .spacing([6.0, 4.0])
                    .show(ui, |ui| self.fields_ui(ui, Panel::More, link, log, now_s));
            });
        if self.pending() {
            ui.label(
                RichText::new(format!(
                    "pending: set {} sent, set {} in force",
                    self.sent_version, self.applied_version
                ))
                .color(super::top_bar::AMBER),
            );
        } else {
            ui.label(
                RichText::new(format!("applied: set {} in force", self.applied_version))
                    .color(super::top_bar::GREEN),
            );
        }
    }

    fn controller_ui(
        &mut self,
        ui: &mut egui::Ui,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) {
        ui.horizontal(|ui| {
            let label = ui.label("tangent controller");
            let mut c = self.edited.velocity.controller;
            egui::ComboBox::from_id_salt("tangent controller")
                .selected_text(c.label())
                .show_ui(ui, |ui| {
                    for t in TangentController::ALL {
                        ui.selectable_value(&mut c, t, t.label());
                    }
                })
                .response
                .labelled_by(label.id);
            if c != self.edited.velocity.controller {
                let mut p = self.edited;
                p.velocity.controller = c;
                if let Err(e) = self.apply(p, link, log, now_s) {
                    self.file_message = Some(StatusLine::error(&e));
                }
            }
        });
    }

    /// One row per parameter of the table shown in `panel`: label (tooltip: doc, equation,
    /// source, accepted range), slider, entry, unit, and the refusal if the last entry was
    /// refused.
    fn fields_ui(
        &mut self,
        ui: &mut egui::Ui,
        panel: Panel,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) {
        for (i, spec) in PARAMS.iter().enumerate() {
            if spec.panel != panel {
                continue;
            }
            let tip = format!(
                "{}\n{} {}; {}; accepted {} to {} {}",
                spec.doc.trim(),
                spec.path,
                spec.equation,
                spec.source.describe(),
                spec.min,
                spec.max,
                spec.unit
            );
            let label = ui.label(spec.symbol).on_hover_text(tip);
            let current = (spec.get)(&self.edited);
            let mut v = current;
            let slider = ui
                .add(
                    egui::Slider::new(&mut v, spec.slider.0..=spec.slider.1)
                        .clamping(egui::SliderClamping::Never)
                        .show_value(false),
                )
                .labelled_by(label.id);
            // Only the user's own dragging, clicking or keying commits a slider value.
            let touched = slider.dragged() || slider.clicked() || slider.has_focus();
            let mut commit = (slider.changed() && touched && v != current).then_some(v);
            let st = &mut self.fields[i];
            let text = ui
                .add_sized([80.0, 18.0], egui::TextEdit::singleline(&mut st.text))
                .labelled_by(label.id);
            if text.lost_focus() {
                match parse_entry(spec, &st.text) {
                    Ok(x) => commit = Some(x),
                    Err(e) => st.error = Some(e.to_string()),
                }
            }
            ui.label(spec.unit);
            ui.end_row();
            if let Some(x) = commit {
                let mut p = self.edited;
                (spec.set)(&mut p, x);
                if p != self.edited {
                    if let Err(e) = self.apply(p, link, log, now_s) {
                        self.fields[i].error = Some(e.to_string());
                    }
                } else {
                    let edited = self.edited;
                    self.fields[i].reset(spec, &edited);
                }
            }
            if let Some(e) = &self.fields[i].error {
                let e = e.clone();
                ui.label("");
                ui.label(RichText::new(format!("refused: {e}")).color(super::top_bar::RED));
                ui.end_row();
            }
        }
    }

    /// The parameter-set box: presets, a file to load or save.
    pub fn sets_ui(&mut self, ui: &mut egui::Ui, link: &mut Link, log: &mut EventLog, now_s: f64) {
        ui.heading("Parameter sets");
        ui.horizontal(|ui| {
            let preset_label = ui.label("preset");
            let mut chosen: Option<&'static str> = None;
            egui::ComboBox::from_id_salt("preset")
                .selected_text(self.loaded.meta.label.clone())
                .show_ui(ui, |ui| {
                    for (name, _) in PRESETS {
                        if ui.selectable_label(false, *name).clicked() {
                            chosen = Some(name);
                        }
                    }
                })
                .response
                .labelled_by(preset_label.id);
            if let Some(name) = chosen {
                self.file_message = Some(match self.load_preset(name, link, log, now_s) {
                    Ok(()) => StatusLine::ok(format!("loaded preset {name}")),
                    Err(e) => StatusLine::error(&e),
                });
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
                self.file_message = Some(match self.load_file(&path, link, log, now_s) {
                    Ok(()) => StatusLine::ok(format!("loaded {path}")),
                    Err(e) => StatusLine::error(&e),
                });
            }
            let overwrite_id = ui.scope_id().with("overwrite");
            let mut overwrite = ui.data(|d| d.get_temp::<bool>(overwrite_id).unwrap_or(false));
            if ui.button("Save").clicked() {
                let path = self.file_path.clone();
                self.file_message = Some(match self.save_file(&path, overwrite, log, now_s) {
                    Ok(()) => StatusLine::ok(format!("saved {path}")),
                    Err(e) => StatusLine::error(&e),
                });
            }
            ui.checkbox(&mut overwrite, "overwrite");
            ui.data_mut(|d| d.insert_temp(overwrite_id, overwrite));
        });
        if let Some(m) = &self.file_message {
            ui.label(super::top_bar::status_text(m));
        }
    }

    /// What differs on the panel from the loaded set.
    pub fn differences_ui(&self, ui: &mut egui::Ui) {
        ui.label(RichText::new(format!("differs from \"{}\":", self.loaded.meta.label)).strong());
        let diffs = self.differences();
        if diffs.is_empty() {
            ui.label("nothing");
        } else {
            egui::Grid::new("diffs").show(ui, |ui| {
                for (label, base, now) in diffs {
                    ui.label(label);
                    ui.label(format!("{base} -> {now}"));
                    ui.end_row();
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_checked_against_the_accepted_range() {
        let kv = control::param("velocity.k_v").unwrap();
        assert_eq!(parse_entry(kv, " 12.5 "), Ok(12.5));
        // Beyond the slider's 500 but accepted: a slider range is not a limit.
        assert_eq!(parse_entry(kv, "1000"), Ok(1000.0));
        let refused = |t: &str| parse_entry(kv, t).unwrap_err().to_string();
        assert!(refused("ten").contains("not a number"));
        assert!(refused("NaN").contains("NaN"));
        assert!(refused("inf").contains("finite"));
        assert!(refused("-1").contains("outside [0, 10000] 1/s"));
        assert!(refused("1e9").contains("outside"));
    }
}
