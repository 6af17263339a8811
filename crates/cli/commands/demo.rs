//! `pioneer-arm demo`: the paper's cases end to end on the embedded arm — stacking, a weld
//! along a line and along an arc, each planned, simulated, charted and animated; the
//! workspace report; the SO-101's workspace, stacking and weld; and one page linking them
//! all.

use std::io::Write;
use std::time::Instant;

use arm::Arm;
use report::job::{Page, page};

use crate::Outcome;
use crate::args::{DemoArgs, WorkspaceArgs};
use crate::commands::report::animation_options;
use crate::commands::workspace;
use crate::error::CliError;
use crate::outputs::Outputs;

/// Steps of the demo (three jobs, the workspace, the SO-101's workspace, stacking and
/// weld, the index).
const STEPS: usize = 8;

pub(crate) fn run(
    arm: &Arm,
    a: &DemoArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let started = Instant::now();
    let opts = animation_options(a.speed)?;
    // The workspace settings are checked before anything is written.
    workspace::map_spec(arm, &a.map, workspace::DEFAULT_RESOLUTION)?;
    let bar = crate::progress::steps(STEPS as u64);
    // Every page, chart and animation lands together, or not at all.
    let mut outputs = Outputs::new();
    let out_dir = outputs.dir(&a.out, &crate::outputs::label("the demo", "-o", &a.out))?;
    let mut pages: Vec<Page> = Vec::new();
    for (k, job) in report::demo::jobs()?.into_iter().enumerate() {
        bar.set_position(k as u64);
        let name = job.name();
        let step = std::sync::Mutex::new(String::new());
        let p = page(
            arm,
            job,
            &out_dir.join(&name),
            report::demo::up(),
            &opts,
            &|m| {
                if let Ok(mut s) = step.lock() {
                    *s = m.to_string();
                }
                bar.set_message(m.to_string());
            },
            &|done, all| {
                if let Ok(s) = step.lock() {
                    bar.set_message(format!("{s} {done}/{all} frames"));
                }
            },
        );
        let mut p = match outputs.check(p.map_err(CliError::from)) {
            Ok(p) => p,
            Err(e) => {
                bar.finish_and_clear();
                return Err(e);
            }
        };
        p.index = outputs.dest(&p.index);
        pages.push(p);
    }
    bar.set_position(3);
    bar.set_message("workspace report");
    let ws_dir = a.out.join("workspace");
    // The workspace command stages its own files into the demo's staged directory.
    let ws_args = WorkspaceArgs {
        map: a.map.clone(),
        heights: "0.02,0.1,0.2".to_string(),
        pitch_tolerance: 0.0,
        out: out_dir.join("workspace"),
        up: report::demo::up(),
    };
    // Counted into the step's message, so that the bar keeps its `[k/n]`.
    let ws = workspace::make_counted(
        arm,
        &ws_args,
        Some(&|done, all| {
            if done % 64 == 0 || done == all {
                bar.set_message(if done == all {
                    "workspace report: views and charts".to_string()
                } else {
                    format!("workspace report {done}/{all} cells")
                });
            }
        }),
    );
    let mut ws = match outputs.check(ws) {
        Ok(ws) => ws,
        Err(e) => {
            bar.finish_and_clear();
            return Err(e);
        }
    };
    ws.unstage(|text| outputs.unstage(text));
    bar.set_position(4);
    bar.set_message("the SO-101's workspace");
    let (so101, so101_map) = match outputs.check(so101_workspace(a, &out_dir)) {
        Ok(made) => made,
        Err(e) => {
            bar.finish_and_clear();
            return Err(e);
        }
    };
    bar.set_position(5);
    bar.set_message("the SO-101's stacking");
    let task = report::demo::so101_task()?;
    let weld_job = report::demo::so101_weld_job()?;
    let mut so101_pages = Vec::new();
    for which in 0..2 {
        let step = std::sync::Mutex::new(String::new());
        let progress = |m: &str| {
            if let Ok(mut s) = step.lock() {
                *s = m.to_string();
            }
            bar.set_message(m.to_string());
        };
        let frames = |done: usize, all: usize| {
            if let Ok(s) = step.lock() {
                bar.set_message(format!("{s} {done}/{all} frames"));
            }
        };
        let page = if which == 0 {
            report::demo::so101_stacking_page(
                &so101,
                &task,
                &out_dir.join(&task.name),
                &opts,
                &progress,
                &frames,
            )
        } else {
            bar.set_position(6);
            report::demo::so101_weld_page(
                &so101,
                &weld_job,
                &out_dir.join(&weld_job.name),
                &opts,
                &progress,
                &frames,
            )
        };
        let mut page = match outputs.check(page.map_err(CliError::from)) {
            Ok(p) => p,
            Err(e) => {
                bar.finish_and_clear();
                return Err(e);
            }
        };
        page.index = outputs.dest(&page.index);
        so101_pages.push(page);
    }
    bar.set_position(7);
    bar.set_message("index");
    let elapsed = started.elapsed().as_secs_f64();
    let index = report::demo::index(
        arm,
        &pages,
        &ws.analysis.map.summary(),
        (&so101, &so101_map, &so101_pages),
        elapsed,
        &out_dir,
    );
    match &index {
        Ok(_) => {
            bar.set_message("done");
            crate::progress::finish(&bar);
        }
        Err(_) => bar.finish_and_clear(),
    }
    let index = outputs.dest(&outputs.check(index)?);
    let written = outputs.commit()?;
    if json {
        let doc = serde_json::json!({
            "index": index.display().to_string(),
            "pages": pages.iter().map(Page::to_json).collect::<Vec<_>>(),
            "workspace": ws.json(),
            "so101_workspace": {
                "index": a.out.join(report::demo::SO101_DIR).join("index.html").display().to_string(),
                "map": &so101_map,
            },
            "so101_pages": so101_pages.iter().map(Page::to_json).collect::<Vec<_>>(),
            "elapsed_s": elapsed,
            "written": crate::outputs::written_json(&written),
        });
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    for p in &pages {
        writeln!(out, "{}: {}", p.name, p.index.display())?;
    }
    writeln!(out, "workspace: {}", ws_dir.join("index.html").display())?;
    writeln!(
        out,
        "{} workspace: {}",
        so101.name,
        a.out
            .join(report::demo::SO101_DIR)
            .join("index.html")
            .display()
    )?;
    for p in &so101_pages {
        writeln!(out, "{}: {}", p.name, p.index.display())?;
    }
    writeln!(out, "demo: {} ({elapsed:.1} s)", index.display())?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}

/// The SO-101's workspace (the demo's second arm), at the demo's resolution and pitch step,
/// written into `out_dir`'s [`report::demo::SO101_DIR`].
fn so101_workspace(
    a: &DemoArgs,
    out_dir: &std::path::Path,
) -> Result<(arm::chain::ChainArm, planning::chain_workspace::ChainMap), CliError> {
    let so101 = report::demo::so101()?;
    let resolution_m = match &a.map.resolution {
        Some(r) => crate::parse::length("--resolution", r)?
            .max(planning::chain_workspace::MIN_RESOLUTION_M),
        None => crate::parse::length("--resolution", workspace::DEFAULT_RESOLUTION)?,
    };
    let spec = planning::chain_workspace::ChainMapSpec {
        resolution_m,
        pitch_step_rad: a.map.pitch_step.to_radians(),
        heights_m: report::demo::SO101_HEIGHTS_M.to_vec(),
        mounting_plane: true,
    };
    let t0 = Instant::now();
    let map = planning::chain_workspace::ChainMap::compute(&so101, &spec, &|| {}).map_err(|e| {
        CliError::BadArgument {
            flag: "--resolution",
            reason: e.to_string(),
        }
    })?;
    report::workspace::chain_page(
        &so101,
        &map,
        t0.elapsed().as_secs_f64(),
        report::demo::up(),
        &out_dir.join(report::demo::SO101_DIR),
    )?;
    Ok((so101, map))
}
