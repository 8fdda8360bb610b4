//! What the workspace view draws, computed once per frame for both the window and Rerun: arm,
//! joints, tool, contact point, estimated and true normals, velocity and force arrows, and the
//! traversed path. Millimetres in the base frame.

use crate::sample::Sample;
use crate::signals::{self, Row};
use crate::workpiece::Contour;
use control::{ArmModel, Phase};

/// Length of the normal arrows, mm.
pub const NORMAL_ARROW_MM: f64 = 30.0;
/// Velocity arrows: mm drawn per mm/s.
pub const VELOCITY_ARROW_MM_PER_MM_S: f64 = 5.0;
/// Force arrow: mm drawn per N.
pub const FORCE_ARROW_MM_PER_N: f64 = 2.0;
/// Ticks between two points of the traversed path (20 Hz at 1 kHz).
pub const PATH_EVERY_TICKS: u64 = 50;

/// An arrow: where it starts and the vector it draws, mm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Arrow {
    /// Start point, mm.
    pub origin: [f64; 2],
    /// Vector, mm.
    pub vector: [f64; 2],
}

impl Arrow {
    /// The end point, mm.
    pub fn tip(&self) -> [f64; 2] {
        [
            self.origin[0] + self.vector[0],
            self.origin[1] + self.vector[1],
        ]
    }
}

/// What is drawn while tracking: the contact and the vectors at it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactScene {
    /// Estimated contact point (tool centre plus radius along θ_n), mm.
    pub contact: [f64; 2],
    /// Estimated contact normal θ_n.
    pub normal_estimated: Arrow,
    /// True contact normal.
    pub normal_true: Arrow,
    /// Velocity reference v_ref (2.38).
    pub velocity_reference: Arrow,
    /// Measured tip velocity J q̇̂.
    pub velocity_measured: Arrow,
    /// Measured force F_m.
    pub force_measured: Arrow,
}

/// The workspace at one tick, from the controller's measurements (and the true normal).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scene {
    /// Base, elbow and tool centre, mm: the arm's links.
    pub arm: [[f64; 2]; 3],
    /// Tool radius, mm.
    pub tool_radius_mm: f64,
    /// Present while tracking.
    pub contact: Option<ContactScene>,
}

/// What a scene is drawn from: a tick's measurements (and its true normal), from a
/// [`Sample`] or from a row of the signal table.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SceneInputs {
    q1_rad: f64,
    tip_x_m: f64,
    tip_y_m: f64,
    tracking: bool,
    theta_n_rad: f64,
    true_normal_rad: f64,
    v_ref_x_m_s: f64,
    v_ref_y_m_s: f64,
    tip_vx_m_s: f64,
    tip_vy_m_s: f64,
    force_x_n: f64,
    force_y_n: f64,
}

impl SceneInputs {
    fn of(s: &Sample) -> Self {
        let t = &s.tel;
        Self {
            q1_rad: t.q1_rad,
            tip_x_m: t.tip_x_m,
            tip_y_m: t.tip_y_m,
            tracking: t.phase == Phase::Tracking,
            theta_n_rad: t.theta_n_rad,
            true_normal_rad: s.truth.normal_rad(),
            v_ref_x_m_s: t.v_ref_x_m_s,
            v_ref_y_m_s: t.v_ref_y_m_s,
            tip_vx_m_s: t.tip_vx_m_s,
            tip_vy_m_s: t.tip_vy_m_s,
            force_x_n: t.force_x_n,
            force_y_n: t.force_y_n,
        }
    }

    fn of_row(row: &Row) -> Self {
        let get =
            |name: &str| row[signals::index(name).expect("the scene's signals are in the table")];
        Self {
            q1_rad: get("q1_rad"),
            tip_x_m: get("tip_x_m"),
            tip_y_m: get("tip_y_m"),
            tracking: get("phase_code") == Phase::Tracking.code(),
            theta_n_rad: get("theta_n_rad"),
            true_normal_rad: get("true_normal_rad"),
            v_ref_x_m_s: get("v_ref_x_m_s"),
            v_ref_y_m_s: get("v_ref_y_m_s"),
            tip_vx_m_s: get("tip_vx_m_s"),
            tip_vy_m_s: get("tip_vy_m_s"),
            force_x_n: get("force_x_n"),
            force_y_n: get("force_y_n"),
        }
    }
}

impl Scene {
    /// The scene of tick `s` for an arm with link lengths of `arm` and a tool of
    /// `tool_radius_m`.
    pub fn of(s: &Sample, arm: &ArmModel, tool_radius_m: f64) -> Self {
        Self::of_inputs(&SceneInputs::of(s), arm, tool_radius_m)
    }

    /// The scene of a tick read back as a row of the signal table (an exported recording):
    /// the same as [`Scene::of`] on the tick the row came from.
    pub fn of_row(row: &Row, arm: &ArmModel, tool_radius_m: f64) -> Self {
        Self::of_inputs(&SceneInputs::of_row(row), arm, tool_radius_m)
    }

