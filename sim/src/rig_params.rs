//! Parameters of the simulated rig. Every value the thesis leaves open is here, with the file
//! `assets/rig.toml` giving the value in use and the reason for it.

use crate::error::{FileError, invalid, parse, read};
use control::ArmModel;
use serde::{Deserialize, Serialize};
use std::sync::LazyLock;

/// Joint friction: static, Coulomb and viscous, per joint (docs/thesis.md, "The rig": large enough that slow
/// motion must first break stiction).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    /// Breakaway (static) torque, N m, shoulder and elbow.
    pub static_nm: [f64; 2],
    /// Coulomb (kinetic) torque, N m.
    pub coulomb_nm: [f64; 2],
    /// Viscous coefficient, N m s/rad.
    pub viscous_nm_s_rad: [f64; 2],
    /// Stribeck velocity over which friction falls from static to Coulomb, rad/s.
    pub stribeck_rad_s: f64,
    /// Speed below which a joint counts as stuck (Karnopp's band), rad/s.
    pub stick_band_rad_s: f64,
}

/// Wrist force sensor and encoders.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorParams {
    /// Constant sensor bias in the base frame, N (removed by the controller's bias capture).
    pub force_bias_n: [f64; 2],
    /// Standard deviation of white force noise per axis, N.
    pub force_noise_n: f64,
    /// Encoder resolution, counts per revolution (thesis: 1,024,000 and 655,360).
    pub encoder_counts_per_rev: [f64; 2],
    /// Standard deviation of white noise on the encoder readings before quantisation, counts
    /// (vibration and electrical noise; Section 3.2: the encoders "exhibit significant noise").
    pub encoder_noise_counts: f64,
    /// Range of the force sensor in x and y, N: readings clip at it (ATI Gamma SI-130-10:
    /// 130 N). Optional in rig files (default 130).
    #[serde(default = "default_force_range_n")]
    pub force_range_n: f64,
}

fn default_force_range_n() -> f64 {
    130.0
}

/// Tool and workpiece contact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParams {
    /// Radius of the circular rolling tool, m.
    pub tool_radius_m: f64,
    /// Mass of tool and holder past the wrist sensor, kg.
    pub tool_mass_kg: f64,
    /// Contact stiffness, N/m.
    pub stiffness_n_m: f64,
    /// Contact damping, N s/m.
    pub damping_n_s_m: f64,
    /// Rolling-contact friction coefficient (kinetic).
    pub friction_coefficient: f64,
    /// Slip speed over which contact friction reaches its full value, m/s.
    pub friction_slip_m_s: f64,
    /// Contact friction coefficient at rest (stiction of the contact); it falls to
    /// `friction_coefficient` over `friction_stribeck_m_s`. Default: the kinetic coefficient
    /// (no stiction).
    #[serde(default = "no_contact_stiction")]
    pub static_friction_coefficient: Option<f64>,
    /// Slip speed over which the contact friction falls from static to kinetic, m/s.
    #[serde(default = "default_contact_stribeck")]
    pub friction_stribeck_m_s: f64,
}

fn no_contact_stiction() -> Option<f64> {
    None
}

fn default_contact_stribeck() -> f64 {
    1e-3
}

impl ContactParams {
    /// The contact friction coefficient at slip speed `slip_m_s` (Stribeck curve from the
    /// static to the kinetic coefficient).
    #[inline]
    pub fn friction_at(&self, slip_m_s: f64) -> f64 {
        match self.static_friction_coefficient {
            None => self.friction_coefficient,
            Some(mu_s) => {
                let x = slip_m_s / self.friction_stribeck_m_s;
                self.friction_coefficient
                    + (mu_s - self.friction_coefficient) * control::math::exp(-x * x)
            }
        }
    }
}

/// How often the plant asks the workpiece where the tool touches it, and the arm's model what
/// its inertia and Jacobian are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactGeometry {
    /// Once per control tick, for the tool anywhere it can reach within the tick; each substep
    /// moves every contact's penetration by the tool's displacement along its normal (the
    /// geometry linearised over the tick, as MuJoCo holds a step's contacts fixed); the arm's
    /// D⁻¹, J and Coriolis factor are taken once, at the tick's midpoint.
    #[default]
    PerTick,
    /// In every substep, exactly, contact and arm (the reference the linearisation is checked
    /// against), and always in semi-implicit Euler substeps whatever the integrator.
    PerSubstep,
}

