//! `pioneer-arm animate program.csv`: the program as a 3D animation of the arm (GIF) and a
//! PNG strip of key frames (the paper's Figs. 7 and 9), for the Pioneer and a chain arm.

use std::io::Write;
use std::path::{Path, PathBuf};

use planning::pick_place::Task;
use report::{AnimationOptions, Framing, Overlay, View};

use crate::Outcome;
use crate::args::{AnimateArgs, FrameArg, ViewArg};
use crate::error::CliError;
use crate::outputs::{Outputs, label};

/// The GIF: `-o`, or reports/<program name>/animation.gif.
fn gif_path(a: &AnimateArgs) -> Result<PathBuf, CliError> {
    match &a.output {
        Some(p) => Ok(p.clone()),
        None => {
            let name = super::stem(&a.program, "program");
            let dir = crate::outputs::reports_dir(Path::new(""), &name, &a.program, "-o")?;
            Ok(dir.join("animation.gif"))
        }
    }
}

/// The strip: `--strip`, or <GIF name>-keyframes.png next to the GIF.
fn strip_path(a: &AnimateArgs, gif: &Path) -> PathBuf {
    a.strip.clone().unwrap_or_else(|| {
        gif.with_file_name(format!("{}-keyframes.png", super::stem(gif, "program")))
    })
}

/// Reads and checks a pick-and-place task file.
pub(crate) fn load_task(path: &Path) -> Result<Task, CliError> {
    let text = super::read_input(path)?;
    Ok(Task::from_toml_str(&text, &path.display().to_string())?)
}

fn options(a: &AnimateArgs) -> Result<AnimationOptions, CliError> {
    let opts = AnimationOptions {
        view: match a.view {
            ViewArg::Iso => View::Iso,
            ViewArg::Side => View::Side,
            ViewArg::Top => View::Top,
        },
        fps: a.fps,
        speed: a.speed,
        ..AnimationOptions::default()
    };
    if !(a.fps.is_finite() && a.fps > 0.0 && a.fps <= report::MAX_FPS) {
        return Err(CliError::BadArgument {
            flag: "--fps",
            reason: format!(
                "the frame rate must be in (0, {}] frames per second, got {:?}",
                report::MAX_FPS,
                a.fps
            ),
        });
    }
    let (slow, fast) = report::SPEED_RANGE;
    if !(a.speed >= slow && a.speed <= fast) {
        return Err(CliError::BadArgument {
            flag: "--speed",
            reason: format!(
                "the playback speed must be from {slow} to {fast} (program seconds per second of playback), got {:?}",
                a.speed
            ),
        });
    }
    opts.check().map_err(|reason| CliError::BadArgument {
        flag: "--fps",
        reason,
    })?;
    Ok(opts)
}

pub(crate) fn run<A: report::AnimatedArm>(
    arm: &A,
    a: &AnimateArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<Outcome, CliError> {
    let opts = options(a)?;
    let program = super::read_program(&a.program, arm)?;
    if let Some(other) = program.written_for_other(arm) {
        eprintln!(
            "warning: {} was {other}; animating it as it is",
            a.program.display()
        );
    }
    if matches!(a.frame, Some(FrameArg::Seam)) && a.weld.is_none() {
        return Err(CliError::BadArgument {
            flag: "--frame",
            reason: "`seam` frames a weld's seam: give the job with --weld".to_string(),
        });
    }
    let mut overlay = match (&a.task, &a.weld) {
        (Some(t), _) => {
            let mut o = report::job::task_overlay(&load_task(t)?);
            o.tool_path = Some(report::tool_path(arm, &program));
            o
        }
        (None, Some(w)) => report::job::weld_overlay(&crate::commands::weld::load_job(w)?),
        (None, None) => Overlay::default(),
    };
    let opts = AnimationOptions {
        framing: match a.frame {
            None => Framing::for_overlay(&overlay),
            Some(FrameArg::Work) => Framing::Work,
            Some(FrameArg::All) => Framing::All,
            Some(FrameArg::Seam) => Framing::Seam,
        },
        ..opts
    };
    let env = crate::commands::pick_place::environment(a.scene.as_deref(), a.deck.as_deref())?;
    overlay.boxes = env.fixed.iter().map(|f| f.shape).collect();
    opts.check_program(&program)
        .map_err(|reason| CliError::BadArgument {
            flag: "--speed",
            reason,
        })?;
    let gif = crate::outputs::as_written(&gif_path(a)?);
    let strip = crate::outputs::as_written(&strip_path(a, &gif));
    // The GIF and the strip land together, or not at all.
    let mut outputs = Outputs::new();
    let staged_gif = outputs.file(&gif, &label("the animation", "-o", &gif))?;
    let staged_strip = outputs.file(&strip, &label("the key-frame strip", "--strip", &strip))?;

    let bar = crate::progress::frames(
        "rendering",
        report::frame_times(&program, &opts).len() as u64,
    );
    let started = std::time::Instant::now();
    let animation = report::animate_gif_with_progress(
        arm,
        &program,
        &overlay,
        &opts,
        &staged_gif,
        &|done, all| {
            bar.set_length(all as u64);
            bar.set_position(done as u64);
        },
    );
    match &animation {
        Ok(_) => crate::progress::finish(&bar),
        Err(_) => bar.finish_and_clear(),
    }
    let mut animation = outputs.check(animation)?;
    let render_s = started.elapsed().as_secs_f64();
    let mut keys = outputs.check(report::key_frame_strip(
        arm,
        &program,
        &overlay,
        &opts,
        &staged_strip,
    ))?;
    let written = outputs.commit()?;
    animation.file = gif;
    keys.file = strip;

    if json {
        let mut doc = animation.to_json(&keys);
        doc["written"] = crate::outputs::written_json(&written);
        super::print_json(out, &doc)?;
        return Ok(Outcome::Success);
    }
    writeln!(out, "{animation}\n{keys}")?;
    writeln!(out, "rendered in {render_s:.2} s")?;
    crate::outputs::print_written(out, &written)?;
    Ok(Outcome::Success)
}
