//! Controller parameters: one table, from which the per-section structs, their defaults, the
//! validation and the workbench's instrument panel are all generated.
//!
//! The structs are what parameter files (TOML, `assets/presets/`) contain, in the units an
//! operator reads on the ControlDesk panel (N, mm/s, Hz, degrees). [`ControllerParams::to_si`]
//! converts a validated set to SI once, when it is applied. `Default` gives Table 3.2's P+DOB
//! row; every value the thesis leaves open is marked [`Source::ThesisSilent`].

mod si;
mod spec;

pub use si::{RecoveryGains, SiParams};
pub use spec::{Panel, ParamSpec, Source};

use serde::{Deserialize, Serialize};
use spec::param_table;

/// The law that drives the tangent direction (Section 3.3.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentController {
    /// Proportional velocity control with the operational-space observer, (2.36), (2.41), (2.44).
    #[default]
    PDob,
    /// Dynamics-based PI, (3.6): integral velocity feedback inside `Λ ẍ_des`, no observer.
    DynamicsPi,
    /// Conventional PI on both task-space axes, (3.7)-(3.8): no dynamics, no observer.
    ConventionalPi,
}

impl TangentController {
    /// Every law, in the order of Table 3.2.
    pub const ALL: [Self; 3] = [Self::PDob, Self::DynamicsPi, Self::ConventionalPi];

    /// Machine-readable name, as parameter files write it (`p_dob`).
    pub fn name(self) -> &'static str {
        match self {
            Self::PDob => "p_dob",
            Self::DynamicsPi => "dynamics_pi",
            Self::ConventionalPi => "conventional_pi",
        }
    }

    /// Short label used in tables and files.
    pub fn label(self) -> &'static str {
        match self {
            Self::PDob => "P+DOB",
            Self::DynamicsPi => "dynamics-based PI",
            Self::ConventionalPi => "conventional PI",
        }
    }
}