/// How the plant integrates a control tick (with `contact_geometry = "per-tick"`; the
/// per-substep reference always takes semi-implicit Euler substeps).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// One drift-kick-drift step over the whole tick (second order: the forces at the tick's
    /// midpoint, with the velocity there predicted from the last acceleration and the jump of
    /// the drive torques), kept when nothing happens within the tick: no joint sticks, stops
    /// or reverses, no contact starts or ends, no contact's slip reverses, and the predicted
    /// velocity of the tool at the midpoint is within `midpoint_tolerance_m_s` of the one the
    /// step's own acceleration gives. Otherwise the tick is taken again from its start in
    /// `substeps_per_tick` semi-implicit Euler substeps.
    #[default]
    Midpoint,
    /// `substeps_per_tick` semi-implicit Euler substeps in every tick.
    SemiImplicitEuler,
}

/// The tolerance on the midpoint step's velocity error when a rig file gives none, m/s.
pub const DEFAULT_MIDPOINT_TOLERANCE_M_S: f64 = 3e-5;

fn default_midpoint_tolerance() -> f64 {
    DEFAULT_MIDPOINT_TOLERANCE_M_S
}

/// How far the tool may move from where a tick's contact candidates were found and the plant
/// still uses them in later ticks, carried to second order, instead of asking the workpiece
/// again, m (the rig file's `contact_hold_m`; docs/speed.md).
pub const DEFAULT_CONTACT_HOLD_M: f64 = 3e-5;

fn default_contact_hold() -> f64 {
    DEFAULT_CONTACT_HOLD_M
}

/// The whole rig: what `assets/rig.toml` holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantParams {
    /// Arm inertial parameters of the real arm (Table 3.1; the tool mass is added on top).
    pub arm: ArmModel,
    /// Motor torque capacities, N m (thesis: 200 and 45).
    pub torque_max_nm: [f64; 2],
    /// Joint angles at power-up, degrees.
    pub home_deg: [f64; 2],
    /// Semi-implicit Euler substeps per 1 ms control tick: in every tick with
    /// [`Integrator::SemiImplicitEuler`], in the ticks the midpoint step does not keep with
    /// [`Integrator::Midpoint`].
    pub substeps_per_tick: u32,
    /// How a tick is integrated. Optional in rig files (default: one midpoint step where
    /// nothing happens within the tick).
    #[serde(default)]
    pub integrator: Integrator,
    /// The largest difference between the tool's velocity at the tick's midpoint as predicted
    /// (from the last acceleration and the jump of the drive torques) and as the midpoint
    /// step's own acceleration gives it, for which the step is kept, m/s. Optional in rig
    /// files (default [`DEFAULT_MIDPOINT_TOLERANCE_M_S`]).
    #[serde(default = "default_midpoint_tolerance")]
    pub midpoint_tolerance_m_s: f64,
    /// How often the contact geometry is queried. Optional in rig files (default: once per
    /// tick, linearised in the substeps).
    #[serde(default)]
    pub contact_geometry: ContactGeometry,
    /// With the per-tick geometry: how far the tool centre may move from where the contact
    /// candidates were found before they are found again, m; within it they are carried, as
    /// within a tick, to second order in the tool's displacement, and only while every
    /// candidate's face stays the same ([`crate::Contact::hold_m`]). 0: found in every tick.
    /// Optional in rig files (default [`DEFAULT_CONTACT_HOLD_M`]).
    #[serde(default = "default_contact_hold")]
    pub contact_hold_m: f64,
    /// Joint friction.
    pub friction: FrictionParams,
    /// Sensors.
    pub sensor: SensorParams,
    /// Tool and contact.
    pub contact: ContactParams,
}

/// The shipped `assets/rig.toml`, compiled in so that the binary runs from anywhere.
pub const RIG_TOML: &str = include_str!("../../assets/rig.toml");

/// The shipped rig, parsed once.
static SHIPPED: LazyLock<Result<PlantParams, FileError>> =
    LazyLock::new(|| PlantParams::from_toml("assets/rig.toml", RIG_TOML));

