//! The two plain structs where controller and rig meet.

/// A planar vector (SI units), `nalgebra::Vector2<f64>`.
pub type Vec2 = nalgebra::Vector2<f64>;

/// What the rig's sensors report at one control tick. The controller never sees more.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorReadings {
    /// Joint angles from the encoders, quantised to their resolution, rad.
    pub q_rad: [f64; 2],
    /// Raw wrist force-sensor reading in the base frame (bias and noise included), N.
    pub force_n: [f64; 2],
    /// Sample counter of the force sensor's interface: one more for every new reading (as the
    /// sequence number of a networked force/torque sensor). A counter that stands still means
    /// the sensor stopped updating; one that advances by more than one means the controller
    /// missed ticks.
    pub force_sample: u32,
    /// Sample counters of the two encoder channels, as `force_sample`.
    pub encoder_sample: [u32; 2],
    /// The two motor drives' ready signals: false when an amplifier faults or loses its motor
    /// (the drive then gives no torque).
    pub drive_ready: [bool; 2],
}

impl SensorReadings {
    /// Readings of sample number `sample` on every channel, both drives ready.
    pub fn new(q_rad: [f64; 2], force_n: [f64; 2], sample: u32) -> Self {
        Self {
            q_rad,
            force_n,
            force_sample: sample,
            encoder_sample: [sample; 2],
            drive_ready: [true; 2],
        }
    }
}

/// What the motor drives receive: the normalised command `u` of (3.1)-(3.2).
///
/// `u_i = 0.85 τ_i / τ_max,i`; the drives produce their full torque at `|u| = 0.85`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveCommand {
    /// Drive commands of shoulder and elbow, dimensionless, clamped to `[-0.85, 0.85]`.
    pub u: [f64; 2],
}

/// Torque capacity of the two direct-drive motors and the drive scaling of (3.1)-(3.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveLimits {
    /// Maximum torque of shoulder and elbow motors, N m (thesis: 200 and 45).
    pub torque_max_nm: [f64; 2],
    /// Drive command that produces the maximum torque (thesis: 0.85, i.e. 8.5 V at gain 10).
    pub u_at_max: f64,
}

impl Default for DriveLimits {
    fn default() -> Self {
        Self {
            torque_max_nm: [200.0, 45.0],
            u_at_max: 0.85,
        }
    }
}

impl DriveLimits {
    /// Drive command for a torque, (3.1)-(3.2), saturated at the motors' capacity.
    pub fn command_for(&self, tau_nm: [f64; 2]) -> DriveCommand {
        let mut u = [0.0; 2];
        for (i, ui) in u.iter_mut().enumerate() {
            let v = self.u_at_max * tau_nm[i] / self.torque_max_nm[i];
            *ui = if v.is_finite() {
                v.clamp(-self.u_at_max, self.u_at_max)
            } else {
                0.0
            };
        }
        DriveCommand { u }
    }

    /// Torque that a drive command produces (inverse of [`Self::command_for`]).
    pub fn torque_for(&self, cmd: &DriveCommand) -> [f64; 2] {
        let mut tau = [0.0; 2];
        for (i, t) in tau.iter_mut().enumerate() {
            let u = cmd.u[i].clamp(-self.u_at_max, self.u_at_max);
            *t = u / self.u_at_max * self.torque_max_nm[i];
        }
        tau
    }
}
