//! The plant's tests: energy, stiction, encoders, and the accuracy and the events of the
//! midpoint step against substeps on a replay of recorded tracking commands.

use super::*;
use crate::Workpiece;
use crate::bench::{TrackingProbe, bench_setup};
use crate::rig_params::ContactGeometry;
use std::sync::OnceLock;

fn rig() -> PlantParams {
    PlantParams::shipped().unwrap()
}

fn contour() -> crate::Contour {
    Workpiece::thesis().unwrap().contour.clone()
}

fn frictionless() -> PlantParams {
    let mut p = rig();
    p.friction.static_nm = [0.0; 2];
    p.friction.coulomb_nm = [0.0; 2];
    p.friction.viscous_nm_s_rad = [0.0; 2];
    p
}

/// Without friction, contact and input, (2.2) conserves ½ q̇ᵀ D q̇; the shipped integrator
/// (here every tick one midpoint step: nothing happens within a tick of free motion) keeps it
/// within 0.1% over 2 s of fast free motion (Coriolis terms fully active).
#[test]
fn energy_is_conserved_without_friction_and_input() {
    let mut plant = Plant::new(frictionless(), contour(), 1e-3, 1);
    plant.set_state([-1.0, 1.5], [0.8, -1.2]); // tip far below the workpiece
    let e0 = plant.kinetic_energy_j();
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        plant.step(&DriveCommand::default());
        assert_eq!(plant.truth().contacts, 0);
        worst = worst.max((plant.kinetic_energy_j() - e0).abs() / e0);
    }
    assert!(worst < 1e-3, "relative energy drift {worst}");
    // And friction does take energy out (so the check above could fail).
    let mut rough = Plant::new(rig(), contour(), 1e-3, 1);
    rough.set_state([-1.0, 1.5], [0.8, -1.2]);
    for _ in 0..200 {
        rough.step(&DriveCommand::default());
    }
    assert!(rough.kinetic_energy_j() < 0.9 * e0);
}

/// The shipped rig's plant after `ticks` ticks at home with 0.8 of the shoulder's breakaway
/// torque, and the rig.
fn held_below_breakaway(ticks: usize) -> (Plant, PlantParams) {
    let p = rig();
    let mut plant = Plant::new(p, contour(), 1e-3, 1);
    let below = DriveLimits::default().command_for([0.8 * p.friction.static_nm[0], 0.0]);
    for _ in 0..ticks {
        plant.step(&below);
    }
    (plant, p)
}

/// Stiction holds the arm against torques below breakaway and lets go above it.
#[test]
fn stiction_must_be_broken_before_motion() {
    let (mut plant, p) = held_below_breakaway(500);
    assert_eq!(plant.truth().qd_rad_s[0], 0.0, "moved below breakaway");
    let above = DriveLimits::default().command_for([1.2 * p.friction.static_nm[0], 0.0]);
    for _ in 0..100 {
        plant.step(&above);
    }
    assert!(plant.truth().qd_rad_s[0] > 0.0, "did not break away");
}

#[test]
fn encoders_are_quantised_to_the_thesis_resolution() {
    let mut p = rig();
    p.sensor.encoder_noise_counts = 0.0;
    let mut plant = Plant::new(p, contour(), 1e-3, 1);
    plant.set_state([0.123456789, 1.0], [0.0; 2]);
    let r = plant.sense();
    let res = 2.0 * core::f64::consts::PI / 1_024_000.0;
    let counts = r.q_rad[0] / res;
    assert!((counts - counts.round()).abs() < 1e-6 && (r.q_rad[0] - 0.123456789).abs() < res);
}

/// 1 s of recorded tracking commands (the tool rolling along the rough first edge at
/// 3 mm/s), from 10 s into tracking on the bench's setup.
fn probe() -> &'static TrackingProbe {
    static PROBE: OnceLock<TrackingProbe> = OnceLock::new();
    PROBE.get_or_init(|| TrackingProbe::new(&bench_setup().unwrap(), 1000).unwrap())
}

/// The probe's commands replayed open loop from its state on rig `p`: the truth of each tick
/// and how the ticks were integrated.
fn replay(p: PlantParams) -> (Vec<PlantTruth>, IntegratorTicks) {
    let probe = probe();
    let start = *probe.rig.plant().truth();
    let mut plant = Plant::new(p, contour(), 1e-3, 1);
    plant.set_state(start.q_rad, start.qd_rad_s);
    let mut truths = Vec::with_capacity(probe.commands.len());
    for c in &probe.commands {
        plant.step(c);
        assert!(plant.truth().contacts > 0, "the replay left the workpiece");
        truths.push(*plant.truth());
    }
    (truths, plant.integrator_ticks())
}

