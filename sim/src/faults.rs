//! Faults injected on purpose, each modelled as the real part fails: the rig's sensors, drives,
//! workpiece and loop misbehave; the controller (its monitor, `control::monitor`) has to find
//! out from what it receives, as on a real rig. Nothing here tells the controller anything.
//!
//! A fault is written `KIND[:JOINT]@SECS[+DURATION]` (seconds after the run's start; without
//! a duration the kind's default: one reading for `force-spike`, 50 ms for `loop-stall`, the
//! rest of the run for the others). A [`FaultPlan`] holds up to [`MAX_FAULTS`], fixed size and
//! `Copy`, so that a plan or a fault can travel to the 1 kHz loop without allocating.

use crate::plant::Plant;
use crate::rig_params::SensorParams;
use crate::sample::CONTROL_DT_SECS;
use control::SensorReadings;
use core::fmt;
use core::str::FromStr;

/// Most faults a plan holds.
pub const MAX_FAULTS: usize = 16;

/// Counts an `encoder-jump` adds to the joint's reading (thousands of counts: 1.76 deg on the
/// shoulder's 1,024,000 counts per revolution, 2.75 deg on the elbow's 655,360).
pub const ENCODER_JUMP_COUNTS: f64 = 5000.0;

/// Size of one `force-spike` reading, N (its sign alternates tick by tick).
pub const FORCE_SPIKE_N: f64 = 500.0;

/// What fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// The wrist sensor stops updating: its reading and sample counter stay as they were.
    ForceDropout,
    /// One reading of ±500 N on x (a corrupted sample); with a duration, every reading in it.
    ForceSpike,
    /// The sensor's amplifier saturates: each axis reads its range, with the sign of the
    /// true reading.
    ForceSaturation,
    /// The readings are NaN (a broken sensor chain).
    ForceNan,
    /// A joint's encoder loses 5,000 counts at once; the offset stays.
    EncoderJump,
    /// A joint's encoder channel stops updating: reading and counter stay as they were.
    EncoderFreeze,
    /// One motor gives no torque; its drive drops its ready signal.
    DriveLoss,
    /// The workpiece is taken away (or its surface ends) for the duration.
    WorkpieceGone,
    /// The controller misses ticks while the plant runs on under the last drive command:
    /// headless, held commands; in the live loop, a real stall of the thread.
    LoopStall,
}

impl FaultKind {
    /// Every kind, in the order of docs/faults.md's table.
    pub const ALL: [Self; 9] = [
        Self::ForceDropout,
        Self::ForceSpike,
        Self::ForceSaturation,
        Self::ForceNan,
        Self::EncoderJump,
        Self::EncoderFreeze,
        Self::DriveLoss,
        Self::WorkpieceGone,
        Self::LoopStall,
    ];

    /// The name on the command line and in the window.
    pub fn name(self) -> &'static str {
        match self {
            Self::ForceDropout => "force-dropout",
            Self::ForceSpike => "force-spike",
            Self::ForceSaturation => "force-saturation",
            Self::ForceNan => "force-nan",
            Self::EncoderJump => "encoder-jump",
            Self::EncoderFreeze => "encoder-freeze",
            Self::DriveLoss => "drive-loss",
            Self::WorkpieceGone => "workpiece-gone",
            Self::LoopStall => "loop-stall",
        }
    }

    /// The kind of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether the kind acts on one joint (`KIND:JOINT`).
    pub fn has_joint(self) -> bool {
        matches!(
            self,
            Self::EncoderJump | Self::EncoderFreeze | Self::DriveLoss
        )
    }

    /// How long the fault lasts when no duration is given, s.
    pub fn default_duration_s(self) -> f64 {
        match self {
            Self::ForceSpike => 1e-3,
            Self::LoopStall => 0.05,
            _ => f64::INFINITY,
        }
    }

    /// Bit of the kind in [`crate::Sample::faults`].
    pub fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// One injected fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What fails.
    pub kind: FaultKind,
    /// When, seconds after the run's start.
    pub at_s: f64,
    /// For how long, s (infinite: the rest of the run).
    pub duration_s: f64,
    /// The joint, 1 (shoulder) or 2 (elbow), for the kinds that act on one.
    pub joint: u8,
}

impl Fault {
    /// A fault of `kind` at `at_s` with the kind's default duration, on joint 1.
    pub fn new(kind: FaultKind, at_s: f64) -> Self {
        Self {
            kind,
            at_s,
            duration_s: kind.default_duration_s(),
            joint: 1,
        }
    }

