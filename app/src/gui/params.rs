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

/// Which page of the panel the rig runs: ControlDesk's working page (the one the operator
/// edits) or its reference page (a second whole set, read-only on the panel, to switch to and
/// back in one step).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Page {
    /// The working page: the set on the panel's fields.
    Working,
    /// The reference page.
    Reference,
}

impl Page {
    /// The page's name as the panel shows it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Working => "working",
            Self::Reference => "reference",
        }
    }
}

/// The most edits undo goes back through (older ones are forgotten).
pub const UNDO_DEPTH: usize = 200;

/// The parameter sets of the window and the instrument panel that edits them.
pub struct ParamsPanel {
    /// The set last loaded from a preset or file (its label names a saved file's set).
    pub loaded: RunConfig,
    /// The working page: the set on the panel's fields (validated; sent as a whole).
    pub edited: ControllerParams,
    /// The reference page: the set loaded at start until copied over or replaced by a
    /// recording's; what "differs" compares against.
    pub reference: ControllerParams,
    /// Where the reference page came from (shown on the panel).
    pub reference_label: String,
    /// The page the rig runs.
    pub page: Page,
    /// The set in force, as its `params` event told.
    pub applied: ControllerParams,
    /// Version of the last set sent.
    pub sent_version: u64,
    /// Version in force, as its `params` event told.
    pub applied_version: u64,
    /// Working pages before each edit, newest last.
    undo: Vec<ControllerParams>,
    /// Working pages undone, newest last.
    redo: Vec<ControllerParams>,
    fields: Vec<FieldState>,
    /// Path field of the parameter-file box.
    pub file_path: String,
    /// Result of the last load/save or refused panel action.
    pub file_message: Option<StatusLine>,
}

/// What a parameter's reset puts back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResetTo {
    /// The reference page's value.
    Reference,
    /// The parameter table's default (`ParamSpec::default`).
    Default,
}

impl ParamsPanel {
    /// The panel on `loaded`, which the loop runs with (version 0); the reference page starts
    /// as the same set.
    pub fn new(loaded: RunConfig) -> Self {
        let params = loaded.params;
        Self {
            reference_label: format!("\"{}\" as loaded", loaded.meta.label),
            loaded,
            edited: params,
            reference: params,
            page: Page::Working,
            applied: params,
            sent_version: 0,
            applied_version: 0,
            undo: Vec::new(),
            redo: Vec::new(),
            fields: PARAMS.iter().map(|f| FieldState::new(f, &params)).collect(),
            file_path: String::from("params.toml"),
            file_message: None,
        }
    }

    /// The set of the page the rig runs.
    pub fn live(&self) -> ControllerParams {
        match self.page {
            Page::Working => self.edited,
            Page::Reference => self.reference,
        }
    }

