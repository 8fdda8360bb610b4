//! The free-motion part of a run: the joint move to the start pose and the straight approach
//! toward the workpiece, planned from the workpiece's fixture.

use crate::model::ArmModel;
use crate::phase::StopReason;
use crate::trajectory::Trapezoid;
use crate::types::Vec2;

/// Where a run starts and heads for, base frame, SI units. It comes with the workpiece (its
/// `[fixture]`), not with the controller's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fixture {
    /// Tool-tip position at the end of the joint move, m.
    pub start_tip_m: Vec2,
    /// Point the straight approach heads for (behind the edge), m.
    pub approach_target_m: Vec2,
    /// Elbow configuration of the start pose: +1 for q2 > 0.
    pub elbow_sign: f64,
}

/// Timing of the run sequence, SI units (from `SequenceParams`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequenceTiming {
    /// Time held still to capture the force-sensor bias, s.
    pub bias_secs: f64,
    /// Peak joint speed of the move to the start pose, rad/s.
    pub joint_speed_rad_s: f64,
    /// Joint acceleration of the move to the start pose, rad/s².
    pub joint_accel_rad_s2: f64,
    /// Time to settle at the start pose, s.
    pub settle_secs: f64,
    /// Speed of the approach, m/s.
    pub approach_speed_m_s: f64,
    /// Acceleration of the approach profile, m/s².
    pub approach_accel_m_s2: f64,
}

/// Seconds the approach may run past its profile's end before the run stops without contact.
pub const APPROACH_OVERRUN_SECS: f64 = 2.0;

/// A reference point of a profile: position, velocity, acceleration (joint or task space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Position (rad or m).
    pub pos: Vec2,
    /// Velocity.
    pub vel: Vec2,
    /// Acceleration.
    pub acc: Vec2,
}

/// The planned joint move and approach of the current run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sequencer {
    fixture: Fixture,
    move_q0: Vec2,
    move_dq: Vec2,
    move_profile: Trapezoid,
    approach_x0: Vec2,
    approach_dir: Vec2,
    approach_profile: Trapezoid,
}

impl Sequencer {
    /// A sequencer for this fixture, nothing planned yet.
    pub fn new(fixture: &Fixture) -> Self {
        Self {
            fixture: *fixture,
            move_q0: Vec2::zeros(),
            move_dq: Vec2::zeros(),
            move_profile: Trapezoid::new(0.0, 1.0, 1.0),
            approach_x0: Vec2::zeros(),
            approach_dir: Vec2::zeros(),
            approach_profile: Trapezoid::new(0.0, 1.0, 1.0),
        }
    }

    /// The fixture the run uses.
    pub fn fixture(&self) -> &Fixture {
        &self.fixture
    }

    /// Plans the joint move from `q` to the start pose: one normalised trapezoid for both
    /// joints, so that they arrive together. Fails if the start pose is out of reach.
    pub fn plan_move(
        &mut self,
        model: &ArmModel,
        q: &[f64; 2],
        timing: &SequenceTiming,
    ) -> Result<(), StopReason> {
        let goal = model
            .inverse_kinematics(&self.fixture.start_tip_m, self.fixture.elbow_sign)
            .ok_or(StopReason::Unreachable)?;
        self.move_q0 = Vec2::new(q[0], q[1]);
        let dq = Vec2::new(goal[0], goal[1]) - self.move_q0;
        let span = dq.x.abs().max(dq.y.abs()).max(1e-9);
        self.move_dq = dq / span;
        self.move_profile =
            Trapezoid::new(span, timing.joint_speed_rad_s, timing.joint_accel_rad_s2);
        Ok(())
    }

    /// The joint reference `t_secs` into the move.
    pub fn move_reference(&self, t_secs: f64) -> Reference {
        let p = self.move_profile.sample(t_secs);
        Reference {
            pos: self.move_q0 + self.move_dq * p.pos,
            vel: self.move_dq * p.vel,
            acc: self.move_dq * p.acc,
        }
    }

    /// Duration of the joint move, s.
    pub fn move_duration_secs(&self) -> f64 {
        self.move_profile.duration_secs()
    }

    /// The start pose the move ends at (held while settling), rad.
    pub fn start_pose(&self) -> Vec2 {
        self.move_q0 + self.move_dq * self.move_profile.sample(f64::INFINITY).pos
    }

    /// Plans the straight approach from the tip position `tip` toward the fixture's target.
    pub fn plan_approach(&mut self, tip: &Vec2, timing: &SequenceTiming) {
        let delta = self.fixture.approach_target_m - tip;
        let dist = delta.norm();
        self.approach_x0 = *tip;
        self.approach_dir = if dist > 0.0 {
            delta / dist
        } else {
            Vec2::zeros()
        };
        self.approach_profile =
            Trapezoid::new(dist, timing.approach_speed_m_s, timing.approach_accel_m_s2);
    }

    /// The task-space reference `t_secs` into the approach.
    pub fn approach_reference(&self, t_secs: f64) -> Reference {
        let p = self.approach_profile.sample(t_secs);
        Reference {
            pos: self.approach_x0 + self.approach_dir * p.pos,
            vel: self.approach_dir * p.vel,
            acc: self.approach_dir * p.acc,
        }
    }

    /// Whether an approach `t_secs` old has run out without finding the workpiece.
    pub fn approach_timed_out(&self, t_secs: f64) -> bool {
        t_secs > self.approach_profile.duration_secs() + APPROACH_OVERRUN_SECS
    }
}
