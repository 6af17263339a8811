//! The commands for an arm described as a URDF chain (`--arm` naming a description with
//! a `structure`): describe, fk, ik and urdf here, and the dispatch of the others it
//! takes; every other command refuses it clearly.

use std::io::Write;
use std::path::Path;

use arm::chain::{ApproachTarget, CHAIN_JOINTS, ChainArm, ChainIkStatus, MAX_TICK};
use nalgebra::Vector3;

use crate::Outcome;
use crate::args::{Command, FkArgs, IkArgs, UrdfArgs};
use crate::error::CliError;
use crate::parse;
use crate::table::{Table, f};

/// The commands a chain arm supports, as the refusal lists them.
const SUPPORTED: &str = "animate, calibrate (--fit, --plan, --port with --protocol feetech), \
     describe, emulate and run (--protocol feetech), fk, ik, limits, pick-place, reach, report, \
     simulate, urdf, weld, workspace";

/// Runs `command` for the chain arm read from `path`.
pub(crate) fn run(
    arm: &ChainArm,
    path: &Path,
    command: Command,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    match command {
        Command::Describe => describe(arm, json, out),
        Command::Fk(a) => fk(arm, &a, json, out),
        Command::Ik(a) => ik(arm, &a, json, out),
        Command::Urdf(a) => urdf(arm, &a, json, out),
        Command::Workspace(a) => super::chain_workspace::run(arm, &a, json, out),
        Command::Simulate(a) => super::simulate::run(arm, &a, json, out),
        Command::Animate(a) => super::animate::run(arm, &a, json, out),
        Command::Report(a) => super::report::run_chain(arm, &a, json, out),
        Command::PickPlace(a) => super::chain_pick_place::run(arm, &a, json, out),
        Command::Weld(a) => super::chain_weld::run(arm, &a, json, out),
        Command::Reach(a) => super::chain_reach::run(arm, &a, json, out),
        Command::Limits(a) => super::chain_limits::run(arm, &a, json, out),
        Command::Calibrate(a) => match (&a.fit, a.plan) {
            (Some(fit), _) => super::chain_calibrate::fit(arm, &a, fit, json, out),
            (None, Some(n)) => super::chain_calibrate::plan(arm, &a, n, json, out),
            (None, None) => super::feetech::calibrate(arm, &a, json, out),
        },
        Command::Run(a) => super::feetech::run(arm, &a, json, out),
        Command::Emulate(a) => super::feetech::emulate(arm, &a, out),
        Command::Completions(a) => super::completions::run(&a, out),
        Command::Man(a) => super::man::run(&a, json, out),
        Command::ImportUrdf(a) => super::import_urdf::run(&a, json, out),
        other => Err(unsupported(other, arm, path)),
    }
}

/// The refusal of `command` for the chain arm read from `path`.
fn unsupported(command: Command, arm: &ChainArm, path: &Path) -> CliError {
    CliError::Unsupported {
        command: command.name(),
        why: "",
        arm: path.to_path_buf(),
        structure: arm.structure().kind(),
        supported: SUPPORTED,
    }
}

fn describe(arm: &ChainArm, json: bool, out: &mut dyn Write) -> Result<Outcome, CliError> {
    if json {
        super::print_json(out, &arm.description())?;
    } else {
        write!(out, "{}", arm.to_toml())?;
    }
    Ok(Outcome::Success)
}

fn fk(arm: &ChainArm, a: &FkArgs, json: bool, out: &mut dyn Write) -> Result<Outcome, CliError> {
    let (q, ticks) = if a.ticks {
        let t = parse::ticks_up_to::<CHAIN_JOINTS>("--joints", &a.joints, MAX_TICK)?;
        (arm.angles_from_ticks(&t), t)
    } else {
        // Five joints, as the Pioneer's.
        let v = super::fk::joint_angles(a)?;
        (v, arm.nearest_ticks(&v))
    };
    let answer = arm.fk_answer(&q, &ticks);
    if json {
        super::print_json(out, &answer)?;
        return Ok(Outcome::Success);
    }
    writeln!(out, "arm: {} (base frame: {})", arm.name, arm.base_link)?;
    let t = super::fk::joint_table(answer.joints.iter().map(|j| super::fk::JointRow {
        name: j.joint.clone(),
        q_rad: j.q_rad,
        tick: j.tick.to_string(),
        limits_rad: j.limits_rad,
        outside_rad: j.outside_limits_rad,
    }));
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let mut t = Table::new(["frame", "link", "x [m]", "y [m]", "z [m]"]);
    for frame in &answer.frames {
        let [x, y, z] = frame.origin_m;
        t.row([
            frame.name.clone(),
            frame.link.clone(),
            f(x, 6),
            f(y, 6),
            f(z, 6),
        ]);
    }
    write!(out, "{}", t.render())?;
    writeln!(out)?;
    let [x, y, z] = answer.approach;
    writeln!(out, "approach (roll axis): ({x:.6}, {y:.6}, {z:.6})")?;
    Ok(Outcome::Success)
}

