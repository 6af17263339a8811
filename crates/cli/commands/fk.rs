//! `pioneer-arm fk`: joint frames and the tool frame of one configuration.

use std::io::Write;

use arm::{Arm, JOINT_COUNT, JointAngles};

use crate::Outcome;
use crate::args::FkArgs;
use crate::error::CliError;
use crate::parse;
use crate::table::{Table, f};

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
        let v = joint_angles(a)?;
        (v, arm.nearest_ticks(&v))
    };
    let answer = arm.fk_answer(&q, &ticks);
    if json {
        super::print_json(out, &answer)?;
        return Ok(Outcome::Success);
    }
    writeln!(out, "arm: {}", arm.name)?;
    let t = joint_table(answer.joints.iter().map(|j| JointRow {
        name: j.joint.to_string(),
        q_rad: j.q_rad,
        tick: j.tick.to_string(),
        limits_rad: j.limits_rad,
        outside_rad: j.outside_limits_rad,
    }));
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let mut t = Table::new(["frame", "x [m]", "y [m]", "z [m]"]);
    for frame in &answer.frames {
        let [x, y, z] = frame.origin_m;
        t.row([frame.name.to_string(), f(x, 6), f(y, 6), f(z, 6)]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let [x, y, z] = answer.approach;
    writeln!(out, "approach z_T: ({x:.6}, {y:.6}, {z:.6})")?;
    let [x, y, z] = answer.fingers;
    writeln!(out, "fingers  y_T: ({x:.6}, {y:.6}, {z:.6})")?;
    Ok(Outcome::Success)
}

/// One joint of an FK table: the Pioneer's or a chain arm's.
pub(crate) struct JointRow {
    /// The joint's name.
    pub name: String,
    /// Its angle \[rad\].
    pub q_rad: f64,
    /// Its tick, as text.
    pub tick: String,
    /// Its limits \[rad\].
    pub limits_rad: [f64; 2],
    /// How far outside them \[rad\], 0 inside.
    pub outside_rad: f64,
}

/// The joints of an FK answer as a table: angle, tick, limits, and a note when outside.
pub(crate) fn joint_table(rows: impl Iterator<Item = JointRow>) -> Table {
    let mut t = Table::new([
        "joint",
        "q [deg]",
        "q [rad]",
        "tick",
        "limits [deg]",
        "note",
    ]);
    for j in rows {
        let note = if j.outside_rad > 0.0 {
            format!("outside limits by {:.3} deg", j.outside_rad.to_degrees())
        } else {
            String::new()
        };
        t.row([
            j.name,
            f(j.q_rad.to_degrees(), 3),
            f(j.q_rad, 6),
            j.tick,
            format!(
                "[{:.1}, {:.1}]",
                j.limits_rad[0].to_degrees(),
                j.limits_rad[1].to_degrees()
            ),
            note,
        ]);
    }
    t
}

/// The model angles of `--joints` \[rad\] (degrees with `--deg`), each within a turn
/// either way (the servos reach about ±100°): the Pioneer's and a chain arm's.
pub(crate) fn joint_angles(a: &FkArgs) -> Result<[f64; JOINT_COUNT], CliError> {
    let v = parse::numbers::<JOINT_COUNT>("--joints", &a.joints)?;
    if a.deg {
        Ok(parse::within("--joints", v, 360.0, "deg")?.map(f64::to_radians))
    } else {
        parse::within("--joints", v, std::f64::consts::TAU, "rad")
    }
}