/// The replay with `substeps` substeps, the geometry `geometry` and the integrator
/// `integrator`: the RMS distance of its path (m) and contact force (N) from a 64-substep
/// per-substep reference's, and how the ticks were integrated.
fn replay_error(
    substeps: u32,
    geometry: ContactGeometry,
    integrator: Integrator,
) -> (f64, f64, IntegratorTicks) {
    replay_error_held(substeps, geometry, integrator, rig().contact_hold_m)
}

/// [`replay_error`] with the contact candidates held within `hold_m`
/// ([`PlantParams::contact_hold_m`]).
fn replay_error_held(
    substeps: u32,
    geometry: ContactGeometry,
    integrator: Integrator,
    hold_m: f64,
) -> (f64, f64, IntegratorTicks) {
    let on = |substeps, geometry, integrator| {
        let mut p = rig();
        p.substeps_per_tick = substeps;
        p.contact_geometry = geometry;
        p.integrator = integrator;
        p
    };
    static REFERENCE: OnceLock<Vec<PlantTruth>> = OnceLock::new();
    let reference = REFERENCE.get_or_init(|| {
        replay(on(
            64,
            ContactGeometry::PerSubstep,
            Integrator::SemiImplicitEuler,
        ))
        .0
    });
    let mut p = on(substeps, geometry, integrator);
    p.contact_hold_m = hold_m;
    let (truths, ticks) = replay(p);
    let (mut path, mut force) = (0.0, 0.0);
    for (a, b) in truths.iter().zip(reference) {
        path += (a.tip_m - b.tip_m).norm_squared();
        force += (a.contact_force_n - b.contact_force_n).norm_squared();
    }
    let n = truths.len() as f64;
    (sqrt(path / n), sqrt(force / n), ticks)
}

/// The contact geometry found once per tick and carried through the substeps to second
/// order, with the arm's terms of the tick's midpoint, is as accurate as finding both in
/// every substep: on the replay, the tool's path and contact force stay as close to the
/// reference either way; carried to first order only (the normal not turning with the
/// rough surface's slope) the path strays about four times as far, as far as with one
/// substep per tick.
#[test]
fn contact_geometry_per_tick_is_as_accurate_as_per_substep() {
    let euler = Integrator::SemiImplicitEuler;
    let (path_substep, force_substep, _) = replay_error(4, ContactGeometry::PerSubstep, euler);
    let (path_tick, force_tick, _) = replay_error(4, ContactGeometry::PerTick, euler);
    // The check can fail: the reference is not the thing compared (4 substeps err by tens
    // of micrometres from it).
    assert!(path_substep > 5e-6, "path error {path_substep:e} m");
    assert!(
        path_tick < 1.05 * path_substep && force_tick < 1.05 * force_substep,
        "per tick: {path_tick:e} m, {force_tick:e} N; per substep: {path_substep:e} m, \
         {force_substep:e} N"
    );
}

/// The midpoint step, second order, strays a tenth as far from the reference's path as
/// four semi-implicit Euler substeps (measured: 2.3 against 28.0 µm), with a contact-force
/// error 6% larger (0.0147 against 0.0139 N; the bound allows 10%): the force it reports
/// is the midpoint's, half a tick before the reference's, where the substeps' is a quarter
/// tick before it, so this measure is biased against it. It is kept in nearly every tick
/// of smooth tracking (999 of 1000). The two integrators are compared on the same contact
/// geometry, found in every tick (the hold is the next test's).
#[test]
fn the_midpoint_step_is_more_accurate_than_substeps_in_smooth_tracking() {
    let (path_euler, force_euler, euler_ticks) = replay_error_held(
        4,
        ContactGeometry::PerTick,
        Integrator::SemiImplicitEuler,
        0.0,
    );
    let (path_mid, force_mid, mid_ticks) =
        replay_error_held(4, ContactGeometry::PerTick, Integrator::Midpoint, 0.0);
    assert_eq!(euler_ticks.midpoint, 0);
    assert!(
        path_mid < 0.2 * path_euler && force_mid < 1.1 * force_euler,
        "midpoint: {path_mid:e} m, {force_mid:e} N; substeps: {path_euler:e} m, \
         {force_euler:e} N"
    );
    assert!(mid_ticks.midpoint >= 950, "{mid_ticks:?}");
}