    /// The ticks after the start during which it acts, at control period `dt_secs`: from
    /// `at_s` rounded to a tick, for `duration_s` rounded to whole ticks (at least one).
    pub fn ticks(&self, dt_secs: f64) -> core::ops::Range<u64> {
        let from = (self.at_s / dt_secs).round() as u64;
        let len = if self.duration_s.is_finite() {
            ((self.duration_s / dt_secs).round() as u64).max(1)
        } else {
            u64::MAX - from
        };
        from..from.saturating_add(len)
    }

    /// Whether it acts at tick `k` after the start.
    pub fn active_at(&self, k: u64, dt_secs: f64) -> bool {
        self.ticks(dt_secs).contains(&k)
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.kind.name())?;
        if self.kind.has_joint() {
            write!(f, ":{}", self.joint)?;
        }
        write!(f, "@{}", self.at_s)?;
        if self.duration_s.is_finite() {
            write!(f, "+{}", self.duration_s)?;
        }
        Ok(())
    }
}

/// A fault written wrongly.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("fault '{text}': {why}")]
pub struct FaultParseError {
    /// What was written.
    pub text: String,
    /// What is wrong with it.
    pub why: String,
}

impl FromStr for Fault {
    type Err = FaultParseError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let err = |why: String| FaultParseError {
            text: text.to_owned(),
            why,
        };
        let kinds = || {
            FaultKind::ALL
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (head, when) = text.split_once('@').ok_or_else(|| {
            err("expected KIND[:JOINT]@SECS[+DURATION], e.g. force-spike@12".into())
        })?;
        let (name, joint) = match head.split_once(':') {
            Some((n, j)) => (n, Some(j)),
            None => (head, None),
        };
        let kind = FaultKind::from_name(name)
            .ok_or_else(|| err(format!("unknown kind '{name}' (kinds: {})", kinds())))?;
        let joint = match joint {
            None => 1,
            Some(_) if !kind.has_joint() => {
                return Err(err(format!(
                    "{name} acts on no joint; drop ':{}'",
                    joint.unwrap_or("")
                )));
            }
            Some("1") => 1,
            Some("2") => 2,
            Some(j) => {
                return Err(err(format!(
                    "joint '{j}' must be 1 (shoulder) or 2 (elbow)"
                )));
            }
        };
        let (at, duration) = match when.split_once('+') {
            Some((a, d)) => (a, Some(d)),
            None => (when, None),
        };
        let secs = |s: &str, what: &str| -> Result<f64, FaultParseError> {
            let v: f64 = s
                .trim_end_matches('s')
                .parse()
                .map_err(|_| err(format!("{what} '{s}' is not a number of seconds")))?;
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(err(format!("{what} '{s}' must be zero or more seconds")))
            }
        };
        let at_s = secs(at, "time")?;
        let duration_s = match duration {
            Some(d) => {
                let d = secs(d, "duration")?;
                if d == 0.0 {
                    return Err(err("duration must be more than zero".into()));
                }
                d
            }
            None => kind.default_duration_s(),
        };
        Ok(Self {
            kind,
            at_s,
            duration_s,
            joint,
        })
    }
}

/// Faults to inject, up to [`MAX_FAULTS`]; fixed size and `Copy`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultPlan {
    faults: [Option<Fault>; MAX_FAULTS],
}

/// A plan that is already full.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("at most {MAX_FAULTS} faults per run")]
pub struct FaultPlanFull;

impl FaultPlan {
    /// A plan of these faults.
    pub fn of(faults: &[Fault]) -> Result<Self, FaultPlanFull> {
        let mut plan = Self::default();
        for f in faults {
            plan.push(*f)?;
        }
        Ok(plan)
    }

    /// Adds a fault.
    pub fn push(&mut self, fault: Fault) -> Result<(), FaultPlanFull> {
        let slot = self
            .faults
            .iter_mut()
            .find(|f| f.is_none())
            .ok_or(FaultPlanFull)?;
        *slot = Some(fault);
        Ok(())
    }

    /// The faults, in the order added.
    pub fn iter(&self) -> impl Iterator<Item = &Fault> {
        self.faults.iter().flatten()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.faults.iter().all(Option::is_none)
    }
}

/// Applies a plan to the plant and the readings, tick by tick. Fixed size, no allocation.
#[derive(Clone, Copy, Debug, Default)]
pub struct FaultInjector {
    plan: FaultPlan,
    /// Whether each fault of the plan acted at the last tick.
    was_active: [bool; MAX_FAULTS],
    /// Whether each loop stall was handed to the live loop already.
    stall_taken: [bool; MAX_FAULTS],
    /// The readings delivered at the last tick (what a stopped sensor keeps reporting).
    held: Option<SensorReadings>,
    /// Offsets the encoder jumps left on each joint's reading, rad.
    jump_rad: [f64; 2],
    /// Kinds acting at the last tick, as [`FaultKind::bit`]s.
    active: u16,
    /// Ticks at which the readings were read.
    tick: u64,
    /// Which faults of the plan were injected live ([`FaultInjector::inject_live`]): a reset
    /// drops them.
    live: [bool; MAX_FAULTS],
    /// Which faults of the plan began or ended acting at the last tick, one bit per slot.
    changed: u16,
}