    /// Edits undo and redo can go through.
    pub fn undo_redo_depth(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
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

    /// An edit of the working page: validates the whole set and sends it, the working page
    /// in force from then on (an edit on the reference page switches back to working); on
    /// error nothing is sent or changed and the reason is returned. The page before goes on the
    /// undo list. The edits (old → new) go to the event log now as the operator's; the set's
    /// `params` event says when it took effect, in the log, in Rerun and in recordings.
    pub fn apply(
        &mut self,
        candidate: ControllerParams,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ParamError> {
        candidate.validate()?;
        if candidate != self.edited {
            self.undo.push(self.edited);
            if self.undo.len() > UNDO_DEPTH {
                self.undo.remove(0);
            }
            self.redo.clear();
        }
        self.put_working(candidate, "edit", log, now_s);
        self.page = Page::Working;
        self.send(link, log, now_s);
        Ok(())
    }

    /// Puts `set` on the working page (its fields follow), logging each change as `what`.
    fn put_working(&mut self, set: ControllerParams, what: &str, log: &mut EventLog, now_s: f64) {
        let before = self.edited;
        self.edited = set;
        for (spec, st) in PARAMS.iter().zip(self.fields.iter_mut()) {
            if (spec.get)(&before).to_bits() != (spec.get)(&set).to_bits() {
                st.reset(spec, &set);
            }
        }
        for c in before.changes(&set) {
            log.info(now_s, format!("{what} {c}"));
        }
    }

    /// Sends the live page's set to the loop as the next version.
    fn send(&mut self, link: &mut Link, log: &mut EventLog, now_s: f64) {
        self.sent_version += 1;
        link.command(
            Command::Apply {
                version: self.sent_version,
                params: self.live(),
            },
            log,
            now_s,
        );
    }

    /// Undoes the last edit of the working page (sent if the working page is in force);
    /// `false` if there is none.
    pub fn undo(&mut self, link: &mut Link, log: &mut EventLog, now_s: f64) -> bool {
        let Some(before) = self.undo.pop() else {
            return false;
        };
        self.redo.push(self.edited);
        self.put_working(before, "undo:", log, now_s);
        if self.page == Page::Working {
            self.send(link, log, now_s);
        }
        true
    }

    /// Redoes the last undone edit; `false` if there is none.
    pub fn redo(&mut self, link: &mut Link, log: &mut EventLog, now_s: f64) -> bool {
        let Some(after) = self.redo.pop() else {
            return false;
        };
        self.undo.push(self.edited);
        self.put_working(after, "redo:", log, now_s);
        if self.page == Page::Working {
            self.send(link, log, now_s);
        }
        true
    }

    /// Puts the other page in force on the rig: its set goes to the loop as the next version,
    /// as an edit's does (every set on either page was validated when it got there).
    pub fn switch_page(&mut self, link: &mut Link, log: &mut EventLog, now_s: f64) {
        self.page = match self.page {
            Page::Working => Page::Reference,
            Page::Reference => Page::Working,
        };
        log.info(now_s, format!("page: {} page in force", self.page.name()));
        self.send(link, log, now_s);
    }

    /// Copies the working page over the reference page (sent if the reference is in force).
    pub fn copy_working_to_reference(&mut self, link: &mut Link, log: &mut EventLog, now_s: f64) {
        self.set_reference(
            self.edited,
            "copied from the working page".into(),
            link,
            log,
            now_s,
        );
    }

    /// Replaces the reference page (sent if the reference is in force).
    pub fn set_reference(
        &mut self,
        set: ControllerParams,
        label: String,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) {
        self.reference = set;
        log.info(now_s, format!("reference page: {label}"));
        self.reference_label = label;
        if self.page == Page::Reference {
            self.send(link, log, now_s);
        }
    }

    /// Copies the reference page onto the working page, as an edit (undoable; the working page
    /// in force).
    pub fn copy_reference_to_working(
        &mut self,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ParamError> {
        self.apply(self.reference, link, log, now_s)
    }

    /// Puts one parameter of the working page back to the reference page's value or the
    /// table's default, as an edit.
    pub fn reset_param(
        &mut self,
        spec: &ParamSpec,
        to: ResetTo,
        link: &mut Link,
        log: &mut EventLog,
        now_s: f64,
    ) -> Result<(), ParamError> {
        let value = match to {
            ResetTo::Reference => (spec.get)(&self.reference),
            ResetTo::Default => spec.default,
        };
        let mut p = self.edited;
        (spec.set)(&mut p, value);
        self.apply(p, link, log, now_s)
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

    /// Values of the working page that differ from the reference page: (what, reference,
    /// working with unit).
    pub fn differences(&self) -> Vec<(String, String, String)> {
        self.reference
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
                control::ParamChange::Mode { path, old, new } => {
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
        self.pages_ui(ui, link, log, now_s);
        let editable = self.page == Page::Working;
        ui.add_enabled_ui(editable, |ui| {
            self.controller_ui(ui, link, log, now_s);
            self.modes_ui(ui, link, log, now_s);
            ui.spacing_mut().slider_width = 90.0;
            egui::Grid::new("fields")
                .num_columns(5)
                .spacing([6.0, 4.0])
                .show(ui, |ui| self.fields_ui(ui, Panel::Main, link, log, now_s));
            egui::CollapsingHeader::new("all parameters")
                .default_open(false)
                .show(ui, |ui| {
                    egui::Grid::new("more fields")
                        .num_columns(5)
                        .spacing([6.0, 4.0])
                        .show(ui, |ui| self.fields_ui(ui, Panel::More, link, log, now_s));
                });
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

    /// The page switch (working / reference, Ctrl+R), undo and redo (Ctrl+Z, Ctrl+Shift+Z) and
    /// the copies between the pages.
    fn pages_ui(&mut self, ui: &mut egui::Ui, link: &mut Link, log: &mut EventLog, now_s: f64) {
        ui.horizontal(|ui| {
            ui.label("page in force");
            for page in [Page::Working, Page::Reference] {
                if ui
                    .selectable_label(self.page == page, page.name())
                    .on_hover_text("switch the rig to the other page (Ctrl+R)")
                    .clicked()
                    && self.page != page
                {
                    self.switch_page(link, log, now_s);
                }
            }
        });
        ui.horizontal(|ui| {
            let (u, r) = self.undo_redo_depth();
            if ui
                .add_enabled(u > 0, egui::Button::new("undo"))
                .on_hover_text("undo the last edit of the working page (Ctrl+Z)")
                .clicked()
            {
                self.undo(link, log, now_s);
            }
            if ui
                .add_enabled(r > 0, egui::Button::new("redo"))
                .on_hover_text("redo (Ctrl+Shift+Z)")
                .clicked()
            {
                self.redo(link, log, now_s);
            }
            if ui
                .button("working -> reference")
                .on_hover_text("copy the working page over the reference page")
                .clicked()
            {
                self.copy_working_to_reference(link, log, now_s);
            }
            if ui
                .button("reference -> working")
                .on_hover_text(
                    "copy the reference page onto the working page (an edit: undo takes it back)",
                )
                .clicked()
                && let Err(e) = self.copy_reference_to_working(link, log, now_s)
            {
                self.file_message = Some(StatusLine::error(&e));
            }
        });
        if self.page == Page::Reference {
            ui.label(
                RichText::new("reference page in force: read-only; switch to working to edit")
                    .color(super::top_bar::AMBER),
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
            // The page in force's law (the box is read-only on the reference page).
            let shown = self.live().velocity.controller;
            let mut c = shown;
            egui::ComboBox::from_id_salt("tangent controller")
                .selected_text(c.label())
                .show_ui(ui, |ui| {
                    for t in TangentController::ALL {
                        ui.selectable_value(&mut c, t, t.label());
                    }
                })
                .response
                .labelled_by(label.id);
            let (working, reference) = (
                self.edited.velocity.controller,
                self.reference.velocity.controller,
            );
            if working != reference {
                let (other, value) = match self.page {
                    Page::Working => ("ref", reference),
                    Page::Reference => ("work", working),
                };
                ui.label(
                    RichText::new(format!("{other} {}", value.label()))
                        .color(super::top_bar::AMBER),
                );
            }
            if c != shown {
                let mut p = self.edited;
                p.velocity.controller = c;
                if let Err(e) = self.apply(p, link, log, now_s) {
                    self.file_message = Some(StatusLine::error(&e));
                }
            }
        });
    }

    /// The thesis's future work, each switchable (docs/beyond.md): adaptive K_θ, adaptive
    /// f_bias, the chatter-adaptive observer. Fixed is the thesis's law.
    fn modes_ui(&mut self, ui: &mut egui::Ui, link: &mut Link, log: &mut EventLog, now_s: f64) {
        use control::adapt::{DobMode, GainMode};
        let shown = self.live();
        let mut p = shown;
        // One row each, so that the panel keeps its width.
        let gain_box = |ui: &mut egui::Ui, label: &str, hover: &str, mode: &mut GainMode| {
            ui.horizontal(|ui| {
                let l = ui.label(label).on_hover_text(hover);
                egui::ComboBox::from_id_salt(label)
                    .selected_text(mode.name())
                    .show_ui(ui, |ui| {
                        for m in GainMode::ALL {
                            ui.selectable_value(mode, m, m.name());
                        }
                    })
                    .response
                    .labelled_by(l.id);
            });
        };
        gain_box(
            ui,
            "K_theta mode",
            "estimation.k_theta_mode: adaptive schedules K_θ from the measured normal force and tangent speed",
            &mut p.estimation.k_theta_mode,
        );
        gain_box(
            ui,
            "f_bias mode",
            "estimation.f_bias_mode: adaptive estimates f_bias from the steady force along the direction of motion",
            &mut p.estimation.f_bias_mode,
        );
        ui.horizontal(|ui| {
            let l = ui
                .label("g_DOB mode")
                .on_hover_text("velocity.g_dob_mode: chatter-adaptive lowers g_DOB while the disturbance estimate chatters");
            egui::ComboBox::from_id_salt("g_DOB mode")
                .selected_text(p.velocity.g_dob_mode.name())
                .show_ui(ui, |ui| {
                    for m in DobMode::ALL {
                        ui.selectable_value(&mut p.velocity.g_dob_mode, m, m.name());
                    }
                })
                .response
                .labelled_by(l.id);
        });
        if p != shown {
            let mut next = self.edited;
            next.estimation.k_theta_mode = p.estimation.k_theta_mode;
            next.estimation.f_bias_mode = p.estimation.f_bias_mode;
            next.velocity.g_dob_mode = p.velocity.g_dob_mode;
            if let Err(e) = self.apply(next, link, log, now_s) {
                self.file_message = Some(StatusLine::error(&e));
            }
        }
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
            let label = ui
                .add(egui::Label::new(spec.symbol).sense(egui::Sense::click()))
                .on_hover_text(tip);
            let reference = (spec.get)(&self.reference);
            let mut reset = None;
            label.context_menu(|ui| {
                let value = |v: f64| format!("{} {}", format_value(v), spec.unit);
                if ui
                    .button(format!("reset to reference ({})", value(reference)))
                    .clicked()
                {
                    reset = Some(ResetTo::Reference);
                }
                if ui
                    .button(format!("reset to default ({})", value(spec.default)))
                    .clicked()
                {
                    reset = Some(ResetTo::Default);
                }
            });
            let working = (spec.get)(&self.edited);
            // The fields show the page in force: the working page, or the reference page
            // (read-only then), the other page's value marked beside when it differs.
            let on_reference = self.page == Page::Reference;
            let current = if on_reference { reference } else { working };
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
            let mut shown_reference = format_value(reference);
            let text = ui
                .add_sized(
                    [80.0, 18.0],
                    egui::TextEdit::singleline(if on_reference {
                        &mut shown_reference
                    } else {
                        &mut st.text
                    }),
                )
                .labelled_by(label.id);
            if text.lost_focus() && !on_reference {
                match parse_entry(spec, &st.text) {
                    Ok(x) => commit = Some(x),
                    Err(e) => st.error = Some(e.to_string()),
                }
            }
            ui.label(spec.unit);
            if working.to_bits() != reference.to_bits() {
                let (other, name, value) = if on_reference {
                    ("work", "working", working)
                } else {
                    ("ref", "reference", reference)
                };
                ui.label(
                    RichText::new(format!("{other} {}", format_value(value)))
                        .color(super::top_bar::AMBER),
                )
                .on_hover_text(format!("the {name} page's value"));
            } else {
                ui.label("");
            }
            ui.end_row();
            if let Some(to) = reset
                && let Err(e) = self.reset_param(spec, to, link, log, now_s)
            {
                self.fields[i].error = Some(e.to_string());
            }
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
        ui.label(
            RichText::new(format!(
                "working page differs from the reference page ({}):",
                self.reference_label
            ))
            .strong(),
        );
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
