//! The one table of signals: every column of a recording, in order, with its unit and how to
//! read it from a tick, and for the plotted ones their plot, label, display scale and colour.
//! The CSV header, the window's plots and history, and the Rerun series all come from here.

use crate::sample::Sample;
use core::f64::consts::PI;

/// The plots the signals are grouped in, laid out like the thesis's figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PlotGroup {
    /// Normal force against its reference (Fig. 3.5, 3.14).
    NormalForce,
    /// Measured tangent force (Fig. 3.8).
    TangentForce,
    /// The force commands f_n (2.35) and f_t (2.36).
    Commands,
    /// Tangent velocity against v_c (Fig. 3.6, 3.15).
    Velocity,
    /// θ_n estimated and true (Fig. 3.7, 3.10).
    ThetaN,
    /// The observer's tangent disturbance estimate (Fig. 3.20).
    Disturbance,
    /// Joint torques (Fig. 3.3).
    Torques,
    /// Drive commands u1, u2 (3.1)-(3.2).
    Drive,
}

impl PlotGroup {
    /// Every group, in the order the plots are laid out.
    pub const ALL: [Self; 8] = [
        Self::NormalForce,
        Self::TangentForce,
        Self::Commands,
        Self::Velocity,
        Self::ThetaN,
        Self::Disturbance,
        Self::Torques,
        Self::Drive,
    ];

    /// Title, with the figures of the thesis it stands for.
    pub fn title(self) -> &'static str {
        match self {
            Self::NormalForce => "normal force (Fig. 3.5, 3.14)",
            Self::TangentForce => "tangent force (Fig. 3.8)",
            Self::Commands => "force commands f_n, f_t (2.35)-(2.36)",
            Self::Velocity => "velocity tracking (Fig. 3.6, 3.15)",
            Self::ThetaN => "contact normal (Fig. 3.7, 3.10)",
            Self::Disturbance => "tangent disturbance estimate (Fig. 3.20)",
            Self::Torques => "joint torques (Fig. 3.3)",
            Self::Drive => "drive commands (3.1)-(3.2)",
        }
    }

    /// Unit of the plotted values.
    pub fn unit(self) -> &'static str {
        match self {
            Self::NormalForce | Self::TangentForce | Self::Commands | Self::Disturbance => "N",
            Self::Velocity => "mm/s",
            Self::ThetaN => "deg",
            Self::Torques => "N m",
            Self::Drive => "1",
        }
    }

    /// Short name: the Rerun entity folder (`plots/<name>/...`) and the plot's id.
    pub fn name(self) -> &'static str {
        match self {
            Self::NormalForce => "force",
            Self::TangentForce => "tangent_force",
            Self::Commands => "commands",
            Self::Velocity => "velocity",
            Self::ThetaN => "theta_n",
            Self::Disturbance => "disturbance",
            Self::Torques => "torques",
            Self::Drive => "drive",
        }
    }

    /// Whether the window shows the plot when it opens (the others are a click away).
    pub fn shown_by_default(self) -> bool {
        !matches!(self, Self::TangentForce | Self::Commands | Self::Drive)
    }
}

/// How a signal is plotted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plot {
    /// The plot it is drawn in.
    pub group: PlotGroup,
    /// Rerun entity leaf (`plots/<group>/<leaf>`).
    pub leaf: &'static str,
    /// Legend label.
    pub label: &'static str,
    /// Factor from the SI value to the plot's unit (1e3 for mm/s, 180/π for degrees).
    pub scale: f64,
    /// Colour, RGB.
    pub colour: [u8; 3],
}

/// One signal of the table.
#[derive(Clone, Copy, Debug)]
pub struct Signal {
    /// Column name (CSV header, Rerun component).
    pub name: &'static str,
    /// SI unit of the value.
    pub unit: &'static str,
    /// Reads the value (SI) from a tick.
    pub get: fn(&Sample) -> f64,
    /// How it is plotted, if it is.
    pub plot: Option<Plot>,
}

