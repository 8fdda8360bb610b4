//! The instrument panel's numeric fields: what each edits, its unit and its limits, and the
//! text each field holds while the operator types.

use control::ControllerParams;

/// One numeric parameter on the panel.
pub struct FieldSpec {
    /// Label shown, and the accessibility name tests find it by.
    pub label: &'static str,
    /// Unit shown after the value.
    pub unit: &'static str,
    /// Smallest value the field accepts.
    pub lo: f64,
    /// Largest value the field accepts.
    pub hi: f64,
    /// What the parameter is.
    pub help: &'static str,
    /// Reads it from a set.
    pub get: fn(&ControllerParams) -> f64,
    /// Writes it into a set.
    pub set: fn(&mut ControllerParams, f64),
}

/// The panel's fields, in ControlDesk order: force, velocity, observer, estimation, safety.
pub static FIELDS: &[FieldSpec] = &[
    FieldSpec {
        label: "f_c",
        unit: "N",
        lo: 0.0,
        hi: 50.0,
        help: "normal force command (2.35)",
        get: |p| p.force.f_c_n,
        set: |p, v| p.force.f_c_n = v,
    },
    FieldSpec {
        label: "K_f",
        unit: "1/s",
        lo: 0.0,
        hi: 10.0,
        help: "force integral gain (2.35)",
        get: |p| p.force.k_f,
        set: |p, v| p.force.k_f = v,
    },
    FieldSpec {
        label: "v_c",
        unit: "mm/s",
        lo: -30.0,
        hi: 30.0,
        help: "contour tracking velocity command (2.38)",
        get: |p| p.velocity.v_c_mm_s,
        set: |p, v| p.velocity.v_c_mm_s = v,
    },
    FieldSpec {
        label: "K_v",
        unit: "1/s",
        lo: 0.0,
        hi: 500.0,
        help: "velocity gain (2.41); N s/m for conventional PI",
        get: |p| p.velocity.k_v,
        set: |p, v| p.velocity.k_v = v,
    },
    FieldSpec {
        label: "K_I",
        unit: "1/s²",
        lo: 0.0,
        hi: 2000.0,
        help: "velocity integral gain (3.6)-(3.7)",
        get: |p| p.velocity.k_i,
        set: |p, v| p.velocity.k_i = v,
    },
    FieldSpec {
        label: "g_DOB",
        unit: "rad/s",
        lo: 0.0,
        hi: 500.0,
        help: "observer gain (2.44)",
        get: |p| p.velocity.g_dob_rad_s,
        set: |p, v| p.velocity.g_dob_rad_s = v,
    },
    FieldSpec {
        label: "K_theta",
        unit: "rad/N/tick",
        lo: 0.0,
        hi: 0.05,
        help: "contact estimation learning parameter (2.46)",
        get: |p| p.estimation.k_theta,
        set: |p, v| p.estimation.k_theta = v,
    },
    FieldSpec {
        label: "f_bias",
        unit: "N",
        lo: -5.0,
        hi: 5.0,
        help: "tangent bias force (2.46)",
        get: |p| p.estimation.f_bias_n,
        set: |p, v| p.estimation.f_bias_n = v,
    },
    FieldSpec {
        label: "g_q",
        unit: "Hz",
        lo: 0.5,
        hi: 30.0,
        help: "joint-angle filter cut-off while tracking (3.3)",
        get: |p| p.estimation.g_q_hz,
        set: |p, v| p.estimation.g_q_hz = v,
    },
    FieldSpec {
        label: "velocity limit",
        unit: "mm/s",
        lo: 1.0,
        hi: 200.0,
        help: "tip speed that stops the robot",
        get: |p| p.safety.velocity_limit_mm_s,
        set: |p, v| p.safety.velocity_limit_mm_s = v,
    },
];

/// What one field holds between frames.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FieldState {
    /// The text being typed.
    pub text: String,
    /// Why the last entry was refused, if it was.
    pub error: Option<String>,
}

impl FieldState {
    pub(crate) fn new(spec: &FieldSpec, p: &ControllerParams) -> Self {
        Self {
            text: format_value((spec.get)(p)),
            error: None,
        }
    }

    pub(crate) fn reset(&mut self, spec: &FieldSpec, p: &ControllerParams) {
        self.text = format_value((spec.get)(p));
        self.error = None;
    }
}

/// Shortest text that reads back as the same value.
pub(crate) fn format_value(v: f64) -> String {
    format!("{v}")
}

/// Parses what the operator typed into a field: a finite number within the limits.
pub(crate) fn parse_entry(spec: &FieldSpec, text: &str) -> Result<f64, String> {
    let t = text.trim();
    let v: f64 = t.parse().map_err(|_| format!("{t:?} is not a number"))?;
    if v.is_nan() {
        return Err("NaN is not a value".into());
    }
    if !v.is_finite() {
        return Err(format!("{t} is not finite"));
    }
    if v < spec.lo || v > spec.hi {
        return Err(format!(
            "{v} is outside [{}, {}] {}",
            spec.lo, spec.hi, spec.unit
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_checked() {
        let kv = FIELDS.iter().find(|f| f.label == "K_v").unwrap();
        assert_eq!(parse_entry(kv, " 12.5 "), Ok(12.5));
        assert!(parse_entry(kv, "ten").unwrap_err().contains("not a number"));
        assert!(parse_entry(kv, "NaN").unwrap_err().contains("NaN"));
        assert!(parse_entry(kv, "inf").unwrap_err().contains("finite"));
        assert!(parse_entry(kv, "-1").unwrap_err().contains("outside"));
        let d = ControllerParams::default();
        for f in FIELDS {
            let v = (f.get)(&d);
            assert!(
                v >= f.lo && v <= f.hi,
                "{} default {v} outside its field's limits",
                f.label
            );
            let mut p = d;
            (f.set)(&mut p, f.hi);
            assert_eq!((f.get)(&p), f.hi);
        }
    }
}
