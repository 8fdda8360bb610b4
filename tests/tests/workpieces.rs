//! Every shipped workpiece (`assets/workpieces/`, `contourlab workpieces`, and the SVG example)
//! is tracked to its end by the default Table 3.2 P+DOB preset with the shipped rig, on every
//! seed: no safety stop, near the commanded force and speed. An SVG and the TOML of the same
//! contour give the same run.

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
/// contact with a convex joint) and the normal estimate follows.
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
            if !(m.end_reached && m.safety_stop.is_none() && peak_force_n < 50.0) {
                failures.push(format!(
                    "step {angle} seed {seed}: end {} stop {:?} peak force {peak_force_n:.1} N",
                    m.end_reached, m.stop
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
