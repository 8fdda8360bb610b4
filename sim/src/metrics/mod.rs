//! The metrics of Section 3.3: one table ([`METRICS`]) and one observer
//! ([`MetricsObserver`]) that every driver feeds the same samples and events.
//!
//! The table gives each metric its key, unit, meaning, the thesis figure it stands for and
//! whether it can be taken over a window of time; it generates the [`Metrics`] struct, its JSON
//! keys (`contourlab run --json`), the window's rows, the docs' table and every lookup by key
//! (calibration targets, sweeps, Rerun) without a serde round trip.
//!
//! Where a run's metrics start and end is decided once, by [`MetricsObserver`]: from the
//! run's [`crate::EventKind::Started`] event, over its tracking ticks, to the tick of its
//! [`crate::EventKind::Stopped`] event (included: the end-of-contour tick is a tracking tick);
//! a [`crate::EventKind::Reset`] ends a run that had not stopped. The metrics come from the
//! controller's own telemetry, as the thesis computed them from its recordings, except the
//! ones marked "truth" (what the real rig could not measure, or where on the contour an event
//! happened). None of them feeds back into the run.

mod accumulate;
mod observer;

pub use accumulate::{
    CHATTER_CUTOFF_HZ, MetricsAccumulator, MetricsRig, OVERSHOOT_PERCENTILE, TickTerms, WindowSums,
};
pub use observer::{MetricsObserver, Observed};

use control::StopKind;
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize, Serializer};

/// A metric's value, read by key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MetricValue<'a> {
    /// A number.
    Number(f64),
    /// A yes/no (reads as 1/0 where a number is wanted).
    Flag(bool),
    /// A text (a stop's message, a stop's kind).
    Text(&'a str),
    /// An optional value that is absent.
    Absent,
}

impl MetricValue<'_> {
    /// The number, for numeric uses (yes/no as 1/0; `None` for text or absent values).
    pub fn number(&self) -> Option<f64> {
        match self {
            Self::Number(x) => Some(*x),
            Self::Flag(b) => Some(f64::from(u8::from(*b))),
            Self::Text(_) | Self::Absent => None,
        }
    }
}

impl std::fmt::Display for MetricValue<'_> {
    /// Numbers with 3 decimals, absent values as `-`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Number(x) => write!(f, "{x:.3}"),
            Self::Flag(b) => write!(f, "{}", if *b { "yes" } else { "no" }),
            Self::Text(t) => write!(f, "{t}"),
            Self::Absent => write!(f, "-"),
        }
    }
}

/// The type of a metric's value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MetricType {
    /// Always a number.
    Number,
    /// A number, or absent.
    OptionalNumber,
    /// A yes/no.
    Flag,
    /// A text, or absent.
    Text,
}

/// A field type of [`Metrics`], as a [`MetricValue`].
trait AsMetricValue {
    const TYPE: MetricType;
    fn as_value(&self) -> MetricValue<'_>;
}

impl AsMetricValue for f64 {
    const TYPE: MetricType = MetricType::Number;
    fn as_value(&self) -> MetricValue<'_> {
        MetricValue::Number(*self)
    }
}

impl AsMetricValue for Option<f64> {
    const TYPE: MetricType = MetricType::OptionalNumber;
    fn as_value(&self) -> MetricValue<'_> {
        self.map_or(MetricValue::Absent, MetricValue::Number)
    }
}

impl AsMetricValue for bool {
    const TYPE: MetricType = MetricType::Flag;
    fn as_value(&self) -> MetricValue<'_> {
        MetricValue::Flag(*self)
    }
}

impl AsMetricValue for Option<String> {
    const TYPE: MetricType = MetricType::Text;
    fn as_value(&self) -> MetricValue<'_> {
        self.as_deref()
            .map_or(MetricValue::Absent, MetricValue::Text)
    }
}

impl AsMetricValue for Option<StopKind> {
    const TYPE: MetricType = MetricType::Text;
    fn as_value(&self) -> MetricValue<'_> {
        self.map_or(MetricValue::Absent, |k| MetricValue::Text(k.name()))
    }
}

