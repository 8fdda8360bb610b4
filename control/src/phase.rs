//! Where a run is ([`Phase`]) and why it stopped ([`StopReason`]).

/// Phase of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Phase {
    /// Waiting for [`crate::Supervisor::start`]; drives off.
    #[default]
    Idle,
    /// Holding still, averaging the force sensor to capture its bias (Section 3.2).
    BiasCapture,
    /// Joint-space move to the start pose (2.5).
    MoveToStart,
    /// Holding the start pose before the approach.
    Settle,
    /// Task-space approach toward the workpiece (2.22).
    Approach,
    /// Hybrid velocity/force control along the contour (2.35)-(2.46).
    Tracking,
    /// Stopped (end of contour, operator or fault); braking to rest.
    Stopped,
}

impl Phase {
    /// Name shown to users.
    pub fn label(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::BiasCapture => "bias capture",
            Self::MoveToStart => "move to start",
            Self::Settle => "settle",
            Self::Approach => "approach",
            Self::Tracking => "tracking",
            Self::Stopped => "stopped",
        }
    }

    /// Every phase, in the order of a run (Idle 0 to Stopped 6).
    pub const ALL: [Self; 7] = [
        Self::Idle,
        Self::BiasCapture,
        Self::MoveToStart,
        Self::Settle,
        Self::Approach,
        Self::Tracking,
        Self::Stopped,
    ];

    /// Machine-readable name (snake case): the run events' `from` and `to`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::BiasCapture => "bias_capture",
            Self::MoveToStart => "move_to_start",
            Self::Settle => "settle",
            Self::Approach => "approach",
            Self::Tracking => "tracking",
            Self::Stopped => "stopped",
        }
    }

    /// Numeric code for telemetry files (the order of the variants, Idle 0 to Stopped 6).
    pub fn code(self) -> f64 {
        f64::from(self as u8)
    }

    /// Whether the drives move the arm under a motion law in this phase (the phases the
    /// velocity and workspace limits watch).
    pub fn is_moving(self) -> bool {
        matches!(
            self,
            Self::MoveToStart | Self::Settle | Self::Approach | Self::Tracking
        )
    }
}

/// Why a run stopped: the end of the contour, the operator, or a fault the controller detected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopReason {
    /// The tool reached the end of the contour (not a fault).
    EndOfContour,
    /// Stopped by the operator.
    Operator,
    /// Emergency stop by the operator: drives off at once.
    Emergency,
    /// Tip speed above the set limit (Section 3.3.4).
    VelocityLimit {
        /// Measured speed, mm/s.
        speed_mm_s: f64,
        /// The limit, mm/s.
        limit_mm_s: f64,
    },
    /// A non-finite value appeared.
    NonFinite {
        /// Which signal.
        what: &'static str,
    },
    /// Tip left the allowed annulus around the base.
    Workspace {
        /// Tip distance from the base, mm.
        radius_mm: f64,
    },
    /// The arm reached a kinematic singularity.
    Singular,
    /// The approach ended without touching the workpiece.
    NoContact,
    /// The start pose is out of reach.
    Unreachable,
    /// A sensor stopped updating: its sample counter stood still for the monitor's limit.
    SensorStale {
        /// Which sensor.
        sensor: Sensor,
        /// How long it had not updated, ms.
        ms: f64,
    },
    /// An encoder reading jumped further in one tick than the arm can move.
    EncoderJump {
        /// Joint, 1 (shoulder) or 2 (elbow).
        joint: u8,
        /// The jump, degrees.
        jump_deg: f64,
    },
    /// The force reading stayed at the sensor's range.
    ForceSaturated {
        /// The range, N.
        range_n: f64,
    },
    /// Force readings jumped implausibly far from the last accepted one, tick after tick.
    ForceImplausible {
        /// The last jump, N.
        jump_n: f64,
    },
    /// A motor drive dropped its ready signal: it gives no torque.
    DriveFault {
        /// Joint, 1 (shoulder) or 2 (elbow).
        joint: u8,
    },
    /// The control loop missed more ticks at once than the monitor rides through.
    LoopStall {
        /// Time without a control tick, ms.
        missed_ms: f64,
    },
    /// Contact was lost while tracking and the contact-loss reaction (`[recovery]`) searched
    /// as far as it may without finding the surface.
    ContactLost {
        /// Distance from the last contact at which the search gave up, mm.
        searched_mm: f64,
    },
    /// While tracking, the normal force vanished at once: the unfiltered reading fell below a
    /// set share of the reading two ticks before (or of the force its trend gives) and stayed
    /// there for the set time, the way it does when the workpiece goes from under the tool (a
    /// surface turning away at a corner lets the force go over tens of milliseconds). Stops
    /// before the force integral throws the tool into the space where the surface was
    /// ([`crate::safety::VanishWatch`]).
    ForceVanished {
        /// The normal force reading before the fall, N.
        from_n: f64,
        /// The unfiltered normal force when the stop came, N.
        to_n: f64,
        /// How long it had stayed down, ms.
        ms: f64,
    },
}