param_table! {
    /// Normal-direction force control (2.35) and force sensing.
    ForceParams force {
        /// Normal force command f_c (= f_ref).
        f_c_n: "f_c" ["N"] in 0.0..=100.0, slider 0.0..=50.0,
            default 10.0 (Source::Thesis("Table 3.2")), "(2.35)", Main;
        /// Force integral gain K_f.
        k_f: "K_f" ["1/s"] in 0.0..=100.0, slider 0.0..=10.0,
            default 0.9 (Source::Thesis("Table 3.2")), "(2.35)", Main;
        /// Cut-off of the low-pass filter on the force readings.
        force_filter_hz: "force filter" ["Hz"] in 0.1..=159.0 ("gT <= 1 at 1 kHz"),
            slider 1.0..=100.0,
            default 20.0 (Source::ThesisSilent), "(3.5)", More;
        /// Force magnitude that counts as first contact during the approach.
        contact_threshold_n: "contact threshold" ["N"] in 0.1..=50.0, slider 0.5..=10.0,
            default 2.0 (Source::ThesisSilent), "(2.47)", More;
        /// Force magnitude below which the tool counts as off the workpiece while tracking;
        /// at most the contact threshold.
        contact_lost_n: "contact lost" ["N"] in 0.0..=50.0, slider 0.0..=5.0,
            default 1.0 (Source::ThesisSilent), "Section 3.3.3", More;
        /// Clamp of the integral part of f_n (anti-windup).
        integral_limit_n: "f_n integral limit" ["N"] in 0.0..=200.0, slider 0.0..=100.0,
            default 50.0 (Source::ThesisSilent), "(2.35)", More;
    }

    /// Tangent-direction velocity control (2.36)-(2.44), (3.6)-(3.8).
    VelocityParams velocity {
        extra {
            /// Which tangent law runs. Table 3.2 compares all three.
            controller: TangentController = TangentController::PDob;
            /// g_DOB: the set's (`fixed`, the thesis) or lowered while the disturbance
            /// estimate chatters and raised back toward the set's value when quiet
            /// (`chatter-adaptive`, the thesis's future work; docs/beyond.md).
            g_dob_mode: crate::adapt::DobMode = crate::adapt::DobMode::Fixed;
        }
        /// Contour tracking velocity command v_c (its sign picks the direction of travel).
        v_c_mm_s: "v_c" ["mm/s"] in -100.0..=100.0, slider -30.0..=30.0,
            default 3.0 (Source::Thesis("Table 3.2")), "(2.38)", Main;
        /// Rate of the velocity-command ramp.
        ramp_mm_s2: "v_c ramp" ["mm/s²"] in 0.01..=1000.0, slider 0.1..=10.0,
            default 1.0 (Source::Thesis("footnote 1")), "(2.38)", More;
        /// Velocity gain K_v: 1/s for P+DOB and dynamics PI (10 and 100), N s/m for
        /// conventional PI (100).
        k_v: "K_v" ["1/s"] in 0.0..=10000.0, slider 0.0..=500.0,
            default 10.0 (Source::Thesis("Table 3.2")), "(2.41)", Main;
        /// Velocity integral gain K_I: 1/s² (dynamics PI) or N/m (conventional PI).
        k_i: "K_I" ["1/s²"] in 0.0..=100000.0, slider 0.0..=2000.0,
            default 200.0 (Source::Thesis("Table 3.2")), "(3.6)-(3.7)", Main;
        /// Observer gain g_CT-DOB.
        g_dob_rad_s: "g_DOB" ["rad/s"] in 0.0..=1000.0 ("gT <= 1 at 1 kHz"),
            slider 0.0..=500.0,
            default 200.0 (Source::Thesis("Table 3.2")), "(2.44)", Main;
        /// Saturation of the tangent force command.
        f_t_limit_n: "f_t limit" ["N"] in 0.0..=200.0, slider 0.0..=100.0,
            default 50.0 (Source::Thesis("Section 3.2")), "(2.36)", More;
        /// Chatter-adaptive observer: the lowest g_DOB it goes to.
        g_dob_min_rad_s: "g_DOB floor" ["rad/s"] in 0.0..=1000.0 ("gT <= 1 at 1 kHz"),
            slider 0.0..=500.0,
            default 100.0 (Source::ThesisSilent), "(2.44)", More;
        /// Chatter-adaptive observer: the highest g_DOB it raises the gain to when quiet (at
        /// least the set's g_DOB, where it starts).
        g_dob_max_rad_s: "g_DOB ceiling" ["rad/s"] in 0.0..=1000.0 ("gT <= 1 at 1 kHz"),
            slider 0.0..=500.0,
            default 400.0 (Source::ThesisSilent), "(2.44)", More;
        /// Chatter-adaptive observer: cut-off of the high-pass on t·F̂_dis whose output
        /// counts as chatter.
        chatter_cutoff_hz: "chatter band" ["Hz"] in 0.1..=159.0 ("gT <= 1 at 1 kHz"),
            slider 1.0..=100.0,
            default 10.0 (Source::ThesisSilent), "(2.44)", More;
        /// Chatter-adaptive observer: RMS of the high-passed t·F̂_dis over which g_DOB falls
        /// (it rises back under half of it).
        chatter_threshold_n: "chatter threshold" ["N"] in 0.001..=100.0, slider 0.05..=5.0,
            default 0.5 (Source::ThesisSilent), "(2.44)", More;
        /// Chatter-adaptive observer: the window of the chatter's mean square.
        chatter_window_ms: "chatter window" ["ms"] in 1.0..=10000.0, slider 10.0..=2000.0,
            default 500.0 (Source::ThesisSilent), "(2.44)", More;
        /// Chatter-adaptive observer: relative rate at which g_DOB rises back when quiet.
        g_dob_recover_per_s: "g_DOB recovery" ["1/s"] in 0.001..=100.0, slider 0.01..=5.0,
            default 0.5 (Source::ThesisSilent), "(2.44)", More;
    }

    /// Joint-velocity and contact-normal estimation, (3.3)-(3.4), (2.46)-(2.47).
    EstimationParams estimation {
        extra {
            /// Whether the hold-off of (2.46) applies at every tick (the estimate updates only
            /// while the tool moves in the commanded direction faster than the hold-off speed)
            /// rather than only after the switch to tracking. Thesis-silent reading of "until a
            /// certain velocity is reached in the correct direction" (Section 3.2); default
            /// false: once, after the switch.
            holdoff_every_tick: bool = false;
            /// K_θ: the set's (`fixed`, the thesis) or scheduled from the measured normal force
            /// and tangent speed (`adaptive`, the thesis's future work; docs/beyond.md).
            k_theta_mode: crate::adapt::GainMode = crate::adapt::GainMode::Fixed;
            /// f_bias: the set's (`fixed`, the thesis) or estimated online from the steady
            /// tangent force along the direction of motion (`adaptive`; docs/beyond.md).
            f_bias_mode: crate::adapt::GainMode = crate::adapt::GainMode::Fixed;
        }
        /// Cut-off g_q of the joint-angle filter while tracking.
        g_q_hz: "g_q" ["Hz"] in 0.1..=159.0 ("gT <= 1 at 1 kHz"), slider 0.5..=30.0,
            default 3.0 (Source::Thesis("Section 3.2")), "(3.3)-(3.4)", Main;
        /// Cut-off g_q for free motion (move to start, approach).
        g_q_motion_hz: "g_q motion" ["Hz"] in 0.1..=159.0 ("gT <= 1 at 1 kHz"),
            slider 0.5..=30.0,
            default 6.0 (Source::Thesis("Section 3.2")), "(3.3)-(3.4)", More;
        /// Learning parameter K_θ, rad per newton per control period.
        k_theta: "K_theta" ["rad/N/tick"] in 0.0..=0.1, slider 0.0..=0.05,
            default 0.005 (Source::Thesis("Section 3.3")), "(2.46)", Main;
        /// Tangent bias force f_bias.
        f_bias_n: "f_bias" ["N"] in -50.0..=50.0, slider -5.0..=5.0,
            default 0.0 (Source::Thesis("Section 2.3.2")), "(2.46)", Main;
        /// Tangent speed in the commanded direction that ends the estimator's hold-off after
        /// the switch to tracking ("a certain velocity").
        holdoff_speed_mm_s: "hold-off speed" ["mm/s"] in 0.0..=100.0, slider 0.0..=5.0,
            default 0.5 (Source::ThesisSilent), "Section 3.2", More;
        /// With the hold-off at every tick: the speed under which an open gate closes again
        /// (hysteresis below the hold-off speed; equal to it, none). Beyond the thesis.
        holdoff_close_speed_mm_s: "gate close speed" ["mm/s"] in 0.0..=100.0,
            slider 0.0..=5.0,
            default 0.5 (Source::ThesisSilent), "Section 3.2", More;
        /// Adaptive K_θ: the normal force at which the set's K_θ holds (Table 3.2's f_c).
        k_theta_ref_force_n: "K_theta ref. force" ["N"] in 0.1..=100.0, slider 1.0..=50.0,
            default 10.0 (Source::ThesisSilent), "(2.46)", More;
        /// Adaptive K_θ: the tangent speed up to which the set's K_θ holds (Table 3.2's v_c).
        k_theta_ref_speed_mm_s: "K_theta ref. speed" ["mm/s"] in 0.1..=100.0,
            slider 0.5..=30.0,
            default 3.0 (Source::ThesisSilent), "(2.46)", More;
        /// Adaptive K_θ: exponent p of the measured force in `K_θ (f̄_n / f_ref)^p`: -1 keeps
        /// the estimator's loop gain K_θ f_n; the default 1 is what the measurements favour
        /// (docs/beyond.md).
        k_theta_force_exponent: "K_theta force exp." ["1"] in -2.0..=2.0, slider -2.0..=2.0,
            default 1.0 (Source::ThesisSilent), "(2.46)", More;
        /// Adaptive K_θ: exponent q of the measured speed over the reference speed (at least 1)
        /// in the schedule: 1 keeps the distance over which the estimate converges; the default
        /// 0 leaves the speed out (docs/beyond.md).
        k_theta_speed_exponent: "K_theta speed exp." ["1"] in -2.0..=2.0, slider -2.0..=2.0,
            default 0.0 (Source::ThesisSilent), "(2.46)", More;
        /// Adaptive K_θ: the largest ratio of the scheduled K_θ to the set's, either way.
        k_theta_max_ratio: "K_theta bound" ["1"] in 1.0..=100.0, slider 1.0..=10.0,
            default 4.0 (Source::ThesisSilent), "(2.46)", More;
        /// Adaptive f_bias: the largest |f_bias| as a share of the measured normal force (a
        /// friction coefficient).
        f_bias_max_ratio: "f_bias bound" ["N/N"] in 0.0..=1.0, slider 0.0..=1.0,
            default 0.3 (Source::ThesisSilent), "(2.46)", More;
        /// Adaptive f_bias: cut-off of the estimate's low-pass.
        f_bias_filter_hz: "f_bias filter" ["Hz"] in 0.01..=159.0 ("gT <= 1 at 1 kHz"),
            slider 0.05..=5.0,
            default 0.5 (Source::ThesisSilent), "(2.46)", More;
    }

    /// How a run is sequenced before tracking starts (the fixture, where the tool starts and
    /// heads, comes with the workpiece). Thesis-silent throughout.
    SequenceParams sequence {
        /// Time held still at the start to capture the force-sensor bias.
        bias_secs: "bias capture" ["s"] in 0.001..=60.0, slider 0.1..=5.0,
            default 0.5 (Source::ThesisSilent), "Section 3.2", More;
        /// Peak joint speed of the move to the start pose.
        joint_speed_deg_s: "joint speed" ["deg/s"] in 0.1..=360.0, slider 1.0..=90.0,
            default 30.0 (Source::ThesisSilent), "Section 2.2", More;
        /// Joint acceleration of the move to the start pose.
        joint_accel_deg_s2: "joint accel." ["deg/s²"] in 0.1..=3600.0, slider 1.0..=360.0,
            default 60.0 (Source::ThesisSilent), "Section 2.2", More;
        /// Time to settle at the start pose before the approach.
        settle_secs: "settle" ["s"] in 0.0..=60.0, slider 0.0..=5.0,
            default 0.5 (Source::ThesisSilent), "", More;
        /// Speed of the straight-line approach toward the workpiece.
        approach_speed_mm_s: "approach speed" ["mm/s"] in 0.1..=100.0, slider 0.5..=50.0,
            default 5.0 (Source::ThesisSilent), "(2.27)", More;
        /// Acceleration of the approach profile.
        approach_accel_mm_s2: "approach accel." ["mm/s²"] in 0.1..=1000.0,
            slider 1.0..=200.0,
            default 20.0 (Source::ThesisSilent), "(2.27)", More;
    }

    /// Free-motion controllers, (2.5)-(2.15) and (2.22)-(2.27). Thesis-silent gains.
    MotionParams motion {
        /// Joint-space proportional gain K_P.
        joint_kp: "joint K_P" ["1/s²"] in 0.0..=1e5, slider 0.0..=2000.0,
            default 400.0 (Source::ThesisSilent), "(2.15)", More;
        /// Joint-space derivative gain K_D.
        joint_kd: "joint K_D" ["1/s"] in 0.0..=1e3, slider 0.0..=200.0,
            default 40.0 (Source::ThesisSilent), "(2.15)", More;
        /// Joint-space observer gain g_CS-DOB.
        joint_g_dob_rad_s: "joint g_DOB" ["rad/s"] in 0.0..=1000.0 ("gT <= 1 at 1 kHz"),
            slider 0.0..=500.0,
            default 60.0 (Source::ThesisSilent), "(2.10)", More;
        /// Task-space proportional gain K_P of the approach.
        task_kp: "task K_P" ["1/s²"] in 0.0..=1e5, slider 0.0..=2000.0,
            default 400.0 (Source::ThesisSilent), "(2.27)", More;
        /// Task-space derivative gain K_D of the approach.
        task_kd: "task K_D" ["1/s"] in 0.0..=1e3, slider 0.0..=200.0,
            default 40.0 (Source::ThesisSilent), "(2.27)", More;
        /// Joint damping that brings the arm to rest after a stop.
        brake_nm_s_rad: "brake damping" ["N m s/rad"] in 0.0..=1e3, slider 0.0..=100.0,
            default 20.0 (Source::ThesisSilent), "", More;
    }

    /// The reaction to a lost contact while tracking (beyond the thesis, which has none): when
    /// the force has stayed below the contact-lost level and the tool has moved past where it
    /// last touched, along the estimated normal, the surface is gone from there (an outside
    /// corner sharper than the tool can follow, a part taken away). The tool then slows to a
    /// search speed along the old tangent and moves along the estimated normal toward where
    /// the surface must be, at a bounded speed and force, while θ_n turns the way the surface
    /// turns at an outside corner; when the force returns, θ_n is re-acquired with (2.47) and
    /// v_c ramps back. A search that goes as far as the give-up distance stops the run.
    RecoveryParams recovery {
        extra {
            /// Whether the reaction runs; false: the thesis's law unchanged (the force integral
            /// pushes along the old normal into free space until a safety stop).
            enabled: bool = true;
        }
        /// Time the force must stay below the contact-lost level before the search may start.
        delay_ms: "loss delay" ["ms"] in 0.0..=1000.0, slider 0.0..=200.0,
            default 30.0 (Source::ThesisSilent), "", More;
        /// Distance the tool must have moved along the estimated normal past its last contact
        /// before the search starts (the tool's penetration at 20 N is 0.1 mm); small enough
        /// that the search starts before the tool's own inertia, as it accelerates into the
        /// space where the surface was, reads as 1 N (about 90 ms after a loss on the thesis
        /// rig).
        depth_mm: "loss depth" ["mm"] in 0.1..=50.0, slider 0.1..=10.0,
            default 0.5 (Source::ThesisSilent), "", More;
        /// Tangent speed while searching (in the commanded direction, at most the magnitude of v_c).
        tangent_speed_mm_s: "search v_t" ["mm/s"] in 0.0..=100.0, slider 0.0..=10.0,
            default 1.0 (Source::ThesisSilent), "(2.38)", More;
        /// Speed along the estimated normal, toward the workpiece, while searching.
        normal_speed_mm_s: "search v_n" ["mm/s"] in 0.1..=100.0, slider 0.1..=20.0,
            default 3.0 (Source::ThesisSilent), "(2.38)", More;
        /// Rate at which θ_n turns while searching, toward the direction of travel.
        turn_rate_deg_s: "search turn rate" ["deg/s"] in 0.0..=360.0, slider 0.0..=60.0,
            default 6.0 (Source::ThesisSilent), "(2.46)", More;
        /// Largest task force commanded while searching.
        force_limit_n: "search force limit" ["N"] in 0.0..=200.0, slider 0.0..=100.0,
            default 20.0 (Source::ThesisSilent), "(2.45)", More;
        /// Distance from where it started at which a search that found nothing stops the run.
        give_up_mm: "search give-up" ["mm"] in 1.0..=200.0, slider 1.0..=50.0,
            default 10.0 (Source::ThesisSilent), "", More;
    }

    /// Safety stops (Section 3.3.4: the robot stops itself above a set velocity).
    SafetyParams safety {
        /// Tip speed that stops the robot while tracking: 15 times the 3 mm/s command.
        velocity_limit_mm_s: "velocity limit" ["mm/s"] in 0.1..=1000.0, slider 1.0..=200.0,
            default 45.0 (Source::ThesisSilent), "Section 3.3.4", Main;
        /// The force-vanish stop while tracking: the share of the reading two ticks before (a
        /// steady force of at least the contact threshold), of the force the last four
        /// readings' trend gives (a force easing off, as in an inside corner), or in the first
        /// 50 ms of tracking of the smaller of the two readings before a one-tick jump, under
        /// which the normal force must fall, and stay for the vanish time, to stop the run as
        /// `force_vanished`; 0 turns the stop off. A workpiece taken away lets the force fall
        /// from about 10 N to under 3 N (what is left is the tool's own inertia) at once; a
        /// surface turning away at a corner lets it go over tens of milliseconds.
        vanish_ratio: "force vanish ratio" ["1"] in 0.0..=0.95, slider 0.0..=0.95,
            default 0.5 (Source::ThesisSilent), "", More;
        /// How long the normal force must stay under the vanish ratio before the run stops.
        vanish_ms: "force vanish time" ["ms"] in 1.0..=100.0, slider 1.0..=20.0,
            default 3.0 (Source::ThesisSilent), "", More;
        /// Tip speed that stops the robot during free motion.
        motion_velocity_limit_mm_s: "motion velocity limit" ["mm/s"] in 0.1..=5000.0,
            slider 10.0..=2000.0,
            default 600.0 (Source::ThesisSilent), "", More;
        /// Smallest allowed tip distance from the base.
        workspace_min_mm: "workspace min" ["mm"] in 0.0..=770.0, slider 0.0..=770.0,
            default 80.0 (Source::ThesisSilent), "", More;
        /// Largest allowed tip distance from the base (the reach is 770 mm); at least
        /// `workspace_min_mm`.
        workspace_max_mm: "workspace max" ["mm"] in 0.0..=770.0, slider 0.0..=770.0,
            default 750.0 (Source::ThesisSilent), "", More;
    }

    /// The sensor and loop monitor (beyond the thesis): every tick's readings are checked the
    /// way a controller board checks its interfaces (sample counters, drive ready signals,
    /// ranges, jumps no motion can make). A single bad force reading is ridden through (the
    /// last accepted one is used); a fault that persists stops the run with a reason naming
    /// it. See `control::monitor`.
    MonitorParams monitor {
        /// Range of the force sensor in x and y: a reading at it is saturated (ATI Gamma
        /// SI-130-10, the thesis rig's sensor family: 130 N).
        force_range_n: "force sensor range" ["N"] in 1.0..=10000.0, slider 10.0..=1000.0,
            default 130.0 (Source::ThesisSilent), "", More;
        /// Time a force reading may stay at the sensor's range before the run stops.
        saturation_ms: "saturation time" ["ms"] in 1.0..=1000.0, slider 1.0..=100.0,
            default 3.0 (Source::ThesisSilent), "", More;
        /// Change of a force reading from the last accepted one, in one tick, beyond which it
        /// is rejected as a spike (contact at 20 mm/s on the 2e5 N/m rig changes by 4 N a tick).
        force_jump_n: "force jump" ["N"] in 1.0..=10000.0, slider 10.0..=500.0,
            default 100.0 (Source::ThesisSilent), "", More;
        /// Rejected force readings in a row after which the sensor counts as implausible and
        /// the run stops.
        spike_ticks: "spike ticks" ["ticks"] in 1.0..=1000.0, slider 1.0..=20.0,
            default 3.0 (Source::ThesisSilent), "", More;
        /// Time without a new force reading (its sample counter standing still) before the run
        /// stops; shorter gaps are ridden through on the last reading.
        force_stale_ms: "force stale time" ["ms"] in 1.0..=1000.0, slider 1.0..=100.0,
            default 5.0 (Source::ThesisSilent), "", More;
        /// Time without a new count from an encoder channel before the run stops (drives off:
        /// braking needs the joint velocity).
        encoder_stale_ms: "encoder stale time" ["ms"] in 1.0..=1000.0, slider 1.0..=100.0,
            default 5.0 (Source::ThesisSilent), "", More;
        /// Joint angle change in one tick that no motion of the arm can make (0.5 deg a tick
        /// is 8.7 rad/s, over five times the fastest free motion's joint speed).
        encoder_jump_deg: "encoder jump" ["deg"] in 0.001..=360.0, slider 0.01..=5.0,
            default 0.5 (Source::ThesisSilent), "", More;
        /// Longest gap of missed control ticks ridden through (the drives hold the last
        /// command over it); a longer one stops the run.
        loop_gap_ms: "loop gap" ["ms"] in 0.0..=1000.0, slider 0.0..=100.0,
            default 10.0 (Source::ThesisSilent), "", More;
    }
}

