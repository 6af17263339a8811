//! `pioneer-arm --arm ARM.toml reach --point X,Y,Z [--approach A]` for a chain arm: the
//! point decided by solving (planning::chain_reach), with the configuration that reaches
//! it, or why it is not reached.

use std::io::Write;

use arm::chain::ChainArm;
use nalgebra::Vector3;
use planning::chain_reach::{ChainOrientation, chain_reach};

use crate::Outcome;
use crate::args::ReachArgs;
use crate::error::CliError;
use crate::parse;

pub(crate) fn run(
    arm: &ChainArm,
    a: &ReachArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    if a.map.is_some() {
        return Err(CliError::BadArgument {
            flag: "--map",
            reason: "a chain arm's reach is solved without a map: leave out --map".to_string(),
        });
    }
    let p = Vector3::from(parse::within(
        "--point",
        parse::numbers::<3>("--point", &a.point)?,
        10.0,
        "m",
    )?);
    let orientation = match &a.approach {
        None => ChainOrientation::Any,
        Some(t) => {
            let u = parse::direction("--approach", t)?;
            // Straight down is the gripper down: every roll is tried.
            if u.z < -1.0 + 1e-12 {
                ChainOrientation::GripperDown
            } else {
                ChainOrientation::Approach(u)
            }
        }
    };
    let answer = chain_reach(arm, &p, orientation, true);
    if json {
        super::print_json(out, &answer)?;
    } else {
        writeln!(
            out,
            "point ({:.4}, {:.4}, {:.4}) m with {}, every joint and the tool point above the desk",
            p.x, p.y, p.z, answer.asked
        )?;
        match (&answer.witness, &answer.why_not) {
            (Some(w), _) => {
                let deg: Vec<String> = w
                    .q_rad
                    .iter()
                    .map(|q| format!("{:.2}", q.to_degrees()))
                    .collect();
                let ticks: Vec<String> = w.ticks.iter().map(u16::to_string).collect();
                writeln!(
                    out,
                    "reachable: joints [{}] deg, ticks {}",
                    deg.join(", "),
                    ticks.join(",")
                )?;
                writeln!(
                    out,
                    "pitch {:.2} deg, roll {:.2} deg; the ticks put the tool point {:.3} mm from it; \
                     accuracy at the servos {:.2} mm",
                    w.pitch_rad.to_degrees(),
                    w.roll_rad.to_degrees(),
                    w.tick_error_m * 1e3,
                    w.accuracy_m * 1e3
                )?;
            }
            (None, why) => writeln!(
                out,
                "not reachable: {}",
                why.as_deref().unwrap_or("no configuration found")
            )?,
        }
    }
    Ok(if answer.reachable() {
        Outcome::Success
    } else {
        Outcome::NoSolution
    })
}
