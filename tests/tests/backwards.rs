//! The erratum of (2.46) (docs/thesis.md, "Errata"): with the whole update multiplied by
//! sgn(v_c), a run with v_c < 0 drives θ_n away from the force direction and the estimate flips
//! to the wrong side. With the sign on f_bias only, the thesis workpiece tracked backwards from
//! its far end behaves like the forward run: θ_n follows the true normal and the tool reaches the
//! contour's start.

use contourlab_tests::setup;
use control::{Phase, Vec2};

#[test]
fn the_contour_tracked_backwards_from_its_far_end() {
    let mut s = setup("table-3.2-p-dob", 1);
    s.params.velocity.v_c_mm_s = -3.0;
    // The fixture of the far end, derived as the thesis piece's is: start 25 mm off the edge
    // and 12 mm along it from the end, approach target 35 mm behind the edge.
    let c = &s.workpiece.contour;
    let at = c.length_m() - 0.012;
    let th = c.normal_angle_at(at);
    let n_in = Vec2::new(th.cos(), th.sin());
    let p = c.point_at(at);
    s.fixture.start_tip_m = p - n_in * 0.025;
    s.fixture.approach_target_m = p + n_in * 0.035;
    let mut worst_deg: f64 = 0.0;
    let mut lowest_s = f64::INFINITY;
    let out = s.run(
        200.0,
        || false,
        |x, _| {
            if x.tel.phase == Phase::Tracking && x.tel.estimator_updating && x.truth.contacts == 1 {
                let e = (x.tel.theta_n_rad - x.truth.normal_rad()).to_degrees();
                worst_deg = worst_deg.max(e.abs());
                lowest_s = lowest_s.min(x.truth.s_m);
            }
        },
    );
    let m = &out.metrics;
    assert_eq!(m.safety_stop, None, "{m:?}");
    assert!(
        m.end_reached,
        "start not reached; lowest arc length {lowest_s} m"
    );
    assert!(
        m.mean_tangent_velocity_mm_s < -2.7,
        "mean tangent velocity {}",
        m.mean_tangent_velocity_mm_s
    );
    // One wall in contact: the estimate stays near the true normal (the roughness tilts it by a
    // few degrees); a flipped estimate would be ~180° off.
    assert!(worst_deg < 30.0, "θ_n off the true normal by {worst_deg}°");
}