/// Pairs that must stay ordered, beyond each value's own range: `(lower, upper)` paths.
pub const ORDERED: [(&str, &str); 2] = [
    ("force.contact_lost_n", "force.contact_threshold_n"),
    ("safety.workspace_min_mm", "safety.workspace_max_mm"),
];

/// A parameter value refused by [`ControllerParams::validate`].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// A value outside its accepted range, or not finite.
    #[error(
        "{field} = {value}: must be in [{min}, {max}] {unit}{}",
        NoteSuffix(note)
    )]
    OutOfRange {
        /// Dotted path of the field, as in the parameter file (`velocity.k_v`).
        field: &'static str,
        /// The refused value.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// Unit of the value.
        unit: &'static str,
        /// Why the range is what it is ("" if obvious).
        note: &'static str,
    },
    /// Two values that must be ordered are not.
    #[error("{field} = {value}: must not exceed {upper} = {upper_value}")]
    Unordered {
        /// The field that must be the smaller.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The field that must be the larger.
        upper: &'static str,
        /// Its value.
        upper_value: f64,
    },
}

/// Formats a range note as " (note)", or nothing when there is none.
struct NoteSuffix(&'static str);

impl core::fmt::Display for NoteSuffix {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.0.is_empty() {
            Ok(())
        } else {
            write!(f, " ({})", self.0)
        }
    }
}