/// One metric of the table.
#[derive(Clone, Copy, Debug)]
pub struct MetricSpec {
    /// Key: the JSON key of `run --json`'s `metrics`, the name targets and sweeps use.
    pub key: &'static str,
    /// Unit of the value ("" for none).
    pub unit: &'static str,
    /// Short label: the window's row.
    pub label: &'static str,
    /// What it measures (the field's doc comment).
    pub meaning: &'static str,
    /// The thesis figure or section it stands for ("" if beyond the thesis).
    pub figure: &'static str,
    /// Whether it can be taken over a window of time (the window's "last N s" column): a sum
    /// or extreme over the window's own tracking ticks, with no state from before the window.
    pub windowed: bool,
    /// The type of its value.
    pub kind: MetricType,
    /// Reads it.
    pub get: fn(&Metrics) -> MetricValue<'_>,
}

/// Generates [`Metrics`] (its fields with their docs) and [`METRICS`] from one table.
macro_rules! metric_table {
    ($(
        $(#[doc = $doc:literal])+
        $field:ident: $ty:ty [$unit:literal] $label:literal, figure $figure:literal,
            window $windowed:literal;
    )*) => {
        /// Metrics of one run. Generated from [`METRICS`]: the fields are its keys, in its
        /// order.
        #[derive(Clone, Debug, Default, PartialEq, Deserialize)]
        pub struct Metrics {
            $(
                $(#[doc = $doc])+
                #[serde(default)]
                pub $field: $ty,
            )*
        }

        /// Every metric, in the order of `run --json`'s keys.
        pub static METRICS: &[MetricSpec] = &[
            $(
                MetricSpec {
                    key: stringify!($field),
                    unit: $unit,
                    label: $label,
                    meaning: concat!($($doc),+),
                    figure: $figure,
                    windowed: $windowed,
                    kind: <$ty as AsMetricValue>::TYPE,
                    get: |m| m.$field.as_value(),
                },
            )*
        ];
    };
}

metric_table! {
    /// Mean of the measured tangent velocity `t·ẋ` over the tracking phase.
    mean_tangent_velocity_mm_s: f64 ["mm/s"] "mean t·v",
        figure "Section 3.3.4: 2.966 (P+DOB), 2.684 (dynamics PI)", window true;
    /// RMS of the norm of the velocity error `e_v` (2.37) over the tracking phase (the
    /// thesis's figure, ramp included).
    rms_velocity_error_mm_s: f64 ["mm/s"] "RMS e_v",
        figure "Section 3.3.4: 1.211 (P+DOB), 2.081 (dynamics PI)", window true;
    /// RMS of the tangent velocity error `t·ẋ - v_c` once the ramp has reached v_c (the same
    /// without the ramp and without the normal component).
    rms_tangent_velocity_error_mm_s: f64 ["mm/s"] "RMS t·v - v_c",
        figure "Fig. 3.6, 3.15", window true;
    /// Mean of the measured normal force `n·F_m`.
    mean_normal_force_n: f64 ["N"] "mean n·F",
        figure "Section 3.3.4: 9.788 (P+DOB), 9.486 (dynamics PI)", window true;
    /// RMS of `f_ref - n·F_m`.
    rms_force_error_n: f64 ["N"] "RMS force error",
        figure "Section 3.3.4: 3.336 (P+DOB), 3.028 (dynamics PI)", window true;
    /// Mean of `|t·F_m|`.
    mean_abs_tangent_force_n: f64 ["N"] "mean |t·F|",
        figure "Fig. 3.8, Section 3.3.3", window true;
    /// Largest `|t·F̂_dis|` (2.44).
    max_abs_tangent_disturbance_n: f64 ["N"] "max |t·F_dis|",
        figure "Fig. 3.20, Section 3.3.5", window true;
    /// Velocity overshoot: the 99th percentile of the excess of the tangent velocity over v_c
    /// once the ramp has reached v_c. A percentile rather than the maximum because single
    /// stick-slip spikes make the maximum a matter of luck.
    velocity_overshoot_mm_s: f64 ["mm/s"] "overshoot p99",
        figure "Section 3.3.2", window true;
    /// RMS of the joint torques' residual above a 50 Hz first-order low-pass, norm over both
    /// joints.
    torque_chatter_nm: f64 ["N m"] "torque chatter",
        figure "Section 3.3.1, Fig. 3.3", window false;
    /// RMS of the measured tangent velocity's residual above the same 50 Hz first-order
    /// low-pass: the "higher frequency oscillations of the tooltip velocity" of Section 3.3.1.
    velocity_chatter_mm_s: f64 ["mm/s"] "velocity chatter",
        figure "Section 3.3.1", window false;
    /// Longest stretch with tangent velocity below 10% of v_c after the tool first reached
    /// half of v_c.
    jam_time_s: f64 ["s"] "jam",
        figure "Section 3.3.5", window false;
    /// Time with the measured force below the contact-lost level (what the controller sees).
    contact_loss_time_s: f64 ["s"] "contact loss",
        figure "Section 3.3.2, 3.3.3", window true;
    /// Time with the tool truly apart from the workpiece (truth).
    separation_time_s: f64 ["s"] "separation (truth)",
        figure "Section 3.3.3", window true;
    /// Time the contact-loss reaction (`[recovery]`) spent searching for the surface.
    search_time_s: f64 ["s"] "search",
        figure "", window true;
    /// Time from the start of tracking until the tangent velocity first reached half of v_c
    /// (absent if it never did).
    motion_start_s: Option<f64> ["s"] "motion start",
        figure "Section 3.3.4 (conventional PI stalls)", window false;
    /// Longest stretch with the tangent velocity below 10% of v_c while the tool is within
    /// 15 mm before to 5 mm after the contour's last junction in the direction of travel (the
    /// thesis's "corner towards the end of the contour"; position from the truth).
    last_junction_stall_s: f64 ["s"] "stall at last junction",
        figure "Section 3.3.5", window false;
    /// Lowest measured tangent force `t·F_m` within 1 s before and after the tool first
    /// reaches the contour's last junction (absent if it never did; position from the truth).
    last_junction_min_tangent_force_n: Option<f64> ["N"] "min t·F at last junction",
        figure "Section 3.3.3", window false;
    /// θ_n when the estimator's motion gate (the hold-off of (2.46)) last closed while
    /// tracking: with the gate read at every tick, where the estimate froze as the tool
    /// stalled (absent if it never closed).
    gate_close_theta_n_deg: Option<f64> ["deg"] "θ_n at gate close",
        figure "Section 3.2, 3.3.5", window false;
    /// Wedge-lock margin at the contour's last junction when it is concave: the smallest, over
    /// the ticks from 15 mm before to 5 mm after it, of θ_n minus the angle under which f_n
    /// and the f_t limit can no longer push the tool along the next face against its static
    /// friction (`θ_B - atan(f_t limit / f_n) + atan(μ_s)` travelling toward larger arc length,
    /// θ_B the next face's normal; mirrored the other way). Negative: wedged (absent for a
    /// convex or no last junction; the face and μ_s from the truth).
    last_junction_wedge_margin_deg: Option<f64> ["deg"] "wedge-lock margin",
        figure "Section 3.3.5", window false;
    /// Length of the measured tip path: the encoder tip position low-passed at 5 Hz and
    /// sampled every 50 ms, so that encoder noise does not add up.
    distance_mm: f64 ["mm"] "distance",
        figure "", window false;
    /// RMS distance from the true contour of the shape the controller measured: the tool
    /// centre from the encoders moved by the tool radius along the estimated normal θ_n, a
    /// point every 0.25 mm while the measured force says contact (absent without contact;
    /// distance from the truth).
    shape_error_rms_mm: Option<f64> ["mm"] "shape error RMS",
        figure "", window false;
    /// Largest distance of the measured shape's points from the true contour (absent without
    /// contact; distance from the truth).
    shape_error_max_mm: Option<f64> ["mm"] "shape error max",
        figure "", window false;
    /// Whether the tool reached the end of the contour.
    end_reached: bool [""] "end reached",
        figure "", window false;
    /// The message of the fault that stopped the run, if one did (a safety stop).
    safety_stop: Option<String> [""] "safety stop",
        figure "Section 3.3.4", window false;
    /// The message of why the run stopped, whatever the reason; absent if it ran for its
    /// whole duration.
    stop: Option<String> [""] "stop",
        figure "", window false;
    /// The machine-readable kind of the stop (`velocity_limit`, `end_of_contour`, ...; see
    /// `control::StopKind`); absent if it ran for its whole duration.
    stop_kind: Option<StopKind> [""] "stop kind",
        figure "", window false;
    /// When tracking began, s of simulated time since the run's start (absent if it never
    /// did).
    tracking_start_s: Option<f64> ["s"] "tracking start",
        figure "", window false;
}

/// The table entry of `key`, if it is a metric.
pub fn metric_spec(key: &str) -> Option<&'static MetricSpec> {
    METRICS.iter().find(|m| m.key == key)
}

/// Every metric key, in table order.
pub fn metric_keys() -> impl Iterator<Item = &'static str> {
    METRICS.iter().map(|m| m.key)
}

