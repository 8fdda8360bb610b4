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
    /// Contact was lost while tracking and the contact-loss reaction (`[recovery]`) searched
    /// as far as it may without finding the surface.
    ContactLost {
        /// Distance from the last contact at which the search gave up, mm.
        searched_mm: f64,
    },
}

impl StopReason {
    /// Whether the stop is a fault the controller detected (not the contour's end, not the
    /// operator).
    pub fn is_fault(&self) -> bool {
        !matches!(self, Self::EndOfContour | Self::Operator | Self::Emergency)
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
            Self::Operator => write!(f, "stopped by operator"),
            Self::Emergency => write!(f, "emergency stop: drives off"),
            Self::EndOfContour => write!(f, "end of contour reached"),
        }
    }
}