impl Signal {
    /// The plotted value of a tick, in the plot's unit (`None` if not plotted).
    #[inline]
    pub fn plotted(&self, s: &Sample) -> Option<f64> {
        self.plot.map(|p| (self.get)(s) * p.scale)
    }
}

const fn plot(
    group: PlotGroup,
    leaf: &'static str,
    label: &'static str,
    scale: f64,
    colour: [u8; 3],
) -> Option<Plot> {
    Some(Plot {
        group,
        leaf,
        label,
        scale,
        colour,
    })
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

const MM: f64 = 1e3;
const DEG: f64 = 180.0 / PI;
const GREY: [u8; 3] = [160, 160, 160];
const BLUE: [u8; 3] = [120, 180, 255];
const GREEN: [u8; 3] = [140, 230, 140];

/// Every signal, in the order of a recording's columns. The controller's own signals come
/// first, then the plant's truth (prefixed `true_`), which the controller never sees.
#[rustfmt::skip]
pub const SIGNALS: &[Signal] = &[
    Signal { name: "time_s", unit: "s", get: |s| s.tel.time_s, plot: None },
    Signal { name: "phase_code", unit: "1", get: |s| s.tel.phase.code(), plot: None },
    Signal { name: "stop_code", unit: "1", get: |s| s.tel.stop.map_or(0.0, |r| f64::from(r.kind().code())), plot: None },
    Signal { name: "q1_rad", unit: "rad", get: |s| s.tel.q1_rad, plot: None },
    Signal { name: "q2_rad", unit: "rad", get: |s| s.tel.q2_rad, plot: None },
    Signal { name: "qd1_rad_s", unit: "rad/s", get: |s| s.tel.qd1_rad_s, plot: None },
    Signal { name: "qd2_rad_s", unit: "rad/s", get: |s| s.tel.qd2_rad_s, plot: None },
    Signal { name: "tip_x_m", unit: "m", get: |s| s.tel.tip_x_m, plot: None },
    Signal { name: "tip_y_m", unit: "m", get: |s| s.tel.tip_y_m, plot: None },
    Signal { name: "tip_vx_m_s", unit: "m/s", get: |s| s.tel.tip_vx_m_s, plot: None },
    Signal { name: "tip_vy_m_s", unit: "m/s", get: |s| s.tel.tip_vy_m_s, plot: None },
    Signal { name: "force_x_n", unit: "N", get: |s| s.tel.force_x_n, plot: None },
    Signal { name: "force_y_n", unit: "N", get: |s| s.tel.force_y_n, plot: None },
    Signal {
        name: "force_normal_n",
        unit: "N",
        get: |s| s.tel.force_normal_n,
        plot: plot(PlotGroup::NormalForce, "normal", "n·F_m [N]", 1.0, [80, 160, 255]),
    },
    Signal {
        name: "force_tangent_n",
        unit: "N",
        get: |s| s.tel.force_tangent_n,
        plot: plot(PlotGroup::TangentForce, "measured", "t·F_m [N]", 1.0, [255, 160, 60]),
    },
    Signal {
        name: "f_ref_n",
        unit: "N",
        get: |s| s.tel.f_ref_n,
        plot: plot(PlotGroup::NormalForce, "f_ref", "f_ref [N]", 1.0, GREY),
    },
    Signal {
        name: "f_n_n",
        unit: "N",
        get: |s| s.tel.f_n_n,
        plot: plot(PlotGroup::Commands, "f_n", "f_n command [N]", 1.0, [100, 100, 220]),
    },
    Signal { name: "f_n_integral_n", unit: "N", get: |s| s.tel.f_n_integral_n, plot: None },
    Signal {
        name: "f_t_n",
        unit: "N",
        get: |s| s.tel.f_t_n,
        plot: plot(PlotGroup::Commands, "f_t", "f_t command [N]", 1.0, [220, 120, 60]),
    },
    Signal { name: "f_t_feedback_n", unit: "N", get: |s| s.tel.f_t_feedback_n, plot: None },
    Signal {
        name: "tangent_disturbance_n",
        unit: "N",
        get: |s| s.tel.tangent_disturbance_n,
        plot: plot(PlotGroup::Disturbance, "tangent", "t·F_dis estimate [N]", 1.0, [240, 170, 40]),
    },
    Signal {
        name: "theta_n_rad",
        unit: "rad",
        get: |s| s.tel.theta_n_rad,
        plot: plot(PlotGroup::ThetaN, "estimated", "θ_n estimated [deg]", DEG, [230, 60, 60]),
    },
    Signal { name: "estimator_updating", unit: "1", get: |s| flag(s.tel.estimator_updating), plot: None },
    Signal { name: "in_contact", unit: "1", get: |s| flag(s.tel.in_contact), plot: None },
    Signal { name: "recovering", unit: "1", get: |s| flag(s.tel.recovering), plot: None },
    Signal { name: "force_rejected", unit: "1", get: |s| flag(s.tel.force_rejected), plot: None },
    Signal { name: "missed_ticks", unit: "1", get: |s| f64::from(s.tel.missed_ticks), plot: None },
    Signal { name: "controller_held", unit: "1", get: |s| flag(s.held), plot: None },
    Signal { name: "faults_injected", unit: "1", get: |s| f64::from(s.faults), plot: None },
    Signal {
        name: "v_c_m_s",
        unit: "m/s",
        get: |s| s.tel.v_c_m_s,
        plot: plot(PlotGroup::Velocity, "v_c", "v_c [mm/s]", MM, GREY),
    },
    Signal { name: "v_ref_x_m_s", unit: "m/s", get: |s| s.tel.v_ref_x_m_s, plot: None },
    Signal { name: "v_ref_y_m_s", unit: "m/s", get: |s| s.tel.v_ref_y_m_s, plot: None },
    Signal {
        name: "tangent_velocity_m_s",
        unit: "m/s",
        get: |s| s.tel.tangent_velocity_m_s,
        plot: plot(PlotGroup::Velocity, "tangent", "t·v [mm/s]", MM, [255, 90, 90]),
    },
    Signal { name: "velocity_error_m_s", unit: "m/s", get: |s| s.tel.velocity_error_m_s, plot: None },
    Signal {
        name: "tau1_nm",
        unit: "N m",
        get: |s| s.tel.tau1_nm,
        plot: plot(PlotGroup::Torques, "tau1", "τ1 [N m]", 1.0, BLUE),
    },
    Signal {
        name: "tau2_nm",
        unit: "N m",
        get: |s| s.tel.tau2_nm,
        plot: plot(PlotGroup::Torques, "tau2", "τ2 [N m]", 1.0, GREEN),
    },
    Signal {
        name: "u1",
        unit: "1",
        get: |s| s.tel.command.u[0],
        plot: plot(PlotGroup::Drive, "u1", "u1", 1.0, BLUE),
    },
    Signal {
        name: "u2",
        unit: "1",
        get: |s| s.tel.command.u[1],
        plot: plot(PlotGroup::Drive, "u2", "u2", 1.0, GREEN),
    },
    Signal { name: "k_theta", unit: "rad/N", get: |s| s.tel.k_theta, plot: None },
    Signal { name: "f_bias_n", unit: "N", get: |s| s.tel.f_bias_n, plot: None },
    Signal { name: "g_dob_rad_s", unit: "rad/s", get: |s| s.tel.g_dob_rad_s, plot: None },
    Signal { name: "chatter_rms_n", unit: "N", get: |s| s.tel.chatter_rms_n, plot: None },
    Signal { name: "estimator_gate_open", unit: "1", get: |s| flag(s.tel.estimator_gate_open), plot: None },
    Signal { name: "true_tip_x_m", unit: "m", get: |s| s.truth.tip_m.x, plot: None },
    Signal { name: "true_tip_y_m", unit: "m", get: |s| s.truth.tip_m.y, plot: None },
    Signal { name: "true_contact_force_x_n", unit: "N", get: |s| s.truth.contact_force_n.x, plot: None },
    Signal { name: "true_contact_force_y_n", unit: "N", get: |s| s.truth.contact_force_n.y, plot: None },
    Signal {
        name: "true_normal_rad",
        unit: "rad",
        get: |s| s.truth.normal_rad(),
        plot: plot(PlotGroup::ThetaN, "true", "θ_n true [deg]", DEG, [60, 190, 90]),
    },
    Signal { name: "true_arc_length_m", unit: "m", get: |s| s.truth.s_m, plot: None },
    Signal { name: "true_contacts", unit: "1", get: |s| f64::from(s.truth.contacts), plot: None },
    Signal { name: "true_qd1_rad_s", unit: "rad/s", get: |s| s.truth.qd_rad_s[0], plot: None },
    Signal { name: "true_qd2_rad_s", unit: "rad/s", get: |s| s.truth.qd_rad_s[1], plot: None },
];

const fn count_plotted(signals: &[Signal]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < signals.len() {
        if signals[i].plot.is_some() {
            n += 1;
        }
        i += 1;
    }
    n
}

/// How many signals are plotted.
pub const PLOTTED_LEN: usize = count_plotted(SIGNALS);

/// The plotted signals with their plots, in table order (the order of a plotted row).
pub fn plotted() -> impl Iterator<Item = (&'static Signal, &'static Plot)> {
    SIGNALS
        .iter()
        .filter_map(|s| s.plot.as_ref().map(|p| (s, p)))
}

/// The plotted values of a tick, in [`plotted`] order and the plots' units.
pub fn plotted_row(s: &Sample) -> [f64; PLOTTED_LEN] {
    let mut row = [0.0; PLOTTED_LEN];
    for (v, (sig, p)) in row.iter_mut().zip(plotted()) {
        *v = (sig.get)(s) * p.scale;
    }
    row
}

/// The signal named `name`.
pub fn signal(name: &str) -> Option<&'static Signal> {
    SIGNALS.iter().find(|s| s.name == name)
}