impl FaultInjector {
    /// An injector for a plan.
    pub fn new(plan: FaultPlan) -> Self {
        Self {
            plan,
            ..Self::default()
        }
    }

    /// The plan.
    pub fn plan(&self) -> &FaultPlan {
        &self.plan
    }

    /// Adds a fault to the plan, kept over resets (`--fault`).
    pub fn push(&mut self, fault: Fault) -> Result<(), FaultPlanFull> {
        self.plan.push(fault)
    }

    /// Adds a fault for this run only (the window's Faults panel): a reset drops it.
    pub fn inject_live(&mut self, fault: Fault) -> Result<(), FaultPlanFull> {
        self.plan.push(fault)?;
        if let Some(i) = self.plan.faults.iter().rposition(Option::is_some) {
            self.live[i] = true;
        }
        Ok(())
    }

    /// The planned faults again, nothing acted yet, the live ones dropped (after a reset).
    pub fn rearm(&mut self) {
        let mut plan = FaultPlan::default();
        for (f, live) in self.plan.faults.iter().zip(self.live) {
            if let Some(f) = f.filter(|_| !live) {
                // Cannot fail: fewer faults than before.
                let _ = plan.push(f);
            }
        }
        *self = Self::new(plan);
    }

    /// The same plan, the live faults kept, nothing acted yet: the injector of a run that
    /// starts now (the idle ticks before a Start leave no trace).
    pub fn restart(&mut self) {
        *self = Self {
            plan: self.plan,
            live: self.live,
            ..Self::default()
        };
    }

