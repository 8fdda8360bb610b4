//! CSV recordings: every 1 ms sample of every signal, one header row naming signal and unit.

use control::Telemetry;
use sim::PlantTruth;
use std::io::Write;

/// Ground-truth columns appended after the controller's signals.
pub const TRUTH_SIGNALS: [(&str, &str); 9] = [
    ("true_tip_x_m", "m"),
    ("true_tip_y_m", "m"),
    ("true_contact_force_x_n", "N"),
    ("true_contact_force_y_n", "N"),
    ("true_normal_rad", "rad"),
    ("true_arc_length_m", "m"),
    ("true_contacts", "1"),
    ("true_qd1_rad_s", "rad/s"),
    ("true_qd2_rad_s", "rad/s"),
];

/// Header row: `name [unit]` per column.
pub fn header() -> String {
    Telemetry::SIGNALS
        .iter()
        .chain(TRUTH_SIGNALS.iter())
        .map(|(n, u)| format!("{n} [{u}]"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Writes one sample as a CSV row (shortest round-trip decimal for every value).
pub fn write_row(out: &mut impl Write, t: &Telemetry, truth: &PlantTruth) -> std::io::Result<()> {
    let truth_vals = [
        truth.tip_m.x,
        truth.tip_m.y,
        truth.contact_force_n.x,
        truth.contact_force_n.y,
        truth.normal_rad,
        truth.s_m,
        f64::from(truth.contacts),
        truth.qd_rad_s[0],
        truth.qd_rad_s[1],
    ];
    let mut first = true;
    for v in t.values().iter().chain(truth_vals.iter()) {
        if !first {
            out.write_all(b",")?;
        }
        first = false;
        write!(out, "{v}")?;
    }
    out.write_all(b"\n")
}
