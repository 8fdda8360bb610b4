//! The Faults panel: inject a fault into the live run, as an operator practising would (the
//! same kinds as `--fault`; docs/faults.md).

use super::link::Link;
use super::log::EventLog;
use super::top_bar::{AMBER, RED};
use crate::rt::Command;
use egui::RichText;
use sim::{Fault, FaultKind, Sample};

/// The Faults panel: what the operator has chosen so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultsPanel {
    kind: FaultKind,
    joint: u8,
    /// Duration, ms; 0: the kind's default.
    duration_ms: f64,
}

impl Default for FaultsPanel {
    fn default() -> Self {
        Self {
            kind: FaultKind::ForceSpike,
            joint: 1,
            duration_ms: 0.0,
        }
    }
}

impl FaultsPanel {
    /// The Faults panel: kind, joint, duration, "Inject now", and what acts at the last tick.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        link: &mut Link,
        log: &mut EventLog,
        last: Option<&Sample>,
    ) {
        let form = self;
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
                let now_s = last.map_or(0.0, |s| s.tel.time_s);
                link.command(Command::InjectFault(fault), log, now_s);
            }
        });
        let acting = last.map_or(0, |s| s.faults);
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
            "What the controller's monitor detects and does for each kind: docs/faults.md. \
             Reset drops the faults injected here and re-arms the --fault plan.",
        );
    }
}
