//! `pioneer-arm reach --map FILE --point x,y,z [--approach a]`: decides a point by solving
//! for a configuration (the map gives its cell's numbers and the nearest reachable cell).

use std::io::Write;

use arm::Arm;
use nalgebra::Vector3;
use planning::workspace::{Map, Orientation, reachable};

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
    let text = toml_input::read_text(&a.map).map_err(|source| CliError::ReadInput {
        path: a.map.clone(),
        source,
    })?;
    let (map, hash) =
        Map::from_text(&text, &a.map.display().to_string()).map_err(|e| CliError::BadArgument {
            flag: "--map",
            reason: e.to_string(),
        })?;
    if hash != program::arm_hash(arm) {
        return Err(CliError::BadArgument {
            flag: "--map",
            reason: format!(
                "{} was computed for another arm description ({hash}); pass that one with --arm",
                a.map.display()
            ),
        });
    }
    let r = p.x.hypot(p.y);
    let cell = map
        .locate(r, p.z)
        .and_then(|(ir, iz)| map.cell(ir, iz).copied());
    // The map's numbers of the side of the yaw axis the point is on: in front (azimuth 0,
    // x ≥ 0) or behind it (azimuth π), where the map holds that half.
    let behind = map.behind && p.x < 0.0;
    let (index, pitch_range) = match cell {
        Some(c) if behind => (c.behind.index, c.behind.pitch_range),
        Some(c) => (c.index, c.pitch_range),
        None => (0.0, None),
    };
    let side = if behind {
        "behind the yaw axis (azimuth 180 deg)"
    } else if p.x < 0.0 {
        "in front of the yaw axis (azimuth 0; the map file holds nothing behind it)"
    } else {
        "in front of the yaw axis (azimuth 0)"
    };
    // Decided by solving, never from the map's sample of directions (the answer the top
    // views draw).
    let orientation = approach.map_or(Orientation::Any, Orientation::Approach);
    let witness = reachable(arm, &map.spec.obstacles, &p, orientation);
    let reachable = witness.is_some();
    let nearest = map
        .nearest_reachable(r, p.z)
        .map(|(ir, iz)| map.center(ir, iz));
    if json {
        let doc = serde_json::json!({
            "point_m": [p.x, p.y, p.z],
            "approach": approach.map(|u| [u.x, u.y, u.z]),
            "reachable": reachable,
            "configuration_deg": witness.map(|q| q.map(f64::to_degrees)),
            "cell_r_z_m": map.locate(r, p.z).map(|(ir, iz)| map.center(ir, iz)),
            "cell_behind_the_yaw_axis": behind,
            "reachability_index": index,
            "pitch_range_rad": pitch_range,
            "nearest_reachable_cell_r_z_m": nearest,
        });
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "({:.4}, {:.4}, {:.4}) m{}: {}",
            p.x,
            p.y,
            p.z,
            approach.map_or(String::new(), |u| format!(
                " approached along ({:.3}, {:.3}, {:.3})",
                u.x, u.y, u.z
            )),
            if reachable {
                "reachable"
            } else {
                "not reachable"
            }
        )?;
        if let Some(q) = witness {
            writeln!(
                out,
                "for example at ({}) deg",
                q.iter()
                    .map(|a| format!("{:.2}", a.to_degrees()))
                    .collect::<Vec<_>>()
                    .join(", ")
            )?;
        }
        writeln!(
            out,
            "cell at r = {r:.4} m, z = {:.4} m {side}: reachability index {index:.3}",
            p.z
        )?;
        if let Some((lo, hi)) = pitch_range {
            writeln!(
                out,
                "pitch with the wrist roll at 0: {:.1} to {:.1} deg",
                lo.to_degrees(),
                hi.to_degrees()
            )?;
        }
        if !reachable && let Some((nr, nz)) = nearest {
            writeln!(
                out,
                "nearest reachable cell: r = {nr:.4} m, z = {nz:.4} m ({:.1} mm away in the arm's plane)",
                ((nr - r).powi(2) + (nz - p.z).powi(2)).sqrt() * 1e3
            )?;
        }
    }
    Ok(if reachable {
        Outcome::Success
    } else {
        Outcome::NoSolution
    })
}