/// How many signals the table has (the columns of a recording).
pub const SIGNALS_LEN: usize = SIGNALS.len();

/// One tick as a row of the table: every signal, SI, in [`SIGNALS`] order (what a CSV row,
/// an MCAP tick message, a Parquet row and the `.rrd`'s `run/table` hold).
pub type Row = [f64; SIGNALS_LEN];

/// The row of a tick.
pub fn row(s: &Sample) -> Row {
    let mut row = [0.0; SIGNALS_LEN];
    for (v, sig) in row.iter_mut().zip(SIGNALS) {
        *v = (sig.get)(s);
    }
    row
}

/// The column of the signal named `name` in a [`Row`].
pub fn index(name: &str) -> Option<usize> {
    SIGNALS.iter().position(|s| s.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_group_has_a_plot() {
        for (i, a) in SIGNALS.iter().enumerate() {
            assert!(
                SIGNALS[i + 1..].iter().all(|b| b.name != a.name),
                "{}",
                a.name
            );
        }
        for g in PlotGroup::ALL {
            assert!(plotted().any(|(_, p)| p.group == g), "{g:?} has no signal");
        }
        let leaves: Vec<_> = plotted().map(|(_, p)| (p.group, p.leaf)).collect();
        for (i, a) in leaves.iter().enumerate() {
            assert!(!leaves[i + 1..].contains(a), "{a:?} twice");
        }
        assert_eq!(plotted().count(), PLOTTED_LEN);
    }

    /// Degrees are the same bits as `f64::to_degrees`, so plots and recordings agree.
    #[test]
    fn display_scales_match_the_std_conversions() {
        for x in [0.1, 1.3, -2.7, 3.0, 1e-9] {
            assert_eq!(x * DEG, f64::to_degrees(x), "{x}");
        }
    }
}