/// The keys of the metrics that have a number (yes/no as 1/0): what a sweep can plot and
/// average.
pub fn numeric_metric_keys() -> impl Iterator<Item = &'static str> {
    METRICS
        .iter()
        .filter(|m| m.kind != MetricType::Text)
        .map(|m| m.key)
}

impl Metrics {
    /// The metric `key` (`None` if there is no such metric).
    pub fn get(&self, key: &str) -> Option<MetricValue<'_>> {
        metric_spec(key).map(|m| (m.get)(self))
    }

    /// The metric `key` as a number (yes/no as 1/0; `None` if absent, not numeric or unknown).
    pub fn number(&self, key: &str) -> Option<f64> {
        self.get(key)?.number()
    }

    /// Every metric with its value, in table order.
    pub fn values(&self) -> impl Iterator<Item = (&'static MetricSpec, MetricValue<'_>)> {
        METRICS.iter().map(move |m| (m, (m.get)(self)))
    }
}

impl Serialize for Metrics {
    /// One JSON object, keys in table order; absent values as `null`.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(METRICS.len()))?;
        for (spec, v) in self.values() {
            match v {
                MetricValue::Number(x) => map.serialize_entry(spec.key, &x)?,
                MetricValue::Flag(b) => map.serialize_entry(spec.key, &b)?,
                MetricValue::Text(t) => map.serialize_entry(spec.key, t)?,
                MetricValue::Absent => map.serialize_entry(spec.key, &())?,
            }
        }
        map.end()
    }
}

