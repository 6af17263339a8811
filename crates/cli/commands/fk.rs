//! `pioneer-arm fk`: joint frames and the tool frame of one configuration.

use std::io::Write;

use arm::{Arm, JOINT_COUNT, Joint, JointAngles};
use nalgebra::Isometry3;
use serde::Serialize;

use crate::Outcome;
use crate::args::FkArgs;
use crate::error::CliError;
use crate::parse;
use crate::table::{Table, f};

#[derive(Serialize)]
struct FrameJson {
    name: &'static str,
    origin_m: [f64; 3],
    /// Rotation matrix, row by row (columns are the frame's axes in the base frame).
    rotation: [[f64; 3]; 3],
}

#[derive(Serialize)]
struct JointJson {
    joint: Joint,
    q_rad: f64,
    tick: u8,
    limits_rad: [f64; 2],
    /// Distance outside the limits \[rad\], 0 inside.
    outside_limits_rad: f64,
}

#[derive(Serialize)]
struct FkJson<'a> {
    arm: &'a str,
    joints: Vec<JointJson>,
    frames: Vec<FrameJson>,
    tool_point_m: [f64; 3],
    approach: [f64; 3],
}

fn frame_json(name: &'static str, iso: &Isometry3<f64>) -> FrameJson {
    let p = iso.translation.vector;
    let r = iso.rotation.to_rotation_matrix();
    let m = r.matrix();
    FrameJson {
        name,
        origin_m: [p.x, p.y, p.z],
        rotation: std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])),
    }
}

pub(crate) fn run(
    arm: &Arm,
    a: &FkArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let (q, ticks): (JointAngles, [u8; JOINT_COUNT]) = if a.ticks {
        let t = parse::ticks::<JOINT_COUNT>("--joints", &a.joints)?;
        (arm.angles_from_ticks(&t), t)
    } else {
        let mut v = parse::numbers::<JOINT_COUNT>("--joints", &a.joints)?;
        // Joint angles within a turn either way (the servos reach about ±100°).
        if a.deg {
            v = parse::within("--joints", v, 360.0, "deg")?.map(f64::to_radians);
        } else {
            v = parse::within("--joints", v, std::f64::consts::TAU, "rad")?;
        }
        (v, arm.nearest_ticks(&v))
    };
    let frames = arm.frames(&q);
    let named = [
        ("shoulder", &frames.base_t_shoulder),
        ("elbow", &frames.base_t_elbow),
        ("wrist_roll", &frames.base_t_wrist_roll),
        ("wrist_pitch", &frames.base_t_wrist_pitch),
        ("tool", &frames.base_t_tool),
    ];
    let tool = frames.base_t_tool;
    let p = tool.translation.vector;
    let z_t = tool.rotation * nalgebra::Vector3::z();
    let joints: Vec<JointJson> = Joint::ALL
        .iter()
        .map(|&j| {
            let (lo, hi) = arm.limits(j);
            let v = q[j.index()];
            JointJson {
                joint: j,
                q_rad: v,
                tick: ticks[j.index()],
                limits_rad: [lo, hi],
                outside_limits_rad: (lo - v).max(v - hi).max(0.0),
            }
        })
        .collect();
    if json {
        let doc = FkJson {
            arm: &arm.name,
            joints,
            frames: named.iter().map(|(n, iso)| frame_json(n, iso)).collect(),
            tool_point_m: [p.x, p.y, p.z],
            approach: [z_t.x, z_t.y, z_t.z],
        };
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(Outcome::Success);
    }
    writeln!(out, "arm: {}", arm.name)?;
    let mut t = Table::new([
        "joint",
        "q [deg]",
        "q [rad]",
        "tick",
        "limits [deg]",
        "note",
    ]);
    for j in &joints {
        let note = if j.outside_limits_rad > 0.0 {
            format!(
                "outside limits by {:.3} deg",
                j.outside_limits_rad.to_degrees()
            )
        } else {
            String::new()
        };
        t.row([
            j.joint.to_string(),
            f(j.q_rad.to_degrees(), 3),
            f(j.q_rad, 6),
            j.tick.to_string(),
            format!(
                "[{:.1}, {:.1}]",
                j.limits_rad[0].to_degrees(),
                j.limits_rad[1].to_degrees()
            ),
            note,
        ]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let mut t = Table::new(["frame", "x [m]", "y [m]", "z [m]"]);
    for (name, iso) in named {
        let o = iso.translation.vector;
        t.row([name.to_string(), f(o.x, 6), f(o.y, 6), f(o.z, 6)]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    writeln!(
        out,
        "approach z_T: ({:.6}, {:.6}, {:.6})",
        z_t.x, z_t.y, z_t.z
    )?;
    let y_t = tool.rotation * nalgebra::Vector3::y();
    writeln!(
        out,
        "fingers  y_T: ({:.6}, {:.6}, {:.6})",
        y_t.x, y_t.y, y_t.z
    )?;
    Ok(Outcome::Success)
}