/// A sensor the monitor watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    /// The wrist force/torque sensor.
    Force,
    /// A joint's encoder: 1 (shoulder) or 2 (elbow).
    Encoder(u8),
}

impl core::fmt::Display for Sensor {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Force => write!(f, "force sensor"),
            Self::Encoder(joint) => write!(f, "encoder {joint}"),
        }
    }
}

/// The machine-readable kind of a [`StopReason`]: what targets, tests, files and the window
/// match on, never the human message. Its [`StopKind::name`] is the `stop_kind` of
/// `contourlab run --json`, the run events and Rerun; its [`StopKind::code`] the CSV's
/// `stop_code` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopKind {
    /// [`StopReason::EndOfContour`].
    EndOfContour,
    /// [`StopReason::Operator`].
    UserStop,
    /// [`StopReason::Emergency`].
    EmergencyStop,
    /// [`StopReason::VelocityLimit`].
    VelocityLimit,
    /// [`StopReason::NonFinite`].
    NonFinite,
    /// [`StopReason::Workspace`].
    Workspace,
    /// [`StopReason::Singular`].
    Singularity,
    /// [`StopReason::NoContact`].
    NoContact,
    /// [`StopReason::Unreachable`].
    Unreachable,
    /// [`StopReason::SensorStale`] of the force sensor.
    SensorForceStale,
    /// [`StopReason::SensorStale`] of an encoder.
    SensorEncoderStale,
    /// [`StopReason::EncoderJump`].
    SensorEncoderJump,
    /// [`StopReason::ForceSaturated`].
    SensorForceSaturated,
    /// [`StopReason::ForceImplausible`].
    SensorForceImplausible,
    /// [`StopReason::DriveFault`].
    DriveNotReady,
    /// [`StopReason::LoopStall`].
    LoopStalled,
    /// [`StopReason::ContactLost`].
    ContactLost,
    /// [`StopReason::ForceVanished`].
    ForceVanished,
}

impl StopKind {
    /// Every kind, in the order of their codes (1 to 18).
    pub const ALL: [Self; 18] = [
        Self::EndOfContour,
        Self::UserStop,
        Self::EmergencyStop,
        Self::VelocityLimit,
        Self::NonFinite,
        Self::Workspace,
        Self::Singularity,
        Self::NoContact,
        Self::Unreachable,
        Self::SensorForceStale,
        Self::SensorEncoderStale,
        Self::SensorEncoderJump,
        Self::SensorForceSaturated,
        Self::SensorForceImplausible,
        Self::DriveNotReady,
        Self::LoopStalled,
        Self::ContactLost,
        Self::ForceVanished,
    ];

    /// The stable name, snake case (`velocity_limit`).
    pub fn name(self) -> &'static str {
        match self {
            Self::EndOfContour => "end_of_contour",
            Self::UserStop => "user_stop",
            Self::EmergencyStop => "emergency_stop",
            Self::VelocityLimit => "velocity_limit",
            Self::NonFinite => "non_finite",
            Self::Workspace => "workspace",
            Self::Singularity => "singularity",
            Self::NoContact => "no_contact",
            Self::Unreachable => "unreachable",
            Self::SensorForceStale => "sensor_force_stale",
            Self::SensorEncoderStale => "sensor_encoder_stale",
            Self::SensorEncoderJump => "sensor_encoder_jump",
            Self::SensorForceSaturated => "sensor_force_saturated",
            Self::SensorForceImplausible => "sensor_force_implausible",
            Self::DriveNotReady => "drive_not_ready",
            Self::LoopStalled => "loop_stalled",
            Self::ContactLost => "contact_lost",
            Self::ForceVanished => "force_vanished",
        }
    }

    /// The kind of a name (`None` for an unknown one).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The CSV's `stop_code`: 1 to 18 in [`StopKind::ALL`] order (0 is "not stopped").
    pub fn code(self) -> u8 {
        self as u8 + 1
    }

    /// Whether the stop is a fault the controller detected (not the contour's end, not the
    /// operator).
    pub fn is_fault(self) -> bool {
        !matches!(
            self,
            Self::EndOfContour | Self::UserStop | Self::EmergencyStop
        )
    }

    /// Whether the stop switches the drives off instead of braking: the emergency stop, and a
    /// stale encoder (braking needs the joint velocity the encoders no longer give).
    pub fn drives_off(self) -> bool {
        matches!(self, Self::EmergencyStop | Self::SensorEncoderStale)
    }
}

