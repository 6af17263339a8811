//! `pioneer-arm --arm so101.toml pick-place TASK.toml`: a chain arm's pick and place, with
//! the gripper pointing down (planning::chain_pick_place).

use std::io::Write;

use arm::chain::ChainArm;
use planning::chain_pick_place::plan_chain;

use crate::Outcome;
use crate::args::{OrderArg, PickPlaceArgs};
use crate::error::CliError;
use crate::outputs::Outputs;

pub(crate) fn run(
    arm: &ChainArm,
    a: &PickPlaceArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    if a.order == OrderArg::Auto {
        return Err(CliError::BadArgument {
            flag: "--order",
            reason: format!(
                "{} is a chain arm: its objects are moved in the task file's order \
                 (`auto` searches orders for the Pioneer Arm)",
                arm.name
            ),
        });
    }
    let task = super::animate::load_task(&a.task)?;
    let env = super::pick_place::environment(a.scene.as_deref(), a.deck.as_deref())?;
    let source = super::file_name(&a.task);
    let mut plan = plan_chain(arm, &task, &env, &source).map_err(|e| CliError::BadArgument {
        flag: "TASK",
        reason: format!("{}: {e}", a.task.display()),
    })?;
    if let Some(c) = plan.check.contacts.first() {
        // The check of the written program is independent of the planner's: a finding
        // there means nothing may be written.
        return Err(CliError::BadArgument {
            flag: "TASK",
            reason: format!("{}: {}: {}", a.task.display(), c.label, c.description),
        });
    }
    if let Some(scene) = &a.scene {
        plan.program.set_meta("scene", &super::file_name(scene));
    }
    if let Some(deck) = &a.deck {
        plan.program.set_meta("deck", deck);
    }
    let path = crate::outputs::as_written(&super::pick_place::output_path(a));
    let mut outputs = Outputs::new();
    outputs.program(
        &plan.program,
        &path,
        &crate::outputs::label("the program", "-o", &path),
        arm,
    )?;
    let written = outputs.commit()?;
    if json {
        let mut doc = plan.to_json(&task);
        doc["program"] = serde_json::json!(path.display().to_string());
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    let worst = plan
        .target_errors_m
        .iter()
        .map(|(o, p, q)| (o, p.max(*q)))
        .max_by(|x, y| x.1.total_cmp(&y.1));
    writeln!(
        out,
        "{}",
        if plan.holds(&task) {
            format!(
                "verdict: holds: every pick and place point within {:.1} mm, descents and lifts within {:.3} mm, no contact",
                task.motion.target_tolerance_m * 1e3,
                task.motion.line_tolerance_m * 1e3
            )
        } else {
            format!(
                "verdict: misses its target tolerance {:.1} mm (written all the same)",
                task.motion.target_tolerance_m * 1e3
            )
        }
    )?;
    writeln!(
        out,
        "program: {} ({} keyframes)",
        path.display(),
        plan.program.keyframes.len()
    )?;
    writeln!(out, "cycle time: {:.3} s", plan.cycle_time_s())?;
    writeln!(
        out,
        "jaws: open at tick {}, closed at {}",
        plan.jaw_open,
        plan.jaw_closed
            .iter()
            .zip(&task.objects)
            .map(|(t, o)| format!("{t} on {}", o.name))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    writeln!(
        out,
        "straight descents and lifts: within {:.3} mm",
        plan.max_line_deviation_m * 1e3
    )?;
    if let Some((o, e)) = worst {
        writeln!(
            out,
            "worst tool point error at a pick or place point: {:.3} mm ({o})",
            e * 1e3
        )?;
    }
    writeln!(
        out,
        "transfers: straight in ticks{}",
        if plan.via_home.is_empty() {
            String::new()
        } else {
            format!("; through home: {}", plan.via_home.join("; "))
        }
    )?;
    let (states, bound) = plan.least_margin_m();
    let mm = |d: f64| {
        if d.is_finite() {
            format!("{:.1}", d * 1e3)
        } else {
            "-".to_string()
        }
    };
    writeln!(
        out,
        "clearance from scene boxes and other objects: {} mm at the nearest commanded state, at least {} mm between states (margin {:.1} mm; {} configurations measured): clear",
        mm(states),
        mm(bound),
        plan.check.margin_m * 1e3,
        plan.check.samples
    )?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
