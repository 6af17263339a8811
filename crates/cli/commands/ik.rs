//! `pioneer-arm ik`: closed-form IK, every branch judged, best ticks for each.

use std::io::Write;

use arm::{Arm, IkStatus};
use nalgebra::Vector3;

use crate::Outcome;
use crate::args::IkArgs;
use crate::error::CliError;
use crate::parse;
use crate::table::{Table, f};

pub(crate) fn run(
    arm: &Arm,
    a: &IkArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    if a.roll.is_some() || a.in_plane_tol.is_some() {
        return Err(CliError::BadArgument {
            flag: if a.roll.is_some() {
                "--roll"
            } else {
                "--in-plane-tol"
            },
            reason: "applies to a pitch–roll arm (such as the SO-101); the Pioneer Arm's \
                     wrist rolls before it pitches, so --pitch holds the roll at 0 and \
                     --approach sets it"
                .to_string(),
        });
    }
    let target = Vector3::from(parse::within(
        "--target",
        parse::numbers::<3>("--target", &a.target)?,
        10.0,
        "m",
    )?);
    let (sols, pitch, approach) = match (&a.pitch, &a.approach) {
        (Some(p), None) => {
            let [deg] = parse::within("--pitch", [parse::number("--pitch", p)?], 360.0, "deg")?;
            let phi = deg.to_radians();
            (arm.ik_pitch(&target, phi), Some(phi), None)
        }
        (None, Some(ap)) => {
            let u = parse::direction("--approach", ap)?;
            (arm.ik_approach(&target, &u), None, Some(u))
        }
        _ => {
            return Err(CliError::BadArgument {
                flag: "--pitch/--approach",
                reason: "give exactly one of them".to_string(),
            });
        }
    };
    let answer = arm.ik_answer(&target, pitch, approach.as_ref(), &sols, a.all);
    let outcome = if matches!(answer.status, IkStatus::Solved) {
        Outcome::Success
    } else {
        Outcome::NoSolution
    };
    if json {
        super::print_json(out, &answer)?;
        return Ok(outcome);
    }
    write!(
        out,
        "target ({:.4}, {:.4}, {:.4}) m, ",
        target.x, target.y, target.z
    )?;
    match (pitch, approach) {
        (Some(p), _) => writeln!(out, "pitch {:.3} deg, wrist roll 0", p.to_degrees())?,
        (_, Some(u)) => writeln!(out, "approach ({:.4}, {:.4}, {:.4})", u.x, u.y, u.z)?,
        _ => writeln!(out)?,
    }
    let valid = sols.valid().count();
    writeln!(
        out,
        "status: {} ({valid} of {} branches valid)",
        answer.status,
        sols.len()
    )?;
    if answer.branches.is_empty() {
        if !sols.is_empty() && !a.all {
            writeln!(out, "(--all shows the branches that break a limit)")?;
        }
        return Ok(outcome);
    }
    let mut t = Table::new([
        "branch",
        "q1 [deg]",
        "q2",
        "q3",
        "q4",
        "q5",
        "ticks",
        "tick err [mm]",
        "tick err [deg]",
        "limits",
    ]);
    for b in &answer.branches {
        let s = &b.solution;
        let mut note = match s.violation {
            None => "ok".to_string(),
            Some(v) => format!("{} {:.2} deg out", v.joint, v.by_rad.to_degrees()),
        };
        if s.wrist_singular {
            note.push_str(", wrist singular (roll free)");
        }
        if s.yaw_singular {
            note.push_str(", on the yaw axis (yaw free)");
        }
        // Ticks of an invalid branch are clamped to the limits: not a pose to quote.
        let (ticks, err_mm, err_deg) = if b.valid {
            let t: Vec<String> = b.quantized.ticks.iter().map(u8::to_string).collect();
            (
                t.join(","),
                f(b.quantized.tool_point_error_m * 1e3, 2),
                f(b.quantized.approach_error_rad.to_degrees(), 2),
            )
        } else {
            ("-".to_string(), "-".to_string(), "-".to_string())
        };
        t.row([
            s.branch.to_string(),
            f(s.q[0].to_degrees(), 2),
            f(s.q[1].to_degrees(), 2),
            f(s.q[2].to_degrees(), 2),
            f(s.q[3].to_degrees(), 2),
            f(s.q[4].to_degrees(), 2),
            ticks,
            err_mm,
            err_deg,
            note,
        ]);
    }
    write!(out, "{}", t.render())?;
    Ok(outcome)
}