/// The whole controller parameter set: what a preset or parameter file holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParams {
    /// Normal direction.
    pub force: ForceParams,
    /// Tangent direction.
    pub velocity: VelocityParams,
    /// Estimators.
    pub estimation: EstimationParams,
    /// Run sequence before tracking.
    pub sequence: SequenceParams,
    /// Free-motion controllers.
    pub motion: MotionParams,
    /// The reaction to a lost contact (beyond the thesis).
    pub recovery: RecoveryParams,
    /// Safety stops.
    pub safety: SafetyParams,
    /// The sensor and loop monitor (beyond the thesis).
    pub monitor: MonitorParams,
}

/// One value that differs between two parameter sets ([`ControllerParams::changes`]).
#[derive(Clone, Copy, Debug)]
pub enum ParamChange {
    /// A numeric parameter of [`PARAMS`].
    Number {
        /// Its table entry.
        spec: &'static ParamSpec,
        /// The value before.
        old: f64,
        /// The value after.
        new: f64,
    },
    /// The tangent law (`velocity.controller`).
    Controller {
        /// The law before.
        old: TangentController,
        /// The law after.
        new: TangentController,
    },
    /// A mode of the adaptive options (`estimation.k_theta_mode`, `estimation.f_bias_mode`,
    /// `velocity.g_dob_mode`).
    Mode {
        /// Its dotted path.
        path: &'static str,
        /// The mode before.
        old: &'static str,
        /// The mode after.
        new: &'static str,
    },
    /// A yes/no parameter (`estimation.holdoff_every_tick`, `recovery.enabled`).
    Flag {
        /// Its dotted path.
        path: &'static str,
        /// The value before.
        old: bool,
        /// The value after.
        new: bool,
    },
}

