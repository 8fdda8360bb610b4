//! The supervisor's unit tests.

use super::*;

fn fixture() -> Fixture {
    Fixture {
        start_tip_m: Vec2::new(0.0, 0.45),
        approach_target_m: Vec2::new(0.0, 0.52),
        elbow_sign: 1.0,
    }
}

fn supervisor(params: &ControllerParams) -> Supervisor {
    Supervisor::new(
        params,
        &fixture(),
        ArmModel::default(),
        DriveLimits::default(),
        1e-3,
    )
}

/// Whatever the readings (NaN, infinities, huge or tiny values), a step returns finite drive
/// commands within the drives' range, and a non-finite reading stops the run with a reason.
#[test]
fn no_panic_and_finite_commands_on_any_input() {
    let mut params = ControllerParams::default();
    params.sequence.bias_secs = 0.002;
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        0.0,
        1e-300,
        3.0,
    ];
    let mut k = 0usize;
    for start in 0..4 {
        let mut sup = supervisor(&params);
        sup.start();
        for i in 0..400u32 {
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let pick = |j: usize| specials[(k >> (8 * j)) % specials.len()];
            let r = if i < 100 * start {
                SensorReadings::new([0.5, 2.0], [0.1, 0.2], i)
            } else {
                SensorReadings::new([pick(1), pick(2)], [pick(3), pick(4)], i)
            };
            let t = sup.step(&r);
            assert!(t.command.u.iter().all(|u| u.is_finite() && u.abs() <= 0.85));
        }
        assert_eq!(sup.phase(), Phase::Stopped);
        assert!(sup.stop_reason().is_some_and(|s| s.is_fault()));
    }
}

#[test]
fn idle_supervisor_sends_nothing() {
    let mut sup = supervisor(&ControllerParams::default());
    let t = sup.step(&SensorReadings::new([0.5, 2.0], [1.0, 1.0], 1));
    assert_eq!(t.command, DriveCommand::default());
    assert_eq!(t.phase, Phase::Idle);
}

/// The end of the contour and the operator end a run without a fault, and the first reason
/// stays: a later stop does not overwrite it.
#[test]
fn the_first_stop_reason_is_kept() {
    let mut sup = supervisor(&ControllerParams::default());
    sup.start();
    sup.finish();
    sup.stop();
    assert_eq!(sup.stop_reason(), Some(StopReason::EndOfContour));
    assert!(!StopReason::EndOfContour.is_fault() && !StopReason::Operator.is_fault());
    let still = SensorReadings::new([0.5, 2.0], [0.0, 0.0], 1);
    let t = sup.step(&still);
    assert_eq!(
        (t.phase, t.stop),
        (Phase::Stopped, Some(StopReason::EndOfContour))
    );
}

/// A stopped arm is braked while it moves, goes quiet once at rest (zero torque, not a brake
/// humming on the estimate's noise), and is braked again when something moves it.
#[test]
fn a_stopped_arm_goes_quiet_at_rest_and_is_braked_again_when_moved() {
    let mut sup = supervisor(&ControllerParams::default());
    sup.start();
    let q0 = [0.5, 2.0];
    let mut tick = 0u32;
    let mut step = |sup: &mut Supervisor, q: [f64; 2]| {
        tick += 1;
        sup.step(&SensorReadings::new(q, [0.0, 0.0], tick))
    };
    for _ in 0..20 {
        step(&mut sup, q0);
    }
    sup.finish();
    // At rest from the first stopped tick, the encoders jittering by a microradian: the brake
    // acts on the estimate's noise for HOLD_TICKS, then lets go.
    let mut torques = Vec::new();
    for k in 0..HOLD_TICKS + 50 {
        let jitter = if k % 3 == 0 { 1e-6 } else { 0.0 };
        let t = step(&mut sup, [q0[0] + jitter, q0[1] - jitter]);
        torques.push((t.tau1_nm, t.tau2_nm));
    }
    assert!(sup.resting());
    let hold = HOLD_TICKS as usize - 1;
    assert!(
        torques[10..hold].iter().all(|&t| t != (0.0, 0.0)),
        "the brake hums on the noise"
    );
    assert!(torques[hold..].iter().all(|&t| t == (0.0, 0.0)));
    // Pushed: joint 1 turning at 0.05 rad/s (about 20 mm/s at the tip). Once the estimate is
    // past the release speed the brake acts against the motion.
    let mut q = q0;
    let mut braked = None;
    for k in 0..500 {
        q[0] += 0.05e-3;
        let t = step(&mut sup, q);
        if t.tau1_nm < 0.0 {
            braked = Some(k);
            break;
        }
    }
    assert!(braked.is_some(), "never braked again");
    assert!(!sup.resting());
}
