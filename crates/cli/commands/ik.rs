//! `pioneer-arm ik`: closed-form IK, every branch judged, best ticks for each.

use std::io::Write;

use arm::{Arm, IkSolution, IkStatus, Quantized, Reach};
use nalgebra::Vector3;
use serde::Serialize;

use crate::Outcome;
use crate::args::IkArgs;
use crate::error::CliError;
use crate::parse;
use crate::table::{Table, f};

#[derive(Serialize)]
struct BranchJson<'a> {
    #[serde(flatten)]
    solution: &'a IkSolution,
    valid: bool,
    quantized: Quantized,
}

#[derive(Serialize)]
struct IkJson<'a> {
    arm: &'a str,
    target_m: [f64; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pitch_rad: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    approach: Option<[f64; 3]>,
    status: IkStatus,
    branches: Vec<BranchJson<'a>>,
}

/// One sentence saying why there is no valid solution.
fn why(status: &IkStatus) -> String {
    match status {
        IkStatus::Solved => "solved".to_string(),
        IkStatus::OutOfReach {
            reach: Reach::TooFar { beyond_m },
        } => format!(
            "out of reach: the wrist pitch joint would be {:.4} m beyond the stretched arm",
            beyond_m
        ),
        IkStatus::OutOfReach {
            reach: Reach::TooNear { inside_m },
        } => format!(
            "out of reach: the wrist pitch joint would be {:.4} m too close to the shoulder",
            inside_m
        ),
        IkStatus::OutOfReach {
            reach: Reach::Reachable,
        } => "out of reach".to_string(),
        IkStatus::LimitBlocked { branch, least } => format!(
            "blocked by joint limits: every branch breaks one; the least is {branch}, \
             {} by {:.3} deg",
            least.joint,
            least.by_rad.to_degrees()
        ),
    }
}

pub(crate) fn run(
    arm: &Arm,
    a: &IkArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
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
    let status = sols.status();
    let shown: Vec<&IkSolution> = sols.iter().filter(|s| a.all || s.is_valid()).collect();
    let branches: Vec<BranchJson> = shown
        .iter()
        .map(|s| BranchJson {
            solution: s,
            valid: s.is_valid(),
            quantized: arm.quantize_best(&s.q),
        })
        .collect();
    let outcome = if matches!(status, IkStatus::Solved) {
        Outcome::Success
    } else {
        Outcome::NoSolution
    };
    if json {
        let doc = IkJson {
            arm: &arm.name,
            target_m: [target.x, target.y, target.z],
            pitch_rad: pitch,
            approach: approach.map(|u| [u.x, u.y, u.z]),
            status,
            branches,
        };
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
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
        why(&status),
        sols.len()
    )?;
    if branches.is_empty() {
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
    for b in &branches {
        let s = b.solution;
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