impl PlantParams {
    /// The shipped rig (`assets/rig.toml`, compiled in), parsed and validated once. A unit test
    /// checks that it is valid; the error is there so that nothing can panic.
    pub fn shipped() -> Result<Self, &'static FileError> {
        SHIPPED.as_ref().copied()
    }

    /// The band of distances from the base a workpiece's contour must lie in, m: the arm's
    /// reach less the tool radius at both ends, `(max, min)`, as `Workpiece::load` takes it.
    pub fn workpiece_reach_m(&self) -> (f64, f64) {
        let r = self.contact.tool_radius_m;
        (self.arm.reach_max() - r, self.arm.reach_min() + r)
    }

    /// Parses and validates a rig file's text; `file` names it in errors.
    pub fn from_toml(file: &str, text: &str) -> Result<Self, FileError> {
        let p: Self = parse(file, text)?;
        p.validate(file)?;
        Ok(p)
    }

    /// Checks every value; errors name the key, the value and the reason.
    pub fn validate(&self, file: &str) -> Result<(), FileError> {
        let pos = |k: &str, v: f64| -> Result<(), FileError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(file, k, v, "must be finite and > 0"))
            }
        };
        let nonneg = |k: &str, v: f64| -> Result<(), FileError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(file, k, v, "must be finite and >= 0"))
            }
        };
        let a = &self.arm;
        for (k, v) in [
            ("arm.m1", a.m1),
            ("arm.m2", a.m2),
            ("arm.l1", a.l1),
            ("arm.l2", a.l2),
            ("arm.lc1", a.lc1),
            ("arm.lc2", a.lc2),
            ("arm.i1", a.i1),
            ("arm.i2", a.i2),
            ("arm.j1", a.j1),
            ("arm.j2", a.j2),
        ] {
            pos(k, v)?;
        }
        for i in 0..2 {
            pos("torque_max_nm", self.torque_max_nm[i])?;
            nonneg("friction.static_nm", self.friction.static_nm[i])?;
            nonneg("friction.coulomb_nm", self.friction.coulomb_nm[i])?;
            nonneg(
                "friction.viscous_nm_s_rad",
                self.friction.viscous_nm_s_rad[i],
            )?;
            pos(
                "sensor.encoder_counts_per_rev",
                self.sensor.encoder_counts_per_rev[i],
            )?;
            if !self.sensor.force_bias_n[i].is_finite() {
                return Err(invalid(
                    file,
                    "sensor.force_bias_n",
                    self.sensor.force_bias_n[i],
                    "must be finite",
                ));
            }
            if !self.home_deg[i].is_finite() {
                return Err(invalid(
                    file,
                    "home_deg",
                    self.home_deg[i],
                    "must be finite",
                ));
            }
            if self.friction.coulomb_nm[i] > self.friction.static_nm[i] {
                return Err(invalid(
                    file,
                    "friction.coulomb_nm",
                    self.friction.coulomb_nm[i],
                    "must not exceed friction.static_nm",
                ));
            }
        }
        pos("friction.stribeck_rad_s", self.friction.stribeck_rad_s)?;
        pos("friction.stick_band_rad_s", self.friction.stick_band_rad_s)?;
        nonneg("sensor.force_noise_n", self.sensor.force_noise_n)?;
        nonneg(
            "sensor.encoder_noise_counts",
            self.sensor.encoder_noise_counts,
        )?;
        let c = &self.contact;
        pos("contact.tool_radius_m", c.tool_radius_m)?;
        nonneg("contact.tool_mass_kg", c.tool_mass_kg)?;
        pos("contact.stiffness_n_m", c.stiffness_n_m)?;
        nonneg("contact.damping_n_s_m", c.damping_n_s_m)?;
        nonneg("contact.friction_coefficient", c.friction_coefficient)?;
        pos("contact.friction_slip_m_s", c.friction_slip_m_s)?;
        if let Some(mu_s) = c.static_friction_coefficient {
            nonneg("contact.static_friction_coefficient", mu_s)?;
        }
        pos("contact.friction_stribeck_m_s", c.friction_stribeck_m_s)?;
        pos("midpoint_tolerance_m_s", self.midpoint_tolerance_m_s)?;
        nonneg("contact_hold_m", self.contact_hold_m)?;
        if self.contact_hold_m > 1e-3 {
            return Err(invalid(
                file,
                "contact_hold_m",
                self.contact_hold_m,
                "must be at most 0.001 (1 mm): the candidates are carried to second order only",
            ));
        }
        if !(1..=100).contains(&self.substeps_per_tick) {
            return Err(invalid(
                file,
                "substeps_per_tick",
                self.substeps_per_tick,
                "must be in [1, 100]",
            ));
        }
        Ok(())
    }

    /// Reads and validates a rig file.
    pub fn load(path: &std::path::Path) -> Result<Self, FileError> {
        let (file, text) = read(path)?;
        Self::from_toml(&file, &text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_rig_file_is_valid() {
        PlantParams::from_toml("rig.toml", RIG_TOML).unwrap();
        assert!(PlantParams::shipped().is_ok());
    }

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let bad = RIG_TOML.replace("substeps_per_tick", "substeps_per_tik");
        let e = crate::error::report(&PlantParams::from_toml("rig.toml", &bad).unwrap_err());
        assert!(
            e.contains("rig.toml") && e.contains("substeps_per_tik") && e.contains("line"),
            "{e}"
        );
    }
}
