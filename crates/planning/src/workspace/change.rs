//! What a limit change does to the points of a task or a weld job: the task checks of
//! `limits`.

use arm::Arm;
use nalgebra::Vector3;

use toml_input::InputError;

use super::obstacles::Obstacles;
use super::reachable::{Orientation, reachable};
use crate::pick_place::Task;
use crate::weld::WeldJob;
use crate::weld::plan::{WeldOptions, seam_points};
use crate::weld::solve::{SolveSettings, solve};

/// A point of a job whose reachability a change flips.
#[derive(Debug, Clone, PartialEq)]
pub struct PointChange {
    /// What the point is: the object and which of its points, or the seam point.
    pub what: PointKind,
    /// The point (base frame \[m\]).
    pub point: Vector3<f64>,
    /// Whether it becomes reachable (otherwise it stops being reachable).
    pub becomes_reachable: bool,
}

impl std::fmt::Display for PointChange {
    /// `seam point at s = 12.0 mm (0.250, 0.000, 0.100) m stops being reachable`, or
    /// ``object `red` pick (…) m stops being reachable`` (an object's point that becomes
    /// reachable without its coordinates).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = self.point;
        let verdict = if self.becomes_reachable {
            "becomes reachable"
        } else {
            "stops being reachable"
        };
        match (&self.what, self.becomes_reachable) {
            (PointKind::Seam { s_m }, _) => write!(
                f,
                "seam point at s = {:.1} mm ({:.3}, {:.3}, {:.3}) m {verdict}",
                s_m * 1e3,
                p.x,
                p.y,
                p.z
            ),
            (PointKind::Object { object, point }, false) => write!(
                f,
                "object `{object}` {point} ({:.3}, {:.3}, {:.3}) m {verdict}",
                p.x, p.y, p.z
            ),
            (PointKind::Object { object, point }, true) => {
                write!(f, "object `{object}` {point} {verdict}")
            }
        }
    }
}

/// Which point of a job a [`PointChange`] is.
#[derive(Debug, Clone, PartialEq)]
pub enum PointKind {
    /// A pick-and-place object's point: the object's name and "pick", "place", "above
    /// pick" or "above place".
    Object {
        /// The object's name.
        object: String,
        /// Which of its points.
        point: &'static str,
    },
    /// A seam point at arc length `s_m` \[m\].
    Seam {
        /// The arc length.
        s_m: f64,
    },
}

/// The task's pick and place points, and the points above them at the clearance height
/// (plus the line tolerance), that stop or start being reachable with the gripper
/// vertical ([`Orientation::GripperDown`] with no tolerance, clear of `obstacles`) when
/// `before` becomes `after`.
pub fn task_changes(
    before: &Arm,
    after: &Arm,
    task: &Task,
    obstacles: &Obstacles,
) -> Vec<PointChange> {
    let z_t = task.clearance_height_m + task.motion.line_tolerance_m;
    let down = Orientation::GripperDown { tolerance_rad: 0.0 };
    let mut out = Vec::new();
    for o in &task.objects {
        for (what, p) in [
            ("pick", o.pick),
            ("place", o.place),
            ("above pick", [o.pick[0], o.pick[1], z_t]),
            ("above place", [o.place[0], o.place[1], z_t]),
        ] {
            let v = Vector3::from(p);
            let ok = |arm: &Arm| reachable(arm, obstacles, &v, down).is_some();
            let (b, a) = (ok(before), ok(after));
            if b != a {
                out.push(PointChange {
                    what: PointKind::Object {
                        object: o.name.clone(),
                        point: what,
                    },
                    point: v,
                    becomes_reachable: a,
                });
            }
        }
    }
    out
}

/// The seam points of a weld job (the planner's first points, at its initial spacing)
/// that stop or start being reachable by the weld solver's three stages when `before`
/// becomes `after`.
pub fn weld_changes(before: &Arm, after: &Arm, job: &WeldJob) -> Vec<PointChange> {
    let points = seam_points(job, WeldOptions::default().initial_spacing_m);
    let settings = SolveSettings {
        stick_out_m: job.stick_out_m,
        cone_rad: job.cone_rad,
        sweep_step_rad: job.sweep_step_rad,
    };
    let reach = |arm: &Arm| -> Vec<bool> {
        solve(arm, &points, &settings)
            .fitted
            .iter()
            .map(Option::is_some)
            .collect()
    };
    let (b, a) = (reach(before), reach(after));
    points
        .iter()
        .enumerate()
        .filter(|&(i, _)| b[i] != a[i])
        .map(|(i, p)| PointChange {
            what: PointKind::Seam { s_m: p.s_m },
            point: p.tip,
            becomes_reachable: a[i],
        })
        .collect()
}

/// The points of the job in `text` (from the file `file`) that `before` → `after` flips:
/// a weld job (a file with a `seam`) by [`weld_changes`], else a pick-and-place task by
/// [`task_changes`] among `obstacles`.
pub fn job_changes(
    before: &Arm,
    after: &Arm,
    text: &str,
    file: &str,
    obstacles: &Obstacles,
) -> Result<Vec<PointChange>, InputError> {
    Ok(if crate::weld::is_weld_job(text) {
        weld_changes(before, after, &WeldJob::from_toml_str(text, file)?)
    } else {
        task_changes(before, after, &Task::from_toml_str(text, file)?, obstacles)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_change_reads_as_the_limits_report_lists_it() {
        let seam = PointChange {
            what: PointKind::Seam { s_m: 0.0125 },
            point: Vector3::new(0.25, -0.0004, 0.1),
            becomes_reachable: false,
        };
        assert_eq!(
            seam.to_string(),
            "seam point at s = 12.5 mm (0.250, -0.000, 0.100) m stops being reachable"
        );
        let pick = |becomes_reachable| PointChange {
            what: PointKind::Object {
                object: "red".to_string(),
                point: "above pick",
            },
            point: Vector3::new(0.2, 0.05, 0.12),
            becomes_reachable,
        };
        assert_eq!(
            pick(false).to_string(),
            "object `red` above pick (0.200, 0.050, 0.120) m stops being reachable"
        );
        assert_eq!(
            pick(true).to_string(),
            "object `red` above pick becomes reachable"
        );
    }

    #[test]
    fn a_job_file_is_a_weld_when_it_has_a_seam_and_errors_are_located() {
        let arm = Arm::nominal();
        let none = Obstacles {
            mounting_plane: true,
            boxes: Vec::new(),
        };
        let task = include_str!("../../../../programs/stacking.toml");
        // The same arm: nothing flips.
        assert_eq!(
            job_changes(&arm, &arm, task, "stacking.toml", &none),
            Ok(Vec::new())
        );
        let weld = include_str!("../../../../programs/weld-line.toml");
        assert_eq!(
            job_changes(&arm, &arm, weld, "weld-line.toml", &none),
            Ok(Vec::new())
        );
        // A seam makes it a weld job: its own faults are reported.
        let Err(e) = job_changes(&arm, &arm, "seam = 3\n", "bad.toml", &none) else {
            panic!("a seam that is a number is refused");
        };
        assert_eq!(e.file, "bad.toml");
        let Err(e) = job_changes(&arm, &arm, "name = \"x\"\n", "task.toml", &none) else {
            panic!("a task without objects is refused");
        };
        assert_eq!(e.file, "task.toml");
    }
}