impl ParamChange {
    /// The dotted path, as in parameter files (`velocity.k_v`).
    pub fn path(&self) -> &'static str {
        match self {
            Self::Number { spec, .. } => spec.path,
            Self::Controller { .. } => "velocity.controller",
            Self::Mode { path, .. } | Self::Flag { path, .. } => path,
        }
    }
}

impl core::fmt::Display for ParamChange {
    /// `K_v: 10 -> 13.5 1/s`, `tangent controller: P+DOB -> conventional PI`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Number { spec, old, new } => {
                write!(f, "{}: {old} -> {new} {}", spec.symbol, spec.unit)
            }
            Self::Controller { old, new } => {
                write!(f, "tangent controller: {} -> {}", old.label(), new.label())
            }
            Self::Mode { path, old, new } => write!(f, "{path}: {old} -> {new}"),
            Self::Flag { path, old, new } => write!(f, "{path}: {old} -> {new}"),
        }
    }
}

/// The table entry of a dotted path (`velocity.k_v`), if it names a numeric parameter.
pub fn param(path: &str) -> Option<&'static ParamSpec> {
    PARAMS.iter().find(|p| p.path == path)
}

impl ControllerParams {
    /// Every value that differs from `self` in `new`, in file order: the numeric parameters of
    /// [`PARAMS`], then the tangent law and the yes/no parameters.
    pub fn changes<'a>(&'a self, new: &'a Self) -> impl Iterator<Item = ParamChange> + 'a {
        let numbers = PARAMS.iter().filter_map(move |spec| {
            let (old, new) = ((spec.get)(self), (spec.get)(new));
            // Bitwise, so that a NaN or a -0.0 typed over 0.0 still counts as a change.
            (old.to_bits() != new.to_bits()).then_some(ParamChange::Number { spec, old, new })
        });
        let controller = (self.velocity.controller != new.velocity.controller).then_some(
            ParamChange::Controller {
                old: self.velocity.controller,
                new: new.velocity.controller,
            },
        );
        let flags = [
            (
                "estimation.holdoff_every_tick",
                self.estimation.holdoff_every_tick,
                new.estimation.holdoff_every_tick,
            ),
            (
                "recovery.enabled",
                self.recovery.enabled,
                new.recovery.enabled,
            ),
        ]
        .into_iter()
        .filter(|(_, old, new)| old != new)
        .map(|(path, old, new)| ParamChange::Flag { path, old, new });
        let modes = [
            (
                "estimation.k_theta_mode",
                self.estimation.k_theta_mode.name(),
                new.estimation.k_theta_mode.name(),
            ),
            (
                "estimation.f_bias_mode",
                self.estimation.f_bias_mode.name(),
                new.estimation.f_bias_mode.name(),
            ),
            (
                "velocity.g_dob_mode",
                self.velocity.g_dob_mode.name(),
                new.velocity.g_dob_mode.name(),
            ),
        ]
        .into_iter()
        .filter(|(_, old, new)| old != new)
        .map(|(path, old, new)| ParamChange::Mode { path, old, new });
        numbers.chain(controller).chain(modes).chain(flags)
    }