/// The metrics table as Markdown (`docs/metrics.md` is this, tested).
pub fn metrics_table_markdown() -> String {
    let mut t =
        String::from("| key | unit | meaning | thesis | over a window |\n|---|---|---|---|---|\n");
    for m in METRICS {
        t.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            m.key,
            m.unit,
            m.meaning.trim(),
            m.figure,
            if m.windowed { "yes" } else { "no" }
        ));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value of [`Metrics`] with every field set to a value of its own.
    fn probe() -> Metrics {
        let mut m = Metrics {
            end_reached: true,
            safety_stop: Some("velocity limit: tip speed 50.0 mm/s exceeded 45.0 mm/s".into()),
            stop: Some("stop".into()),
            stop_kind: Some(StopKind::VelocityLimit),
            motion_start_s: Some(1.5),
            last_junction_min_tangent_force_n: Some(-2.25),
            tracking_start_s: Some(3.5),
            ..Metrics::default()
        };
        m.mean_tangent_velocity_mm_s = 2.966;
        m.distance_mm = 123.25;
        m
    }

    #[test]
    fn keys_are_unique_and_the_json_round_trips() {
        for (i, a) in METRICS.iter().enumerate() {
            assert!(METRICS[i + 1..].iter().all(|b| b.key != a.key), "{}", a.key);
            assert!(!a.meaning.is_empty() && !a.label.is_empty(), "{}", a.key);
        }
        let m = probe();
        let text = serde_json::to_string(&m).expect("metrics serialise");
        let mut at = 0;
        for key in metric_keys() {
            let quoted = format!("\"{key}\":");
            let found = text[at..].find(&quoted).map(|i| i + at);
            assert!(
                found.is_some(),
                "{key} missing or out of table order in {text}"
            );
            at = found.unwrap_or(at);
        }
        let back: Metrics = serde_json::from_str(&text).expect("and read back");
        assert_eq!(back, m);
        let absent: Metrics = serde_json::from_str("{}").expect("an old report without keys");
        assert_eq!(absent, Metrics::default());
        assert_eq!(
            m.get("stop_kind"),
            Some(MetricValue::Text("velocity_limit"))
        );
        assert_eq!(m.number("end_reached"), Some(1.0));
        assert_eq!(m.number("motion_start_s"), Some(1.5));
        assert_eq!(m.get("tracking_start_s"), Some(MetricValue::Number(3.5)));
        assert_eq!(
            Metrics::default().get("motion_start_s"),
            Some(MetricValue::Absent)
        );
        assert_eq!(m.get("no_such_metric"), None);
        assert!(!numeric_metric_keys().any(|k| k == "stop_kind" || k == "stop"));
    }

    #[test]
    fn stop_kinds_serialise_as_their_names() {
        for k in StopKind::ALL {
            let m = Metrics {
                stop_kind: Some(k),
                ..Metrics::default()
            };
            let text = serde_json::to_string(&m).expect("serialises");
            assert!(
                text.contains(&format!("\"stop_kind\":\"{}\"", k.name())),
                "{text}"
            );
            let back: Metrics = serde_json::from_str(&text).expect("reads back");
            assert_eq!(back.stop_kind, Some(k));
        }
    }
}