    fn of_inputs(t: &SceneInputs, arm: &ArmModel, tool_radius_m: f64) -> Self {
        let mm = |x: f64| x * 1e3;
        let elbow = [mm(arm.l1 * t.q1_rad.cos()), mm(arm.l1 * t.q1_rad.sin())];
        let tip = [mm(t.tip_x_m), mm(t.tip_y_m)];
        let r = mm(tool_radius_m);
        let contact = t.tracking.then(|| {
            let n = [t.theta_n_rad.cos(), t.theta_n_rad.sin()];
            let nt = [t.true_normal_rad.cos(), t.true_normal_rad.sin()];
            let c = crate::shape::estimated_contact_point(
                control::Vec2::new(t.tip_x_m, t.tip_y_m),
                t.theta_n_rad,
                tool_radius_m,
            );
            let contact = [mm(c.x), mm(c.y)];
            let k = VELOCITY_ARROW_MM_PER_MM_S * 1e3;
            let f = FORCE_ARROW_MM_PER_N;
            ContactScene {
                contact,
                normal_estimated: Arrow {
                    origin: contact,
                    vector: [NORMAL_ARROW_MM * n[0], NORMAL_ARROW_MM * n[1]],
                },
                normal_true: Arrow {
                    origin: contact,
                    vector: [NORMAL_ARROW_MM * nt[0], NORMAL_ARROW_MM * nt[1]],
                },
                velocity_reference: Arrow {
                    origin: tip,
                    vector: [k * t.v_ref_x_m_s, k * t.v_ref_y_m_s],
                },
                velocity_measured: Arrow {
                    origin: tip,
                    vector: [k * t.tip_vx_m_s, k * t.tip_vy_m_s],
                },
                force_measured: Arrow {
                    origin: contact,
                    vector: [f * t.force_x_n, f * t.force_y_n],
                },
            }
        });
        Self {
            arm: [[0.0, 0.0], elbow, tip],
            tool_radius_mm: r,
            contact,
        }
    }

    /// The tool centre, mm.
    pub fn tool_center(&self) -> [f64; 2] {
        self.arm[2]
    }

    /// The tool's outline as a closed polyline of `segments + 1` points, mm.
    pub fn tool_outline(&self, segments: usize) -> Vec<[f64; 2]> {
        let [cx, cy] = self.tool_center();
        let n = segments.max(3);
        (0..=n)
            .map(|k| {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                [
                    cx + self.tool_radius_mm * a.cos(),
                    cy + self.tool_radius_mm * a.sin(),
                ]
            })
            .collect()
    }
}

/// The workpiece's edge as a polyline, mm (600 points along the contour).
pub fn outline_mm(contour: &Contour) -> Vec<[f64; 2]> {
    let n = 600;
    (0..=n)
        .map(|k| contour.point_at(contour.length_m() * k as f64 / n as f64))
        .map(|p| [p.x * 1e3, p.y * 1e3])
        .collect()
}

/// The traversed tip path while tracking, one point every [`PATH_EVERY_TICKS`], whatever the
/// drawing rate. Readers take what is new since they last looked ([`PathTrace::since`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathTrace {
    points: Vec<[f64; 2]>,
}

impl PathTrace {
    /// An empty path.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes a tick; returns whether it added a point.
    pub fn push(&mut self, s: &Sample) -> bool {
        if s.tel.phase == Phase::Tracking && s.tick.is_multiple_of(PATH_EVERY_TICKS) {
            self.points.push([s.tel.tip_x_m * 1e3, s.tel.tip_y_m * 1e3]);
            true
        } else {
            false
        }
    }

    /// Every point so far, mm.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The points from index `from` on (what a reader that has seen `from` points lacks).
    pub fn since(&self, from: usize) -> &[[f64; 2]] {
        &self.points[from.min(self.points.len())..]
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Forgets the path (a new run).
    pub fn clear(&mut self) {
        self.points.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_of_the_table_draws_the_scene_its_tick_draws() {
        let mut s = Sample::default();
        let t = &mut s.tel;
        t.phase = Phase::Tracking;
        (t.q1_rad, t.tip_x_m, t.tip_y_m, t.theta_n_rad) = (0.7, 0.31, 0.22, 1.9);
        (t.v_ref_x_m_s, t.v_ref_y_m_s, t.tip_vx_m_s, t.tip_vy_m_s) = (0.003, -0.001, 0.0028, 0.0);
        (t.force_x_n, t.force_y_n) = (-4.0, 9.0);
        s.truth.normal_in = control::Vec2::new(-0.6, 0.8);
        let arm = ArmModel::default();
        let scene = Scene::of(&s, &arm, 0.011);
        assert!(scene.contact.is_some());
        assert_eq!(Scene::of_row(&signals::row(&s), &arm, 0.011), scene);
        s.tel.phase = Phase::Stopped;
        let stopped = Scene::of_row(&signals::row(&s), &arm, 0.011);
        assert_eq!((stopped.contact, stopped.arm), (None, scene.arm));
    }
}