    /// Checks every value against the table; the first refused one is returned with its field
    /// path, the accepted range and why.
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in PARAMS {
            let value = (spec.get)(self);
            if !spec.accepts(value) {
                return Err(ParamError::OutOfRange {
                    field: spec.path,
                    value,
                    min: spec.min,
                    max: spec.max,
                    unit: spec.unit,
                    note: spec.range_note,
                });
            }
        }
        for (lower, upper) in ORDERED {
            let (Some(lo), Some(hi)) = (param(lower), param(upper)) else {
                continue;
            };
            let (a, b) = ((lo.get)(self), (hi.get)(self));
            if a > b {
                return Err(ParamError::Unordered {
                    field: lo.path,
                    value: a,
                    upper: hi.path,
                    upper_value: b,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_3_2_p_dob_and_valid() {
        let p = ControllerParams::default();
        p.validate().unwrap();
        assert_eq!(p.force.f_c_n, 10.0);
        assert_eq!(p.velocity.k_v, 10.0);
        assert_eq!(p.velocity.g_dob_rad_s, 200.0);
        assert_eq!(p.estimation.k_theta, 0.005);
        assert_eq!(p.velocity.controller, TangentController::PDob);
    }

    /// The table is consistent: unique paths and symbols, each default inside its accepted
    /// range and its slider range, each slider range inside the accepted range, and `get`/`set`
    /// reach the field the path names (checked through serde's view of the struct).
    #[test]
    fn the_table_is_consistent() {
        let d = ControllerParams::default();
        for (i, a) in PARAMS.iter().enumerate() {
            for b in &PARAMS[i + 1..] {
                assert_ne!(a.path, b.path);
                assert_ne!(a.symbol, b.symbol);
            }
            assert!(a.accepts(a.default), "{} default", a.path);
            assert_eq!((a.get)(&d), a.default, "{} default vs struct", a.path);
            assert!(a.slider.0 < a.slider.1, "{} slider", a.path);
            assert!(
                a.slider.0 >= a.min && a.slider.1 <= a.max,
                "{} slider",
                a.path
            );
            let mut p = d;
            (a.set)(&mut p, a.max);
            assert_eq!((a.get)(&p), a.max, "{} set/get", a.path);
            let (section, key) = a.path.split_once('.').unwrap();
            let toml = format!("[{section}]\n{key} = {:?}\n", a.max);
            let parsed: ControllerParams = toml::from_str(&toml).unwrap();
            assert_eq!((a.get)(&parsed), a.max, "{} is not the field {key}", a.path);
        }
    }

    #[test]
    fn changes_list_every_differing_value_in_file_order() {
        let old = ControllerParams::default();
        assert_eq!(old.changes(&old).count(), 0);
        let mut new = old;
        new.velocity.k_v = 13.5;
        new.force.f_c_n = 20.0;
        new.velocity.controller = TangentController::ConventionalPi;
        new.recovery.enabled = false;
        let lines: Vec<String> = old.changes(&new).map(|c| c.to_string()).collect();
        assert_eq!(
            lines,
            [
                "f_c: 10 -> 20 N",
                "K_v: 10 -> 13.5 1/s",
                "tangent controller: P+DOB -> conventional PI",
                "recovery.enabled: true -> false",
            ]
        );
        let paths: Vec<&str> = old.changes(&new).map(|c| c.path()).collect();
        assert_eq!(
            paths,
            [
                "force.f_c_n",
                "velocity.k_v",
                "velocity.controller",
                "recovery.enabled"
            ]
        );
    }

    #[test]
    fn refusals_name_the_field_range_and_value() {
        let mut p = ControllerParams::default();
        p.velocity.k_v = f64::NAN;
        let e = p.validate().unwrap_err();
        assert!(matches!(
            e,
            ParamError::OutOfRange {
                field: "velocity.k_v",
                ..
            }
        ));
        let mut p = ControllerParams::default();
        p.velocity.g_dob_rad_s = -5.0;
        let text = p.validate().unwrap_err().to_string();
        assert_eq!(
            text,
            "velocity.g_dob_rad_s = -5: must be in [0, 1000] rad/s (gT <= 1 at 1 kHz)"
        );
        let mut p = ControllerParams::default();
        p.force.contact_lost_n = 3.0;
        let text = p.validate().unwrap_err().to_string();
        assert!(
            text.contains("force.contact_lost_n = 3")
                && text.contains("force.contact_threshold_n = 2"),
            "{text}"
        );
    }
}