fn ik(arm: &ChainArm, a: &IkArgs, json: bool, out: &mut dyn Write) -> Result<Outcome, CliError> {
    let target = Vector3::from(parse::within(
        "--target",
        parse::numbers::<3>("--target", &a.target)?,
        10.0,
        "m",
    )?);
    // −0 is 0 (it would print as "-0.000").
    let roll = match &a.roll {
        Some(r) => {
            parse::within("--roll", [parse::number("--roll", r)?], 360.0, "deg")?[0].to_radians()
                + 0.0
        }
        None => 0.0,
    };
    let tol = match &a.in_plane_tol {
        Some(t) => {
            let [deg] = parse::within(
                "--in-plane-tol",
                [parse::number("--in-plane-tol", t)?],
                90.0,
                "deg",
            )?;
            if deg < 0.0 {
                return Err(CliError::BadArgument {
                    flag: "--in-plane-tol",
                    reason: format!("{deg} is negative"),
                });
            }
            Some(deg.to_radians())
        }
        None => None,
    };
    let (goal, pitch, approach) = match (&a.pitch, &a.approach) {
        (Some(p), None) => {
            if tol.is_some() {
                return Err(CliError::BadArgument {
                    flag: "--in-plane-tol",
                    reason: "applies to --approach (a pitch lies in the plane)".into(),
                });
            }
            let [deg] = parse::within("--pitch", [parse::number("--pitch", p)?], 360.0, "deg")?;
            // The Pioneer's convention: 0 down, 90 horizontal away from the pan axis.
            let alpha = (deg - 90.0).to_radians();
            (ApproachTarget::Pitch(alpha), Some(deg.to_radians()), None)
        }
        (None, Some(ap)) => {
            let u = parse::direction("--approach", ap)?.into_inner();
            (ApproachTarget::Direction(u), None, Some(u))
        }
        _ => {
            return Err(CliError::BadArgument {
                flag: "--pitch/--approach",
                reason: "give exactly one of them".to_string(),
            });
        }
    };
    let mut sols = arm.ik(&target, goal, roll);
    if let (Some(tol), Some(_)) = (tol, approach) {
        let off = sols
            .iter()
            .map(|s| s.off_plane_rad)
            .fold(f64::INFINITY, f64::min);
        if off.is_finite() && off > tol {
            return Err(CliError::BadArgument {
                flag: "--approach",
                reason: format!(
                    "it is {:.3} deg from the arm's vertical plane at this point, beyond \
                     --in-plane-tol {:.3} deg: a pitch–roll wrist can only aim within that \
                     plane",
                    off.to_degrees(),
                    tol.to_degrees()
                ),
            });
        }
        sols.retain(|s| s.off_plane_rad <= tol);
    }
    let answer = arm.ik_answer(&target, pitch, approach.as_ref(), roll, &sols, a.all);
    let outcome = if matches!(answer.status, ChainIkStatus::Solved) {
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
        (Some(p), _) => write!(out, "pitch {:.3} deg", p.to_degrees())?,
        (_, Some(u)) => write!(out, "approach ({:.4}, {:.4}, {:.4})", u.x, u.y, u.z)?,
        _ => {}
    }
    writeln!(out, ", roll {:.3} deg", roll.to_degrees())?;
    writeln!(
        out,
        "status: {} ({} of {} branches valid)",
        answer.status,
        sols.valid().count(),
        sols.len()
    )?;
    if answer.branches.is_empty() {
        if !sols.is_empty() && !a.all {
            writeln!(out, "(--all shows the branches that break a joint limit)")?;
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
        "off plane [deg]",
        "limits",
    ]);
    for b in &answer.branches {
        let s = &b.solution;
        let note = match (&b.violated_joint, s.violation) {
            (Some(name), Some(v)) => format!("{name} {:.2} deg out", v.by_rad.to_degrees()),
            _ => "ok".to_string(),
        };
        let ticks: Vec<String> = b.ticks.iter().map(u16::to_string).collect();
        t.row([
            s.branch.to_string(),
            f(s.q[0].to_degrees(), 2),
            f(s.q[1].to_degrees(), 2),
            f(s.q[2].to_degrees(), 2),
            f(s.q[3].to_degrees(), 2),
            f(s.q[4].to_degrees(), 2),
            if b.valid { ticks.join(",") } else { "-".into() },
            if b.valid {
                f(b.tick_error_m * 1e3, 2)
            } else {
                "-".into()
            },
            f(s.off_plane_rad.to_degrees(), 3),
            note,
        ]);
    }
    write!(out, "{}", t.render())?;
    Ok(outcome)
}

fn urdf(
    arm: &ChainArm,
    a: &UrdfArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    super::urdf::write_urdf(&arm.to_urdf(), a, json, out)
}
