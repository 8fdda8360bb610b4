//! The Faults panel: inject a fault into the live run, as an operator practising would (the
//! same kinds as `--fault`; README, "Faults").

use super::Workbench;
use super::top_bar::{AMBER, RED};
use crate::rt::Command;
use egui::RichText;
use sim::{Fault, FaultKind};

/// What the operator has chosen so far (kept in egui's memory, per window).
#[derive(Clone, Copy, Debug, PartialEq)]
struct FaultForm {
    kind: FaultKind,
    joint: u8,
    /// Duration, ms; 0: the kind's default.
    duration_ms: f64,
}

impl Default for FaultForm {
    fn default() -> Self {
        Self {
            kind: FaultKind::ForceSpike,
            joint: 1,
            duration_ms: 0.0,
        }
    }
}

impl Workbench {
    /// The Faults panel: kind, joint, duration, "Inject now", and what acts at the last tick.
    pub(super) fn faults_ui(&mut self, ui: &mut egui::Ui) {
        let id = egui::Id::unique("contourlab fault form");
        let mut form: FaultForm = ui.data(|d| d.get_temp(id)).unwrap_or_default();
        ui.horizontal(|ui| {
            egui::ComboBox::new("fault kind", "kind")
                .selected_text(form.kind.name())
                .show_ui(ui, |ui| {
                    for k in FaultKind::ALL {
                        ui.selectable_value(&mut form.kind, k, k.name());
                    }
                });
            if form.kind.has_joint() {
                ui.label("joint");
                ui.selectable_value(&mut form.joint, 1, "1");
                ui.selectable_value(&mut form.joint, 2, "2");
            }
        });
        ui.horizontal(|ui| {
            ui.label("duration");
            ui.add(
                egui::DragValue::new(&mut form.duration_ms)
                    .range(0.0..=600_000.0)
                    .suffix(" ms"),
            )
            .on_hover_text("0: the kind's default (one reading for force-spike, 50 ms for loop-stall, the rest of the run for the others)");
            let inject = ui
                .button(RichText::new("Inject now").color(RED))
                .on_hover_text("the fault starts at the run's next tick (before Start: at the start)");
            if inject.clicked() {
                let mut fault = Fault::new(form.kind, 0.0);
                fault.joint = form.joint;
                if form.duration_ms > 0.0 {
                    fault.duration_s = form.duration_ms * 1e-3;
                }
                self.command(Command::InjectFault(fault));
            }
        });
        ui.data_mut(|d| d.insert_temp(id, form));
        let acting = self.last.map_or(0, |s| s.faults);
        let names: Vec<&str> = FaultKind::ALL
            .into_iter()
            .filter(|k| acting & k.bit() != 0)
            .map(FaultKind::name)
            .collect();
        if names.is_empty() {
            ui.label("no injected fault acting");
        } else {
            ui.label(RichText::new(format!("acting: {}", names.join(", "))).color(AMBER));
        }
        ui.label(
            "What the controller's monitor detects and does for each kind: README, \"Faults\". \
             Reset drops the faults injected here and re-arms the --fault plan.",
        );
    }
}
