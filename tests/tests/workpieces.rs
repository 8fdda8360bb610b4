//! Every shipped workpiece (`assets/workpieces/`, `contourlab workpieces`, and the SVG example)
//! is tracked to its end by the default Table 3.2 P+DOB preset with the shipped rig, on every
//! seed: no safety stop, near the commanded force and speed, and the shape the controller
//! measured within 0.5 mm RMS of the true contour. An SVG and the TOML of the same contour give
//! the same run; the measured shape, written as a workpiece file, is one.

use control::ControllerParams;
use sim::{DEFAULT_PRESET, PlantParams, RunConfig, RunSetup, WORKPIECES, Workpiece};
use std::sync::Arc;

/// The shipped rig and the default Table 3.2 P+DOB preset.
fn lab() -> (PlantParams, ControllerParams) {
    let rig = PlantParams::shipped().expect("shipped rig");
    (
        rig,
        RunConfig::preset(DEFAULT_PRESET).expect("preset").params,
    )
}

/// The measured shape's RMS distance from the true contour a tracked piece may have, mm.
const SHAPE_RMS_GOAL_MM: f64 = 0.5;

/// Long enough for the longest shipped piece (350 mm at 3 mm/s plus the start sequence).
const DURATION_S: f64 = 200.0;

#[test]
fn every_shipped_workpiece_is_tracked_to_its_end() {
    let (rig, params) = lab();
    let (max, min) = rig.workpiece_reach_m();
    assert!(
        WORKPIECES.len() >= 6,
        "the thesis piece and at least five more"
    );
    let mut pieces = Vec::new();
    for (name, _) in WORKPIECES {
        let wp = Workpiece::shipped(name, max, min)
            .expect("listed")
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            Workpiece::library_summary(name).is_some_and(|s| s.len() > 20),
            "{name} says what it exercises"
        );
        pieces.push((name.to_string(), wp));
    }
    // The shipped SVG example, read as a user's file is.
    let svg = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/workpieces/bezier-edge.svg");
    let wp = Workpiece::load(&svg, max, min).unwrap_or_else(|e| panic!("{}", sim::report(&e)));
    pieces.push(("bezier-edge.svg".into(), wp));
    let mut failures = Vec::new();
    for (name, wp) in &pieces {
        for seed in contourlab_tests::SEEDS {
            let setup = RunSetup::new(params, rig, Arc::new(wp.clone()), seed);
            let m = setup.run(DURATION_S, || false, |_, _| {}).metrics;
            eprintln!(
                "{name} seed {seed}: shape error RMS {:.3} mm, max {:.3} mm",
                m.shape_error_rms_mm.unwrap_or(f64::NAN),
                m.shape_error_max_mm.unwrap_or(f64::NAN)
            );
            // The shape the controller measured, on a piece it tracked to the end (issue 28's
            // goal): at most 0.5 mm RMS from the true contour.
            if m.end_reached && m.shape_error_rms_mm.is_none_or(|e| e > SHAPE_RMS_GOAL_MM) {
                failures.push(format!(
                    "{name} seed {seed}: shape error RMS {:?} mm over {SHAPE_RMS_GOAL_MM}",
                    m.shape_error_rms_mm
                ));
            }
            let ok = m.end_reached
                && m.safety_stop.is_none()
                && (m.mean_normal_force_n - 10.0).abs() < 1.0
                && (m.mean_tangent_velocity_mm_s - 3.0).abs() < 0.3;
            if !ok {
                failures.push(format!(
                    "{name} seed {seed}: end {} stop {:?} force {:.2} N velocity {:.2} mm/s",
                    m.end_reached, m.stop, m.mean_normal_force_n, m.mean_tangent_velocity_mm_s
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The SVG path of a contour: SVG user units are mm, y flipped (`sim::Workpiece::from_svg`).
fn svg_of(wp: &Workpiece) -> String {
    use sim::Segment;
    let mm = |v: control::Vec2| (v.x * 1e3, -v.y * 1e3);
    let segs = wp.contour.segments();
    let (x0, y0) = mm(segs[0].point(0.0));
    let mut d = format!("M {x0} {y0}");
    for s in segs {
        let (x, y) = mm(s.point(1.0));
        match *s {
            Segment::Line { .. } => d.push_str(&format!(" L {x} {y}")),
            Segment::Arc {
                radius, sweep_rad, ..
            } => {
                let r = radius * 1e3;
                let large = u8::from(sweep_rad.abs() > core::f64::consts::PI);
                // y flipped: a clockwise arc of the base frame is SVG's positive-angle sweep.
                let sweep = u8::from(sweep_rad < 0.0);
                d.push_str(&format!(" A {r} {r} 0 {large} {sweep} {x} {y}"));
            }
        }
    }
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\"><title>{}</title><path d=\"{d}\"/></svg>",
        wp.name
    )
}

/// An SVG drawing of lines and circular arcs and the TOML file of the same contour give the
/// same contour and the same run (the wavy piece without its roughness, which SVG lacks).
#[test]
fn an_svg_and_the_toml_of_the_same_contour_give_the_same_run() {
    let (rig, params) = lab();
    let (max, min) = rig.workpiece_reach_m();
    let (_, text) = WORKPIECES.iter().find(|(n, _)| *n == "wavy").expect("wavy");
    let start = text.find("[roughness]").expect("roughness");
    let end = text.find("[[segment]]").expect("segments");
    let smooth = format!("{}{}", &text[..start], &text[end..]);
    let toml = Workpiece::from_toml("wavy-smooth.toml", &smooth, max, min).expect("toml");
    let svg = Workpiece::from_svg("wavy.svg", &svg_of(&toml), max, min).expect("svg");
    assert_eq!(svg.name, toml.name);
    assert_eq!(
        svg.fixture, toml.fixture,
        "both derived from the first segment"
    );
    let (a, b) = (toml.contour.segments(), svg.contour.segments());
    assert_eq!(a.len(), b.len());
    for (i, (sa, sb)) in a.iter().zip(b).enumerate() {
        for u in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let gap = (sa.point(u) - sb.point(u)).norm();
            assert!(gap < 1e-6, "segment {i} at {u}: {} mm apart", gap * 1e3);
        }
    }
    let run = |w: &Workpiece| {
        RunSetup::new(params, rig, Arc::new(w.clone()), 1).run(DURATION_S, || false, |_, _| {})
    };
    let (rt, rs) = (run(&toml), run(&svg));
    assert!(rt.metrics.end_reached && rs.metrics.end_reached);
    let (mt, ms) = (&rt.metrics, &rs.metrics);
    eprintln!(
        "ticks {} {}; force {} {}; velocity {} {}; rms v {} {}",
        rt.ticks,
        rs.ticks,
        mt.mean_normal_force_n,
        ms.mean_normal_force_n,
        mt.mean_tangent_velocity_mm_s,
        ms.mean_tangent_velocity_mm_s,
        mt.rms_velocity_error_mm_s,
        ms.rms_velocity_error_mm_s
    );
    assert!(
        rt.ticks.abs_diff(rs.ticks) <= 10,
        "{} vs {} ticks",
        rt.ticks,
        rs.ticks
    );
    assert!((mt.mean_normal_force_n - ms.mean_normal_force_n).abs() < 1e-3);
    assert!((mt.mean_tangent_velocity_mm_s - ms.mean_tangent_velocity_mm_s).abs() < 1e-3);
    assert!((mt.rms_velocity_error_mm_s - ms.rms_velocity_error_mm_s).abs() < 5e-3);
}

/// A step: a face along y = 470 mm travelled toward −x, then a sharp right (convex) turn by
/// `angle_deg` onto a 90 mm face.
fn step_toml(angle_deg: f64) -> String {
    let (cx, cy) = (40.0, 470.0);
    let a = angle_deg.to_radians();
    // Heading (−1, 0) turned clockwise by the angle.
    let (hx, hy) = (-a.cos(), a.sin());
    format!(
        "name = \"step {angle_deg}\"\n[[segment]]\nkind = \"line\"\nfrom_mm = [170.0, 470.0]\n\
         to_mm = [{cx}, {cy}]\n[[segment]]\nkind = \"line\"\nfrom_mm = [{cx}, {cy}]\n\
         to_mm = [{}, {}]\n",
        cx + 90.0 * hx,
        cy + 90.0 * hy
    )
}

/// Sharp outside corners of 30 to 150 degrees (the last a wedge of 30°) are tracked to the end
/// by the default preset on every seed: the tool pivots on the corner point (the plant's
/// contact with a convex joint) and the normal estimate follows; the measured shape within the
/// goal of the true one.
#[test]
fn sharp_outside_corners_of_30_to_150_degrees_are_tracked_to_the_end() {
    let (rig, params) = lab();
    let (max, min) = rig.workpiece_reach_m();
    let mut failures = Vec::new();
    for angle in [30.0, 60.0, 90.0, 120.0, 150.0] {
        let wp = Workpiece::from_toml("step.toml", &step_toml(angle), max, min)
            .unwrap_or_else(|e| panic!("step {angle}: {e}"));
        for seed in contourlab_tests::SEEDS {
            let mut peak_force_n: f64 = 0.0;
            let setup = RunSetup::new(params, rig, Arc::new(wp.clone()), seed);
            let m = setup
                .run(
                    DURATION_S,
                    || false,
                    |s, _| {
                        peak_force_n = peak_force_n.max(s.truth.contact_force_n.norm());
                    },
                )
                .metrics;
            eprintln!(
                "step {angle} seed {seed}: shape error RMS {:.3} mm, max {:.3} mm",
                m.shape_error_rms_mm.unwrap_or(f64::NAN),
                m.shape_error_max_mm.unwrap_or(f64::NAN)
            );
            let shape_ok = m.shape_error_rms_mm.is_some_and(|e| e <= SHAPE_RMS_GOAL_MM);
            if !(m.end_reached && m.safety_stop.is_none() && peak_force_n < 50.0 && shape_ok) {
                failures.push(format!(
                    "step {angle} seed {seed}: end {} stop {:?} peak force {peak_force_n:.1} N, \
                     shape error RMS {:?} mm",
                    m.end_reached, m.stop, m.shape_error_rms_mm
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The shape recovered from a run on the thesis piece, written as TOML and as SVG, loads as a
/// workpiece (validated as a user's file is), lies within the export's tolerance of the
/// recovered points, and is tracked to its end.
#[test]
fn the_measured_shape_written_as_a_workpiece_is_one() {
    let (rig, params) = lab();
    let (max, min) = rig.workpiece_reach_m();
    let wp = Workpiece::thesis().expect("thesis piece").clone();
    let truth = wp.contour.clone();
    let out =
        RunSetup::new(params, rig, Arc::new(wp.clone()), 1).run(DURATION_S, || false, |_, _| {});
    assert!(out.metrics.end_reached);
    let shape = &out.shape;
    let toml = shape
        .to_toml("recovered thesis piece", &wp.fixture, &["a test".into()])
        .expect("a shape to write");
    let svg = shape.to_svg("recovered thesis piece").expect("and as SVG");
    let from_toml = Workpiece::from_toml("recovered.toml", &toml, max, min)
        .unwrap_or_else(|e| panic!("{}", sim::report(&e)));
    from_toml
        .check_start_move("recovered.toml", &rig)
        .unwrap_or_else(|e| panic!("{}", sim::report(&e)));
    let from_svg = Workpiece::from_svg("recovered.svg", &svg, max, min)
        .unwrap_or_else(|e| panic!("{}", sim::report(&e)));
    assert_eq!(from_svg.name, "recovered thesis piece");
    for loaded in [&from_toml, &from_svg] {
        // Every written vertex on the path of the recovered points, within the export's
        // tolerance (Douglas-Peucker keeps points; a loop's cut is a crossing of two lines).
        let on_path = |p: control::Vec2| {
            shape
                .points_m
                .windows(2)
                .map(|w| {
                    let ab = w[1] - w[0];
                    let u = ((p - w[0]).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                    (p - (w[0] + ab * u)).norm()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let c = &loaded.contour;
        let worst = c
            .segments()
            .iter()
            .map(|s| on_path(s.point(0.0)).max(on_path(s.point(1.0))))
            .fold(0.0, f64::max);
        assert!(
            worst * 1e3 <= sim::shape::SHAPE_EXPORT_TOLERANCE_MM + 1e-6,
            "{} mm",
            worst * 1e3
        );
        // And the written contour within the goal of the truth (sampled every 0.5 mm of its
        // length).
        let n = (c.length_m() / 0.5e-3) as usize;
        let rms = ((0..=n)
            .map(|k| {
                truth
                    .closest_point(&c.point_at(c.length_m() * k as f64 / n as f64))
                    .2
                    .powi(2)
            })
            .sum::<f64>()
            / (n + 1) as f64)
            .sqrt();
        assert!(rms * 1e3 <= SHAPE_RMS_GOAL_MM, "{} mm", rms * 1e3);
    }
    assert!(
        from_toml.contour.segments().len() < shape.points_m.len() / 4,
        "thinned: {} lines of {} points",
        from_toml.contour.segments().len(),
        shape.points_m.len()
    );
    let again =
        RunSetup::new(params, rig, Arc::new(from_toml), 1).run(DURATION_S, || false, |_, _| {});
    assert!(
        again.metrics.end_reached && again.metrics.safety_stop.is_none(),
        "{:?}",
        again.metrics.stop
    );
}
