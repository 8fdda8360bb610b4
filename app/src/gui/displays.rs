//! The displays (the run's values as numbers) and the loop's health.

use crate::rt::LoopStats;
use egui::RichText;
use sim::Sample;

/// The latest sample's values and the loop's statistics.
pub fn displays_ui(ui: &mut egui::Ui, last: Option<&Sample>, st: &LoopStats) {
    let Some(s) = last else {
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
                format!("{:7.2}°", s.truth.normal_rad().to_degrees()),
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
                if t.recovering {
                    "lost: searching".into()
                } else if t.in_contact {
                    "yes".into()
                } else {
                    "no".into()
                },
                "θ_n update",
                if t.estimator_updating {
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
                if s.tel
                    .stop
                    .is_some_and(|r| r.kind() == control::StopKind::EndOfContour)
                {
                    "yes".into()
                } else {
                    "no".into()
                },
            );
        });
    ui.heading("Loop health");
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
                "memory",
                if st.memory_locked {
                    "locked".into()
                } else {
                    "not locked".into()
                },
                "cpu / dma latency",
                format!(
                    "{} / {}",
                    st.cpu.map_or("any".into(), |c| c.to_string()),
                    st.cpu_dma_latency_us
                        .map_or("default".into(), |l| format!("{l} µs"))
                ),
            );
            row(
                ui,
                "telemetry drops",
                st.telemetry_drops.to_string(),
                "tick allocations",
                st.tick_allocations
                    .map_or_else(|| "not counted".into(), |n| n.to_string()),
            );
        });
}

/// One row of a four-column display grid: name, value, name, value.
fn row(ui: &mut egui::Ui, a: &str, b: String, c: &str, d: String) {
    ui.label(a);
    ui.label(RichText::new(b).monospace());
    ui.label(c);
    ui.label(RichText::new(d).monospace());
    ui.end_row();
}
