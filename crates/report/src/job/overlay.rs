//! What the animation draws beside the arm for a job: a task's objects and their
//! targets, or a weld's seam and wire.

use nalgebra::Vector3;
use planning::pick_place::Task;
use planning::weld::WeldJob;

use crate::animation::{CarriedObject, Overlay};

/// The seam of a weld job (sampled every millimetre) and its wire.
pub fn weld_overlay(job: &WeldJob) -> Overlay {
    let n = ((job.seam.length() / 0.001).ceil() as usize).max(2);
    Overlay {
        seam: Some(
            (0..=n)
                .map(|k| job.seam.point(job.seam.length() * k as f64 / n as f64))
                .collect(),
        ),
        wire_stick_out_m: Some(job.stick_out_m),
        ..Overlay::default()
    }
}

/// The objects of a pick-and-place task, each a cube of its width at its pick point, with
/// its place point as its target.
pub fn task_overlay(task: &Task) -> Overlay {
    Overlay {
        objects: task
            .objects
            .iter()
            .map(|o| CarriedObject {
                size_m: o.width_m,
                start: Vector3::from(o.pick),
                target: Some(Vector3::from(o.place)),
            })
            .collect(),
        ..Overlay::default()
    }
}
