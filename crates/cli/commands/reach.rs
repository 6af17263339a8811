//! `pioneer-arm reach --map FILE --point x,y,z [--approach a]`: decides a point by solving
//! for a configuration (the map gives its cell's numbers and the nearest reachable cell).

use std::io::Write;

use arm::Arm;
use nalgebra::Vector3;
use planning::workspace::Map;

use crate::Outcome;
use crate::args::ReachArgs;
use crate::error::CliError;
use crate::parse;

pub(crate) fn run(
    arm: &Arm,
    a: &ReachArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let p = Vector3::from(parse::within(
        "--point",
        parse::numbers::<3>("--point", &a.point)?,
        10.0,
        "m",
    )?);
    let approach = match &a.approach {
        None => None,
        Some(t) => Some(parse::direction("--approach", t)?),
    };
    let Some(map_path) = &a.map else {
        return Err(CliError::BadArgument {
            flag: "--map",
            reason: "the Pioneer Arm's reach needs the map file `workspace` writes \
                     (reach --map reports/workspace/reach-map.txt --point X,Y,Z)"
                .to_string(),
        });
    };
    let text = super::read_input_capped(map_path, toml_input::MAX_MAP_BYTES)?;
    let (map, hash) = Map::from_text(&text, &map_path.display().to_string()).map_err(|e| {
        CliError::BadArgument {
            flag: "--map",
            reason: e.to_string(),
        }
    })?;
    if hash != program::arm_hash(arm) {
        return Err(CliError::BadArgument {
            flag: "--map",
            reason: format!(
                "{} was computed for another arm description ({hash}); pass that one with --arm",
                map_path.display()
            ),
        });
    }
    // Decided by solving, never from the map's sample of directions (the answer the top
    // views draw).
    let answer = map.reach(arm, &p, approach);
    if json {
        super::print_json(out, &answer.to_json())?;
    } else {
        write!(out, "{answer}")?;
    }
    Ok(if answer.reachable() {
        Outcome::Success
    } else {
        Outcome::NoSolution
    })
}