/// Holding the contact candidates over ticks (the shipped `contact_hold_m`, 30 µm) keeps the
/// midpoint step's accuracy: on the replay its path strays 2.5 µm (RMS) from the reference,
/// 2.3 µm with the candidates found in every tick (the bound: 25% more), a tenth of four
/// substeps' 28.0 µm; its force error is the same within 1% (0.014739 against 0.014735 N).
/// The workpiece is asked in 92 of the 1000 ticks (the tool moves 3 µm a tick); the test asks
/// for fewer than 200. Carried as the candidates were within a tick before they were held
/// (the normal's turn to first order, the penetration's bend from the normal's turn), the
/// path strayed 22 µm with them held.
#[test]
fn held_contact_candidates_keep_the_midpoint_steps_accuracy() {
    let mid = Integrator::Midpoint;
    let hold = rig().contact_hold_m;
    assert!(hold > 0.0, "the shipped rig holds its candidates");
    let (path_each, force_each, each_ticks) =
        replay_error_held(4, ContactGeometry::PerTick, mid, 0.0);
    let (path_held, force_held, held_ticks) =
        replay_error_held(4, ContactGeometry::PerTick, mid, hold);
    let (path_euler, _, _) = replay_error_held(
        4,
        ContactGeometry::PerTick,
        Integrator::SemiImplicitEuler,
        0.0,
    );
    assert_eq!(each_ticks.contact_queries, 1000, "{each_ticks:?}");
    assert!(
        held_ticks.contact_queries < 200,
        "asked in {} of 1000 ticks",
        held_ticks.contact_queries
    );
    assert!(
        path_held < 1.25 * path_each
            && path_held < 0.2 * path_euler
            && force_held < 1.01 * force_each,
        "held: {path_held:e} m, {force_held:e} N; found every tick: {path_each:e} m, \
         {force_each:e} N; substeps {path_euler:e} m"
    );
}

/// A midpoint step turned down leaves nothing behind: with a tolerance no step meets, the
/// replay is the substeps' bit for bit.
#[test]
fn a_turned_down_midpoint_step_leaves_the_plant_as_it_was() {
    let run = |integrator, tol| {
        let mut p = rig();
        p.integrator = integrator;
        p.midpoint_tolerance_m_s = tol;
        replay(p)
    };
    let (euler, _) = run(Integrator::SemiImplicitEuler, 3e-5);
    let (refused, ticks) = run(Integrator::Midpoint, f64::MIN_POSITIVE);
    assert_eq!(ticks.midpoint, 0, "{ticks:?}");
    assert!(euler == refused, "a turned-down step changed the plant");
    // And with the shipped tolerance the steps are taken, so the comparison can differ.
    let (kept, ticks) = run(Integrator::Midpoint, 3e-5);
    assert!(ticks.midpoint >= 950 && kept != euler, "{ticks:?}");
}

/// The first contact of the approach starts within a tick taken in substeps: in the tick
/// where the truth first reports it, or (when it starts in the last quarter of a tick,
/// after the substep the truth reports) in the one before; the ticks of free flight
/// before it are midpoint steps.
#[test]
fn the_first_contact_is_taken_in_substeps() {
    let mut rig = crate::bench::bench_setup().unwrap().rig();
    let mut substep_ticks = Vec::new();
    let mut first = None;
    for k in 0..20_000 {
        let before = rig.plant().integrator_ticks().substeps;
        rig.step();
        substep_ticks.push(rig.plant().integrator_ticks().substeps > before);
        if rig.plant().truth().contacts > 0 {
            first = Some(k);
            break;
        }
    }
    let k = first.expect("the approach reaches the workpiece");
    assert!(
        substep_ticks[k] || substep_ticks[k - 1],
        "first contact at tick {k} in midpoint steps"
    );
    // The ticks of free flight just before are midpoint steps (all 30 before it, measured):
    // the substeps are there for the contact, not for the whole approach.
    assert!(
        substep_ticks[k - 11..k - 1].iter().all(|s| !s),
        "{:?}",
        &substep_ticks[k - 11..=k]
    );
}

/// Where a joint is in Karnopp's stick band, the tick is taken in substeps: at rest, and
/// held by stiction against a torque below breakaway, no tick is a midpoint step; once
/// the joint slides freely, the midpoint step takes over.
#[test]
fn stuck_joints_are_integrated_in_substeps() {
    let (mut plant, p) = held_below_breakaway(200);
    let held = plant.integrator_ticks();
    assert_eq!((held.midpoint, held.substeps), (0, 200));
    let above = DriveLimits::default()
        .command_for([3.0 * p.friction.static_nm[0], 3.0 * p.friction.static_nm[1]]);
    for _ in 0..200 {
        plant.step(&above);
    }
    let sliding = plant.integrator_ticks();
    assert!(sliding.midpoint > 150, "{sliding:?}");
}