    /// The faults that began (`true`) or ended (`false`) acting at the last tick, in plan order.
    pub fn transitions(&self) -> impl Iterator<Item = (Fault, bool)> + '_ {
        // Most ticks nothing changed: then the plan is not walked at all.
        let changed = self.changed;
        let slots = if changed == 0 { 0 } else { MAX_FAULTS };
        self.plan.faults[..slots]
            .iter()
            .enumerate()
            .filter(move |(i, _)| changed & (1 << i) != 0)
            .filter_map(|(i, f)| f.map(|f| (f, self.was_active[i])))
    }

    /// Kinds acting at the last tick, as [`FaultKind::bit`]s.
    pub fn active(&self) -> u16 {
        self.active
    }

    fn each_active(&self, k: u64) -> impl Iterator<Item = &Fault> {
        self.plan
            .faults
            .iter()
            .flatten()
            .filter(move |f| f.active_at(k, CONTROL_DT_SECS))
    }

    /// What the world does at tick `k` after the start (`None`: not started, nothing acts):
    /// the workpiece taken away or put back, drives lost or back. Returns whether the loop
    /// stalls at this tick.
    pub fn world(&mut self, k: Option<u64>, plant: &mut Plant) -> bool {
        self.changed = 0;
        if self.plan.is_empty() {
            // Nothing planned: nothing acts, nothing ever acted (`was_active` all false).
            self.active = 0;
            return false;
        }
        let mut active = 0u16;
        let mut stalled = false;
        for i in 0..MAX_FAULTS {
            let Some(f) = self.plan.faults[i] else {
                continue;
            };
            let now = k.is_some_and(|k| f.active_at(k, CONTROL_DT_SECS));
            if now {
                active |= f.kind.bit();
            }
            let j = usize::from(f.joint.clamp(1, 2) - 1);
            if now != self.was_active[i] {
                match f.kind {
                    FaultKind::WorkpieceGone => plant.set_workpiece_present(!now),
                    FaultKind::DriveLoss => plant.set_drive_lost(j, now),
                    FaultKind::EncoderJump if now => {
                        let res = 2.0 * core::f64::consts::PI
                            / plant.params().sensor.encoder_counts_per_rev[j];
                        self.jump_rad[j] += ENCODER_JUMP_COUNTS * res;
                    }
                    _ => {}
                }
                self.was_active[i] = now;
                self.changed |= 1 << i;
            }
            stalled |= now && f.kind == FaultKind::LoopStall;
        }
        self.active = active;
        stalled
    }

    /// For the live loop: the ticks left of a loop stall acting at tick `k`, once (the loop
    /// then stalls for real and runs the plant on for those ticks).
    pub fn take_stall(&mut self, k: Option<u64>) -> u32 {
        let Some(k) = k else {
            return 0;
        };
        let mut ticks = 0;
        for i in 0..MAX_FAULTS {
            let Some(f) = self.plan.faults[i] else {
                continue;
            };
            if f.kind == FaultKind::LoopStall
                && f.active_at(k, CONTROL_DT_SECS)
                && !self.stall_taken[i]
            {
                self.stall_taken[i] = true;
                let left = f.ticks(CONTROL_DT_SECS).end - k;
                ticks = ticks.max(left.min(60_000) as u32);
            }
        }
        ticks
    }

    /// The readings as the failing sensors deliver them at tick `k` after the start.
    pub fn corrupt(&mut self, k: Option<u64>, r: &mut SensorReadings, sensor: &SensorParams) {
        self.tick += 1;
        for j in 0..2 {
            r.q_rad[j] += self.jump_rad[j];
        }
        if let Some(k) = k.filter(|_| !self.plan.is_empty()) {
            let held = self.held.unwrap_or(*r);
            let sign = if self.tick.is_multiple_of(2) {
                1.0
            } else {
                -1.0
            };
            for f in self.each_active(k) {
                let j = usize::from(f.joint.clamp(1, 2) - 1);
                match f.kind {
                    FaultKind::ForceDropout => {
                        r.force_n = held.force_n;
                        r.force_sample = held.force_sample;
                    }
                    FaultKind::ForceSpike => r.force_n[0] += sign * FORCE_SPIKE_N,
                    FaultKind::ForceSaturation => {
                        for v in &mut r.force_n {
                            *v = if *v < 0.0 {
                                -sensor.force_range_n
                            } else {
                                sensor.force_range_n
                            };
                        }
                    }
                    FaultKind::ForceNan => r.force_n = [f64::NAN; 2],
                    FaultKind::EncoderFreeze => {
                        r.q_rad[j] = held.q_rad[j];
                        r.encoder_sample[j] = held.encoder_sample[j];
                    }
                    FaultKind::EncoderJump
                    | FaultKind::DriveLoss
                    | FaultKind::WorkpieceGone
                    | FaultKind::LoopStall => {}
                }
            }
        }
        self.held = Some(*r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_and_print_back() {
        for text in [
            "force-spike@12",
            "encoder-jump:2@3.5",
            "loop-stall@1+0.2",
            "drive-loss:1@0+1.5",
            "workpiece-gone@20",
        ] {
            let f: Fault = text.parse().unwrap();
            let back: Fault = f.to_string().parse().unwrap();
            assert_eq!(f, back, "{text}");
        }
        let f: Fault = "force-dropout@2+0.003".parse().unwrap();
        assert_eq!(
            (f.kind, f.at_s, f.duration_s),
            (FaultKind::ForceDropout, 2.0, 0.003)
        );
        assert_eq!("loop-stall@1".parse::<Fault>().unwrap().duration_s, 0.05);
        assert!(
            "force-nan@1"
                .parse::<Fault>()
                .unwrap()
                .duration_s
                .is_infinite()
        );
        assert_eq!(
            "loop-stall@131.323".parse::<Fault>().unwrap().ticks(1e-3),
            131_323..131_373
        );
    }

    #[test]
    fn bad_faults_say_what_is_wrong() {
        for (text, says) in [
            ("force-spike", "expected KIND"),
            (
                "force-spiky@1",
                "unknown kind 'force-spiky' (kinds: force-dropout,",
            ),
            ("force-spike:2@1", "acts on no joint"),
            ("encoder-jump:3@1", "joint '3' must be 1"),
            ("force-nan@soon", "time 'soon' is not a number"),
            ("force-nan@-1", "must be zero or more"),
            ("loop-stall@1+0", "more than zero"),
        ] {
            let e = text.parse::<Fault>().unwrap_err().to_string();
            assert!(e.contains(says) && e.contains(text), "{text}: {e}");
        }
    }

    #[test]
    fn a_reset_keeps_the_plan_and_drops_live_faults() {
        let plan = FaultPlan::of(&[Fault::new(FaultKind::ForceNan, 1.0)]).unwrap();
        let mut inj = FaultInjector::new(plan);
        inj.inject_live(Fault::new(FaultKind::DriveLoss, 2.0))
            .unwrap();
        assert_eq!(inj.plan().iter().count(), 2);
        inj.rearm();
        let kinds: Vec<_> = inj.plan().iter().map(|f| f.kind).collect();
        assert_eq!(kinds, vec![FaultKind::ForceNan]);
    }

    #[test]
    fn a_plan_holds_sixteen() {
        let f = Fault::new(FaultKind::ForceSpike, 1.0);
        assert!(FaultPlan::of(&[f; MAX_FAULTS]).is_ok());
        assert_eq!(FaultPlan::of(&[f; MAX_FAULTS + 1]), Err(FaultPlanFull));
    }
}
