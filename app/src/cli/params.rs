//! `contourlab params`: the parameter table, as docs/parameters.md shows it.

use super::out;
use anyhow::Result;
use control::{PARAMS, Panel};

/// The table in Markdown: every parameter once, with its file path, symbol, unit, accepted
/// range, default and where it comes from. docs/parameters.md's table is this output.
pub(crate) fn markdown() -> String {
    let mut s = String::from(
        "| file key | panel | unit | accepted | default | source | eq. | meaning |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for p in PARAMS {
        let panel = match p.panel {
            Panel::Main => format!("**{}**", p.symbol),
            Panel::More => p.symbol.to_string(),
        };
        let note = if p.range_note.is_empty() {
            String::new()
        } else {
            format!(" ({})", p.range_note)
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} to {}{} | {} | {} | {} | {} |\n",
            p.path,
            panel,
            p.unit,
            p.min,
            p.max,
            note,
            p.default,
            p.source.describe(),
            p.equation,
            p.doc.trim()
        ));
    }
    s
}

pub(crate) fn params_cmd() -> Result<()> {
    out!("{}", markdown().trim_end())?;
    out!(
        "\n`velocity.controller`: `p_dob` (default), `dynamics_pi` or `conventional_pi`. `estimation.holdoff_every_tick`: `false` (default: (2.46) holds off once, after the switch to tracking) or `true` (at every tick while the tool is slower than the hold-off speed). `recovery.enabled`: `true` (default: the contact-loss reaction, beyond the thesis) or `false` (the thesis's law unchanged). `estimation.k_theta_mode`, `estimation.f_bias_mode`: `fixed` (default: the thesis's gains) or `adaptive`; `velocity.g_dob_mode`: `fixed` (default) or `chatter-adaptive` (the thesis's future work, [beyond](beyond.md)). Bold: on the panel's main block."
    )?;
    Ok(())
}