impl StopReason {
    /// The machine-readable kind.
    pub fn kind(&self) -> StopKind {
        match self {
            Self::EndOfContour => StopKind::EndOfContour,
            Self::Operator => StopKind::UserStop,
            Self::Emergency => StopKind::EmergencyStop,
            Self::VelocityLimit { .. } => StopKind::VelocityLimit,
            Self::NonFinite { .. } => StopKind::NonFinite,
            Self::Workspace { .. } => StopKind::Workspace,
            Self::Singular => StopKind::Singularity,
            Self::NoContact => StopKind::NoContact,
            Self::Unreachable => StopKind::Unreachable,
            Self::SensorStale {
                sensor: Sensor::Force,
                ..
            } => StopKind::SensorForceStale,
            Self::SensorStale {
                sensor: Sensor::Encoder(_),
                ..
            } => StopKind::SensorEncoderStale,
            Self::EncoderJump { .. } => StopKind::SensorEncoderJump,
            Self::ForceSaturated { .. } => StopKind::SensorForceSaturated,
            Self::ForceImplausible { .. } => StopKind::SensorForceImplausible,
            Self::DriveFault { .. } => StopKind::DriveNotReady,
            Self::LoopStall { .. } => StopKind::LoopStalled,
            Self::ContactLost { .. } => StopKind::ContactLost,
            Self::ForceVanished { .. } => StopKind::ForceVanished,
        }
    }

    /// Whether the stop is a fault the controller detected (not the contour's end, not the
    /// operator).
    pub fn is_fault(&self) -> bool {
        self.kind().is_fault()
    }

    /// Whether the stop switches the drives off instead of braking ([`StopKind::drives_off`]).
    pub fn drives_off(&self) -> bool {
        self.kind().drives_off()
    }
}

impl core::fmt::Display for StopReason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::VelocityLimit {
                speed_mm_s,
                limit_mm_s,
            } => write!(
                f,
                "velocity limit: tip speed {speed_mm_s:.1} mm/s exceeded {limit_mm_s:.1} mm/s"
            ),
            Self::NonFinite { what } => write!(f, "non-finite value in {what}"),
            Self::Workspace { radius_mm } => {
                write!(f, "workspace limit: tip {radius_mm:.1} mm from the base")
            }
            Self::Singular => write!(f, "kinematic singularity"),
            Self::NoContact => write!(f, "approach ended without contact"),
            Self::Unreachable => write!(f, "start pose out of reach"),
            Self::ContactLost { searched_mm } => write!(
                f,
                "contact lost: no surface found in {searched_mm:.1} mm of search"
            ),
            Self::ForceVanished { from_n, to_n, ms } => write!(
                f,
                "force vanished: the normal force fell from {from_n:.1} N to {to_n:.1} N and \
                 stayed down {ms:.0} ms (the workpiece is gone from under the tool)"
            ),
            Self::SensorStale { sensor, ms } => {
                write!(f, "{sensor} stale: no new reading for {ms:.0} ms")
            }
            Self::EncoderJump { joint, jump_deg } => {
                write!(f, "encoder {joint} jumped {jump_deg:.2} deg in one tick")
            }
            Self::ForceSaturated { range_n } => {
                write!(f, "force sensor saturated at its {range_n:.0} N range")
            }
            Self::ForceImplausible { jump_n } => write!(
                f,
                "force sensor implausible: readings {jump_n:.0} N from the last accepted one"
            ),
            Self::DriveFault { joint } => write!(f, "drive {joint} not ready: no torque"),
            Self::LoopStall { missed_ms } => {
                write!(f, "control loop stalled: {missed_ms:.0} ms without a tick")
            }
            Self::Operator => write!(f, "stopped by operator"),
            Self::Emergency => write!(f, "emergency stop: drives off"),
            Self::EndOfContour => write!(f, "end of contour reached"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stop_kinds_have_unique_names_and_codes_in_order() {
        for (i, k) in StopKind::ALL.iter().enumerate() {
            assert_eq!(usize::from(k.code()), i + 1, "{k:?}");
            assert_eq!(StopKind::from_name(k.name()), Some(*k));
            assert!(
                k.name()
                    .bytes()
                    .all(|b| b.is_ascii_lowercase() || b == b'_')
            );
        }
        assert_eq!(StopKind::from_name("velocity limit"), None);
    }

    #[test]
    fn a_stale_encoder_turns_the_drives_off_a_stale_force_sensor_brakes() {
        let encoder = StopReason::SensorStale {
            sensor: Sensor::Encoder(2),
            ms: 6.0,
        };
        let force = StopReason::SensorStale {
            sensor: Sensor::Force,
            ms: 6.0,
        };
        assert!(encoder.drives_off() && !force.drives_off());
        assert_eq!(
            encoder.to_string(),
            "encoder 2 stale: no new reading for 6 ms"
        );
        assert_eq!(force.kind().name(), "sensor_force_stale");
        assert!(StopReason::Emergency.drives_off() && !StopReason::Operator.drives_off());
    }
}
