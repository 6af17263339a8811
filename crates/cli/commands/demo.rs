//! `pioneer-arm demo`: the paper's cases end to end on the embedded arm — stacking, a weld
//! along a line and along an arc, each planned, simulated, charted and animated; the
//! workspace report; and one page linking them all.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use arm::Arm;
use planning::pick_place::Task;
use planning::weld::WeldJob;
use report::{HtmlReport, HtmlSection};

use crate::Outcome;
use crate::args::{DemoArgs, WorkspaceArgs};
use crate::commands::report::{Job, Page, animation_options, page};
use crate::commands::workspace;
use crate::error::CliError;
use crate::outputs::Outputs;

/// The example jobs, embedded so that the demo runs from any directory.
const STACKING: &str = include_str!("../../../programs/stacking.toml");
const WELD_LINE: &str = include_str!("../../../programs/weld-line.toml");
const WELD_ARC: &str = include_str!("../../../programs/weld-arc.toml");

/// Steps of the demo (three jobs, the workspace, the index).
const STEPS: usize = 5;

fn jobs() -> Result<Vec<Job>, CliError> {
    Ok(vec![
        Job::Task(
            Task::from_toml_str(STACKING, "programs/stacking.toml")?,
            "stacking.toml".to_string(),
        ),
        Job::Weld(
            WeldJob::from_toml_str(WELD_LINE, "programs/weld-line.toml")?,
            "weld-line.toml".to_string(),
        ),
        Job::Weld(
            WeldJob::from_toml_str(WELD_ARC, "programs/weld-arc.toml")?,
            "weld-arc.toml".to_string(),
        ),
    ])
}

pub(crate) fn run(
    arm: &Arm,
    a: &DemoArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let started = Instant::now();
    let opts = animation_options(a.speed)?;
    // The workspace settings are checked before anything is written.
    workspace::map_spec(&a.map, workspace::DEFAULT_RESOLUTION)?;
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} {msg:40} {bar:30} {pos}/{len}  {elapsed}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // Every page, chart and animation lands together, or not at all.
    let mut outputs = Outputs::new();
    let out_dir = outputs.dir(&a.out)?;
    let mut pages: Vec<Page> = Vec::new();
    for (k, job) in jobs()?.into_iter().enumerate() {
        bar.set_prefix(format!("[{}/{STEPS}]", k + 1));
        let name = match &job {
            Job::Task(t, _) => t.name.clone(),
            Job::Weld(j, _) => j.name.clone(),
            Job::Program(_, n) => n.clone(),
        };
        let p = page(
            arm,
            job,
            &out_dir.join(&name),
            &opts,
            &|m| bar.set_message(m.to_string()),
            &|done, all| {
                bar.set_length(all as u64);
                bar.set_position(done as u64);
            },
        );
        let mut p = match outputs.check(p) {
            Ok(p) => p,
            Err(e) => {
                bar.finish_and_clear();
                return Err(e);
            }
        };
        p.index = outputs.dest(&p.index);
        pages.push(p);
    }
    bar.set_prefix(format!("[4/{STEPS}]"));
    bar.set_message("workspace report");
    bar.set_length(0);
    let ws_dir = a.out.join("workspace");
    // The workspace command stages its own files into the demo's staged directory.
    let ws_args = WorkspaceArgs {
        map: a.map.clone(),
        heights: "0.02,0.1,0.2".to_string(),
        pitch_tolerance: 0.0,
        out: out_dir.join("workspace"),
    };
    let mut ws_json = Vec::new();
    let ws = bar.suspend(|| workspace::run(arm, &ws_args, true, &mut ws_json));
    if let Err(e) = outputs.check(ws) {
        bar.finish_and_clear();
        return Err(e);
    }
    let ws_json = outputs.unstage(&String::from_utf8_lossy(&ws_json));
    let ws: serde_json::Value = serde_json::from_str(&ws_json)?;
    bar.set_prefix(format!("[5/{STEPS}]"));
    bar.set_message("index");
    let number = |k: &str| {
        ws.get(k)
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(f64::NAN)
    };
    let elapsed = started.elapsed().as_secs_f64();
    let mut sections: Vec<HtmlSection> = pages
        .iter()
        .map(|p| HtmlSection {
            heading: p.name.clone(),
            text: p
                .headline
                .iter()
                .skip(1)
                .map(|(k, v)| format!("{k}: {v}"))
                .collect::<Vec<_>>()
                .join("\n"),
            images: vec![PathBuf::from(&p.name).join(&p.strip)],
            links: vec![(
                format!("the {} report", p.name),
                PathBuf::from(&p.name).join("index.html"),
            )],
        })
        .collect();
    sections.push(HtmlSection {
        heading: "workspace".to_string(),
        text: format!(
            "Reachable volume {:.4} m³, mean reachability index {:.3}, maximum reach {:.4} m.",
            number("volume_m3"),
            number("mean_index"),
            number("max_reach_m")
        ),
        images: vec![PathBuf::from("workspace/reachability-index.png")],
        links: vec![(
            "the workspace report".to_string(),
            PathBuf::from("workspace/index.html"),
        )],
    });
    let index = report::write_index(
        &HtmlReport {
            title: "pioneer-arm demo: the paper's cases end to end".to_string(),
            intro: "Stacking (pick and place, the paper's section 6), welding along a line and along an arc (section 7: the sweep of the gripper direction, refined by a continuous fit), and the workspace with its orientation limits, all on the embedded nominal arm description.".to_string(),
            headline: vec![
                ("arm".to_string(), arm.name.clone()),
                ("programs".to_string(), pages.len().to_string()),
                ("reachable volume".to_string(), format!("{:.4} m³", number("volume_m3"))),
                ("made in".to_string(), format!("{elapsed:.1} s")),
            ],
            sections,
        },
        &out_dir,
    );
    bar.finish_and_clear();
    let index = outputs.dest(&outputs.check(index)?);
    outputs.commit()?;
    if json {
        let doc = serde_json::json!({
            "index": index.display().to_string(),
            "pages": pages.iter().map(|p| serde_json::json!({"name": p.name, "index": p.index.display().to_string(), "headline": p.headline})).collect::<Vec<_>>(),
            "workspace": ws,
            "elapsed_s": elapsed,
        });
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(Outcome::Success);
    }
    for p in &pages {
        writeln!(out, "{}: {}", p.name, p.index.display())?;
    }
    writeln!(out, "workspace: {}", ws_dir.join("index.html").display())?;
    writeln!(out, "demo: {} ({elapsed:.1} s)", index.display())?;
    Ok(Outcome::Success)
}
