#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! The 3D animation: the solids handed to the renderer follow forward kinematics, carried
//! objects move rigidly with the tool frame between grasp and release, the camera frames
//! the work (and a weld's seam in close-up), place targets are drawn as outlines in their
//! objects' colours, shadows and drop lines lie under what casts them, the GIF and the key
//! frame strip decode with the promised frames and sizes, and the bytes are the same on
//! every run and for every number of threads.

use std::path::{Path, PathBuf};

use arm::{Arm, JOINT_COUNT};
use nalgebra::{Isometry3, Vector3};
use program::Program;
use report::{
    AnimationOptions, Camera, CarriedObject, Caster, FINGER_THICKNESS_M, Framing, Link, Overlay,
    OverlaySim, POINT_MARK_M, Part, ReportError, Scene, Shape, Solid, TARGET_MARGIN_M, View,
    animate_gif, fit_camera, frame_times, key_frame_strip, keyframe_label, scenes,
};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn stacking() -> Program {
    Program::read(&root().join("programs/stacking.csv"), &Arm::nominal()).unwrap()
}

/// The stacking task's objects: (pick point, place point, width) \[m\].
fn stacking_objects() -> Vec<(Vector3<f64>, Vector3<f64>, f64)> {
    let text = std::fs::read_to_string(root().join("programs/stacking.toml")).unwrap();
    let task: toml::Table = toml::from_str(&text).unwrap();
    let point = |v: &toml::Value| {
        let a = v.as_array().unwrap();
        Vector3::from_iterator(a.iter().map(|x| x.as_float().unwrap()))
    };
    task["object"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                point(&o["pick"]),
                point(&o["place"]),
                o["width_m"].as_float().unwrap(),
            )
        })
        .collect()
}

fn stacking_overlay() -> Overlay {
    Overlay {
        objects: stacking_objects()
            .iter()
            .map(|&(pick, place, width)| CarriedObject {
                size_m: width,
                start: pick,
                target: Some(place),
            })
            .collect(),
        ..Overlay::default()
    }
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("animation-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Small and fast: few frames, a small picture.
fn quick() -> AnimationOptions {
    AnimationOptions {
        view: View::Iso,
        framing: Framing::Work,
        fps: 5.0,
        speed: 8.0,
        size: (200, 150),
    }
}

fn close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
    (a - b).norm() <= tol
}

fn only(scene: &Scene, part: Part) -> Solid {
    let v: Vec<&Solid> = scene.solids.iter().filter(|s| s.part == part).collect();
    assert_eq!(v.len(), 1, "{part:?}");
    *v[0]
}

fn angles(arm: &Arm, ticks: &[f64; 6]) -> [f64; JOINT_COUNT] {
    std::array::from_fn(|i| arm.joints[i].angle(ticks[i]))
}

#[test]
fn the_solids_follow_forward_kinematics_at_sampled_times() {
    let arm = Arm::nominal();
    let p = stacking();
    let end = p.duration_s();
    // 60 evenly spread times and every keyframe (the gripper fully open and closed).
    let mut times: Vec<f64> = (0..60).map(|i| end * f64::from(i) / 59.0).collect();
    times.extend(p.keyframes.iter().map(|k| k.time_s));
    times.sort_by(f64::total_cmp);
    let all = scenes(&arm, &p, &stacking_overlay(), &times);
    assert_eq!(all.len(), times.len());
    let g = arm.geometry;
    let mut gaps_seen = (f64::INFINITY, 0.0f64);
    for (scene, &t) in all.iter().zip(&times) {
        let ticks = p.ticks_at(t);
        let q = angles(&arm, &ticks);
        let j = arm.joint_points(&q);
        let tool = arm.tool_pose(&q);
        let tool_point = tool.translation.vector;
        let (y_t, z_t) = (tool.rotation * Vector3::y(), tool.rotation * Vector3::z());
        let ends = |part| only(scene, part).axis_ends();
        let check = |part: Part, want: [Vector3<f64>; 2]| {
            let got = ends(part);
            for k in 0..2 {
                assert!(
                    close(&got[k], &want[k], 1e-9),
                    "t = {t}: {part:?} end {k} at {:?}, FK says {:?}",
                    got[k],
                    want[k]
                );
            }
        };
        let base_top = Vector3::new(0.0, 0.0, g.h_sk1);
        check(Part::Arm(Link::Base), [Vector3::zeros(), base_top]);
        check(Part::Arm(Link::ShoulderOffset), [base_top, j[0]]);
        check(Part::Arm(Link::UpperArm), [j[0], j[1]]);
        check(Part::Arm(Link::Forearm), [j[1], j[2]]);
        check(Part::Arm(Link::Wrist), [j[2], j[3]]);
        check(Part::Arm(Link::Hand), [j[3], j[3] + z_t * g.l_cl4]);
        assert!(close(&j[4], &tool_point, 1e-12));
        // The fingers: from the gripper base to the tool point, their inner faces the
        // gripper gap apart along y_T, centred on the tool axis.
        let fingers: Vec<&Solid> = scene
            .solids
            .iter()
            .filter(|s| matches!(s.part, Part::Arm(Link::FingerMinus | Link::FingerPlus)))
            .collect();
        assert_eq!(fingers.len(), 2);
        let tips = [fingers[0].axis_ends()[1], fingers[1].axis_ends()[1]];
        let roots = [fingers[0].axis_ends()[0], fingers[1].axis_ends()[0]];
        assert!(
            close(&((tips[0] + tips[1]) / 2.0), &tool_point, 1e-9),
            "t = {t}"
        );
        assert!(close(
            &((roots[0] + roots[1]) / 2.0),
            &(j[3] + z_t * g.l_cl4),
            1e-9
        ));
        let gap = arm.gripper.gap(ticks[5]);
        for f in &fingers {
            let Shape::Box {
                half_extents,
                rotation,
                ..
            } = f.shape
            else {
                panic!("a finger is a box");
            };
            assert!(((rotation * Vector3::y()).dot(&y_t) - 1.0).abs() < 1e-12);
            assert!((half_extents.y - FINGER_THICKNESS_M / 2.0).abs() < 1e-15);
        }
        let centres = (tips[1] - tips[0]).dot(&y_t);
        let inner = centres - FINGER_THICKNESS_M;
        assert!(
            (inner - gap).abs() < 1e-9,
            "t = {t}: fingers {inner} apart, gap {gap}"
        );
        gaps_seen = (gaps_seen.0.min(gap), gaps_seen.1.max(gap));
    }
    // The samples saw the gripper both closed on a block and fully open.
    assert!(gaps_seen.0 < 0.02 && gaps_seen.1 > 0.049, "{gaps_seen:?}");
}

#[test]
fn carried_objects_move_with_the_tool_between_grasp_and_release() {
    let arm = Arm::nominal();
    let p = stacking();
    let objects = stacking_objects();
    let overlay = stacking_overlay();
    let opts = AnimationOptions {
        fps: 10.0,
        ..AnimationOptions::default()
    };
    let times = frame_times(&p, &opts);
    let mut sim = OverlaySim::new(&overlay);
    let mut previous: Option<(Vec<Isometry3<f64>>, Option<usize>)> = None;
    // For each object: (held frames, its pose in the tool frame while held).
    let mut held: Vec<(usize, Option<Isometry3<f64>>)> = vec![(0, None); objects.len()];
    let mut grasp_order = Vec::new();
    for &t in &times {
        let state = sim.advance_to(&arm, &p, t).clone();
        let tool = arm.tool_pose(&angles(&arm, &p.ticks_at(t)));
        for (i, pose) in state.base_t_objects.iter().enumerate() {
            if state.held == Some(i) {
                let relative = tool.inverse() * pose;
                match held[i].1 {
                    None => {
                        // Grasped where it stood, at the tool point.
                        let (before, _) = previous.as_ref().unwrap();
                        assert!(close(&before[i].translation.vector, &objects[i].0, 1e-12));
                        assert!((pose.translation.vector - tool.translation.vector).norm() < 0.01);
                        grasp_order.push(i);
                        held[i].1 = Some(relative);
                    }
                    Some(r) => {
                        // Rigidly with the tool frame.
                        assert!(
                            (relative.to_homogeneous() - r.to_homogeneous()).abs().max() < 1e-9,
                            "t = {t}: object {i} slipped in the gripper"
                        );
                    }
                }
                held[i].0 += 1;
            } else if let Some((before, was_held)) = &previous {
                // Not in the gripper: it stays put (also in the frame it is let go, which
                // keeps the pose it had in the gripper).
                if *was_held != Some(i) {
                    assert_eq!(pose, &before[i], "t = {t}: object {i} moved on its own");
                }
            }
        }
        // The scene draws each object as a cube of its size at its pose.
        let scene = Scene::at(&arm, &p.ticks_at(t), &overlay, &state);
        for (i, pose) in state.base_t_objects.iter().enumerate() {
            let Shape::Box {
                centre,
                half_extents,
                ..
            } = only(&scene, Part::Object(i)).shape
            else {
                panic!("an object is a box");
            };
            assert_eq!(centre, pose.translation.vector);
            assert!((half_extents - Vector3::repeat(objects[i].2 / 2.0)).norm() < 1e-15);
        }
        previous = Some((state.base_t_objects.clone(), state.held));
    }
    assert_eq!(
        grasp_order,
        vec![0, 1, 2],
        "each block is grasped once, in task order"
    );
    // Carried for seconds (the lift, the transfer and the descent), then left at its
    // place point (within the quantisation of the planned tool points).
    let state = sim.state();
    assert_eq!(state.held, None);
    for (i, (_, place, _)) in objects.iter().enumerate() {
        assert!(
            held[i].0 as f64 / opts.fps > 2.0,
            "object {i} held {} frames",
            held[i].0
        );
        let at = state.base_t_objects[i].translation.vector;
        assert!(
            (at - place).norm() < 0.005,
            "object {i} left at {at:?}, place {place:?}"
        );
    }
}

#[test]
fn the_overlay_does_not_depend_on_the_frame_rate() {
    // The gripper closes between keyframes; a coarse frame rate still grasps every block
    // because the simulation steps through the keyframes.
    let arm = Arm::nominal();
    let p = stacking();
    let overlay = stacking_overlay();
    let end_state = |fps: f64, speed: f64| {
        let opts = AnimationOptions {
            fps,
            speed,
            ..AnimationOptions::default()
        };
        let mut sim = OverlaySim::new(&overlay);
        for t in frame_times(&p, &opts) {
            sim.advance_to(&arm, &p, t);
        }
        sim.state().base_t_objects.clone()
    };
    let fine = end_state(25.0, 1.0);
    let coarse = end_state(1.0, 10.0);
    for (a, b) in fine.iter().zip(&coarse) {
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-9);
    }
}

#[test]
fn a_welding_wire_sticks_out_along_x_t_and_its_tip_leaves_a_trace() {
    let arm = Arm::nominal();
    let p = stacking();
    let seam = vec![
        Vector3::new(0.25, -0.05, 0.02),
        Vector3::new(0.25, 0.05, 0.02),
    ];
    let overlay = Overlay {
        seam: Some(seam.clone()),
        wire_stick_out_m: Some(0.03),
        ..Overlay::default()
    };
    let times = [0.0, 5.0, 10.0];
    let all = scenes(&arm, &p, &overlay, &times);
    for (k, (scene, &t)) in all.iter().zip(&times).enumerate() {
        let tool = arm.tool_pose(&angles(&arm, &p.ticks_at(t)));
        let tip = tool.translation.vector + tool.rotation * Vector3::x() * 0.03;
        let wire = only(scene, Part::Wire);
        let Shape::Cylinder { start, end, .. } = wire.shape else {
            panic!("the wire is a cylinder");
        };
        assert!(close(&start, &tool.translation.vector, 1e-12));
        assert!(close(&end, &tip, 1e-12));
        let lines: Vec<_> = scene.lines.iter().map(|l| l.part).collect();
        assert_eq!(lines, vec![Part::Seam, Part::WireTrace]);
        assert_eq!(scene.lines[0].points, seam);
        let trace = &scene.lines[1].points;
        assert!(
            close(trace.last().unwrap(), &tip, 1e-12),
            "the trace ends at the tip"
        );
        if k > 0 {
            assert!(
                trace.len() > all[k - 1].lines[1].points.len(),
                "the trace grows"
            );
        }
    }
}

#[test]
fn frames_run_from_zero_to_the_end_at_the_delay_actually_used() {
    let p = stacking();
    let opts = AnimationOptions::default();
    assert_eq!(opts.frame_delay_cs(), 4);
    let t = frame_times(&p, &opts);
    assert_eq!(t[0], 0.0);
    assert_eq!(*t.last().unwrap(), p.duration_s());
    assert!((t[1] - 0.04).abs() < 1e-12);
    assert_eq!(t.len(), (p.duration_s() / 0.04).ceil() as usize + 1);
    // 30 fps cannot be a GIF delay: 3 cs is used, and the frames are 0.03 s apart.
    let thirty = AnimationOptions {
        fps: 30.0,
        speed: 2.0,
        ..opts
    };
    assert_eq!(thirty.frame_delay_cs(), 3);
    assert!((frame_times(&p, &thirty)[1] - 0.06).abs() < 1e-12);
    // The label is that of the keyframe that ends the move under way.
    assert_eq!(keyframe_label(&p, 0.0), p.keyframes[0].label);
    assert_eq!(keyframe_label(&p, 1.0), p.keyframes[1].label);
    assert_eq!(
        keyframe_label(&p, p.keyframes[1].time_s),
        p.keyframes[1].label
    );
    assert_eq!(keyframe_label(&p, 1e6), p.keyframes.last().unwrap().label);
}

fn decode_gif(path: &Path) -> (u16, u16, Vec<u16>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let (w, h) = (decoder.width(), decoder.height());
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert!(frame.left + frame.width <= w && frame.top + frame.height <= h);
        delays.push(frame.delay);
    }
    (w, h, delays)
}

#[test]
fn the_gif_decodes_with_the_promised_frames_and_size() {
    let arm = Arm::nominal();
    let p = stacking();
    let dir = scratch("gif");
    let path = dir.join("sub/stacking.gif");
    let opts = quick();
    let s = animate_gif(&arm, &p, &stacking_overlay(), &opts, &path).unwrap();
    assert_eq!(s.file, path);
    assert_eq!(s.frames, frame_times(&p, &opts).len());
    assert_eq!(s.frame_delay_cs, 20);
    assert_eq!(s.size, (200, 150));
    assert!((s.playback_s - s.frames as f64 * 0.2).abs() < 1e-9);
    let (w, h, delays) = decode_gif(&path);
    assert_eq!((u32::from(w), u32::from(h)), s.size);
    assert_eq!(delays.len(), s.frames);
    assert!(delays.iter().all(|&d| d == 20));
}

#[test]
fn the_strip_decodes_with_the_promised_size() {
    let arm = Arm::nominal();
    let p = stacking();
    let path = scratch("strip").join("keyframes.png");
    let opts = quick();
    let s = key_frame_strip(&arm, &p, &stacking_overlay(), &opts, &path).unwrap();
    assert_eq!(s.keyframes.len(), 6);
    assert_eq!(s.keyframes[0], 0);
    assert_eq!(*s.keyframes.last().unwrap(), p.keyframes.len() - 1);
    assert_eq!(s.times_s[5], p.duration_s());
    assert_eq!(s.grid, (2, 3));
    assert_eq!(s.size, (400, 450));
    let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), s.size);
}

#[test]
fn rendering_twice_and_on_any_number_of_threads_gives_the_same_bytes() {
    let arm = Arm::nominal();
    let p = stacking();
    let overlay = stacking_overlay();
    let dir = scratch("deterministic");
    let opts = AnimationOptions {
        view: View::Top,
        ..quick()
    };
    let render = |name: &str, threads: usize| {
        let path = dir.join(name);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| animate_gif(&arm, &p, &overlay, &opts, &path))
            .unwrap();
        let strip = dir.join(format!("{name}.png"));
        pool.install(|| key_frame_strip(&arm, &p, &overlay, &opts, &strip))
            .unwrap();
        (
            std::fs::read(&path).unwrap(),
            std::fs::read(&strip).unwrap(),
        )
    };
    let a = render("a.gif", 2);
    let b = render("b.gif", 2);
    let c = render("c.gif", 1);
    assert!(a == b, "two runs differ");
    assert!(a == c, "one thread and two differ");
}

#[test]
fn bad_options_are_errors_naming_the_file_and_write_nothing() {
    let arm = Arm::nominal();
    let p = stacking();
    let dir = scratch("bad-options");
    for opts in [
        AnimationOptions {
            fps: 0.0,
            ..quick()
        },
        AnimationOptions {
            fps: 60.0,
            ..quick()
        },
        AnimationOptions {
            speed: -1.0,
            ..quick()
        },
        AnimationOptions {
            size: (10, 10),
            ..quick()
        },
    ] {
        let path = dir.join("x.gif");
        let e = animate_gif(&arm, &p, &Overlay::default(), &opts, &path).unwrap_err();
        assert!(matches!(e, ReportError::Draw { .. }), "{e}");
        assert!(e.to_string().contains("x.gif"), "{e}");
        assert!(!path.exists());
        let e = key_frame_strip(&arm, &p, &Overlay::default(), &opts, &dir.join("x.png"));
        assert!(e.is_err());
        assert!(!dir.join("x.png").exists());
    }
}

#[test]
fn every_view_renders() {
    let arm = Arm::nominal();
    let p = stacking();
    let dir = scratch("views");
    for view in [View::Iso, View::Side, View::Top] {
        let opts = AnimationOptions {
            view,
            speed: 40.0,
            ..quick()
        };
        let path = dir.join(format!("{}.png", view.name()));
        key_frame_strip(&arm, &p, &stacking_overlay(), &opts, &path).unwrap();
        assert!(path.exists());
    }
}

/// Every corner of every face of the scene's solids \[m\].
fn solid_points(scene: &Scene) -> Vec<Vector3<f64>> {
    scene
        .solids
        .iter()
        .flat_map(|s| match s.shape {
            Shape::Box {
                centre,
                rotation,
                half_extents: h,
            } => (0..8)
                .map(|i| {
                    let s = |bit: usize, v: f64| if i & bit == 0 { -v } else { v };
                    centre + rotation * Vector3::new(s(1, h.x), s(2, h.y), s(4, h.z))
                })
                .collect::<Vec<_>>(),
            Shape::Cylinder { start, end, .. } => vec![start, end],
        })
        .collect()
}

fn holds(cam: &Camera, p: &Vector3<f64>) -> bool {
    let inside = |v: f64, (a, b): (f64, f64)| v >= a - 1e-9 && v <= b + 1e-9;
    inside(p.x, cam.x) && inside(p.y, cam.y) && inside(p.z, cam.z)
}

#[test]
fn the_work_camera_holds_the_moving_arm_the_objects_and_their_targets() {
    let arm = Arm::nominal();
    let p = stacking();
    let overlay = stacking_overlay();
    let opts = AnimationOptions::default();
    assert_eq!(opts.framing, Framing::Work);
    let cam = fit_camera(&arm, &p, &overlay, &opts);
    // The GIF's frame rate does not move the camera (the GIF and the strip share it).
    let coarse = AnimationOptions { fps: 2.0, ..opts };
    assert_eq!(fit_camera(&arm, &p, &overlay, &coarse), cam);
    // The work: from the end of the first move to the start of the last, every 0.1 s
    // (off the camera's own 10 Hz samples) and at every keyframe.
    let k = &p.keyframes;
    let (from, to) = (k[1].time_s, k[k.len() - 2].time_s);
    let mut times: Vec<f64> = (0..)
        .map(|i| from + 0.05 + 0.1 * f64::from(i))
        .take_while(|&t| t < to)
        .collect();
    times.extend(k[1..k.len() - 1].iter().map(|f| f.time_s));
    times.sort_by(f64::total_cmp);
    let mut below = 0.0f64;
    for (scene, t) in scenes(&arm, &p, &overlay, &times).iter().zip(&times) {
        for q in solid_points(scene) {
            // A fingertip's corner may dip a few millimetres below the mounting plane at
            // a grasp near it; the box's floor stays at z = 0 and cuts it there.
            let lifted = Vector3::new(q.x, q.y, q.z.max(0.0));
            assert!(holds(&cam, &lifted), "t = {t}: {q:?} outside {cam:?}");
            below = below.max(-q.z);
        }
    }
    assert!(below < 0.005, "{below} m below the floor");
    assert_eq!(cam.z.0, 0.0);
    for (pick, place, width) in stacking_objects() {
        for c in [pick, place] {
            for d in [-1.0, 1.0] {
                let corner = c + Vector3::repeat(d * width / 2.0);
                assert!(holds(&cam, &corner), "{corner:?} outside {cam:?}");
            }
        }
    }
    // The parked pose is not what the camera frames: the box ends below the tool point
    // at home, which the camera of everything holds.
    let home = arm
        .tool_pose(&angles(&arm, &k[0].ticks.map(f64::from)))
        .translation
        .vector;
    assert!(home.z > cam.z.1 + 0.1, "home {home:?}, box {cam:?}");
    let all = fit_camera(
        &arm,
        &p,
        &overlay,
        &AnimationOptions {
            framing: Framing::All,
            ..opts
        },
    );
    assert!(holds(&all, &home));
}

/// The weld-line job's seam, sampled as `animate --weld` does, and its wire.
fn weld_line_overlay() -> Overlay {
    let text = std::fs::read_to_string(root().join("programs/weld-line.toml")).unwrap();
    let job: toml::Table = toml::from_str(&text).unwrap();
    let point = |v: &toml::Value| {
        let a = v.as_array().unwrap();
        Vector3::from_iterator(a.iter().map(|x| x.as_float().unwrap()))
    };
    let (from, to) = (point(&job["seam"]["from"]), point(&job["seam"]["to"]));
    Overlay {
        seam: Some(
            (0..=100)
                .map(|i| from + (to - from) * (f64::from(i) / 100.0))
                .collect(),
        ),
        wire_stick_out_m: Some(job["wire"]["stick_out_m"].as_float().unwrap()),
        ..Overlay::default()
    }
}

#[test]
fn the_seam_close_up_spans_a_quarter_of_the_picture() {
    let arm = Arm::nominal();
    let p = Program::read(&root().join("programs/weld-line.csv"), &arm).unwrap();
    let overlay = weld_line_overlay();
    assert_eq!(Framing::for_overlay(&overlay), Framing::Seam);
    let seam = overlay.seam.clone().unwrap();
    let (a, b) = (seam[0], *seam.last().unwrap());
    let size = (640, 480);
    let on_screen = |framing: Framing| {
        let opts = AnimationOptions {
            framing,
            ..AnimationOptions::default()
        };
        let cam = fit_camera(&arm, &p, &overlay, &opts);
        assert!(seam.iter().all(|q| holds(&cam, q)), "{framing:?}: {cam:?}");
        let (pa, pb) = (cam.project(size, &a), cam.project(size, &b));
        for q in [pa, pb] {
            assert!(q.0 >= 0 && q.0 < 640 && q.1 >= 0 && q.1 < 480, "{q:?}");
        }
        f64::from(pb.0 - pa.0).hypot(f64::from(pb.1 - pa.1))
    };
    let close = on_screen(Framing::Seam);
    let work = on_screen(Framing::Work);
    // The 100 mm seam, seen obliquely, spans more than a quarter of the picture's width
    // in close-up (whose box also holds the wire and the fingers whole from the approach
    // to the retreat), and well over twice what it spans in the view of the whole arm.
    assert!(close > 0.27 * 640.0, "the seam spans {close:.0} px");
    assert!(
        close > 2.4 * work,
        "close-up {close:.0} px, work {work:.0} px"
    );
}

#[test]
fn a_target_is_drawn_as_an_outline_where_it_projects_and_a_shadow_under_a_raised_object() {
    let arm = Arm::nominal();
    let p = stacking();
    let (size_m, target) = (0.03, Vector3::new(0.25, 0.1, 0.03));
    // A second object floats where nothing grasps it, to cast a shadow in the open.
    let floating = Vector3::new(0.12, 0.12, 0.08);
    let overlay = Overlay {
        objects: vec![
            CarriedObject {
                size_m,
                start: Vector3::new(0.2, -0.12, 0.015),
                target: Some(target),
            },
            CarriedObject {
                size_m,
                start: floating,
                target: None,
            },
        ],
        ..Overlay::default()
    };
    let opts = AnimationOptions {
        size: (640, 480),
        ..quick()
    };
    let path = scratch("target").join("keyframes.png");
    let s = key_frame_strip(&arm, &p, &overlay, &opts, &path).unwrap();
    let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let width = s.size.0 as i32;
    // The first tile: the arm at home, clear of the target.
    let pixel = |(x, y): (i32, i32)| {
        let i = (y * width + x) as usize * 3;
        (buf[i], buf[i + 1], buf[i + 2])
    };
    let red = (210, 50, 45);
    let near =
        |q: (i32, i32)| (-1..=1).any(|dy| (-1..=1).any(|dx| pixel((q.0 + dx, q.1 + dy)) == red));
    let cam = fit_camera(&arm, &p, &overlay, &opts);
    let h = size_m / 2.0 + TARGET_MARGIN_M;
    // The top face's edges all face a viewer above: each is drawn, in red, where the
    // camera projects its midpoint.
    let top = |dx: f64, dy: f64| target + Vector3::new(dx * h, dy * h, h + TARGET_MARGIN_M);
    for mid in [top(0.0, -1.0), top(1.0, 0.0), top(0.0, 1.0), top(-1.0, 0.0)] {
        let q = cam.project(opts.size, &mid);
        assert!(near(q), "no red at {q:?}, the projection of {mid:?}");
    }
    // An outline, not a solid: most of the pixels inside its projection are not red.
    let corners: Vec<(i32, i32)> = (0..8)
        .map(|i| {
            let s = |bit: usize| if i & bit == 0 { -h } else { h };
            let lift = Vector3::z() * TARGET_MARGIN_M;
            cam.project(opts.size, &(target + lift + Vector3::new(s(1), s(2), s(4))))
        })
        .collect();
    let (x0, x1) = (
        corners.iter().map(|c| c.0).min().unwrap(),
        corners.iter().map(|c| c.0).max().unwrap(),
    );
    let (y0, y1) = (
        corners.iter().map(|c| c.1).min().unwrap(),
        corners.iter().map(|c| c.1).max().unwrap(),
    );
    let inside = (x1 - x0 + 1) * (y1 - y0 + 1);
    let red_px = (y0..=y1)
        .flat_map(|y| (x0..=x1).map(move |x| (x, y)))
        .filter(|&q| pixel(q) == red)
        .count();
    assert!(inside > 100, "the target is {inside} px");
    // The floating object's shadow lies on the floor below it (beside its drop line),
    // and the object is drawn over what is behind it, not in the shadow's colour.
    let shadow = (184, 184, 194);
    let foot = cam.project(opts.size, &Vector3::new(floating.x, floating.y, 0.0));
    assert_eq!(pixel((foot.0 + 4, foot.1)), shadow, "at {foot:?}");
    let up = cam.project(opts.size, &(floating + Vector3::z() * (size_m / 2.0)));
    assert_ne!(pixel(up), shadow, "at {up:?}");
    let green = (50, 165, 70);
    assert!(
        (-2..=2).any(|d| pixel((up.0 + d, up.1)).1 > pixel((up.0 + d, up.1)).0),
        "no green at {up:?}: {:?} (the object is {green:?})",
        pixel(up)
    );
    assert!(
        red_px > 0 && (red_px as f64) < 0.4 * f64::from(inside),
        "{red_px} of {inside} px red"
    );
}

#[test]
fn shadows_and_drop_lines_lie_on_the_floor_under_what_casts_them() {
    let arm = Arm::nominal();
    let p = stacking();
    let overlay = stacking_overlay();
    let end = p.duration_s();
    let times: Vec<f64> = (0..80).map(|i| end * f64::from(i) / 79.0).collect();
    let mut raised = 0;
    for (scene, &t) in scenes(&arm, &p, &overlay, &times).iter().zip(&times) {
        let casters: Vec<Caster> = scene.guides.iter().map(|g| g.caster).collect();
        assert_eq!(
            casters,
            vec![
                Caster::Object(0),
                Caster::Object(1),
                Caster::Object(2),
                Caster::ToolPoint
            ]
        );
        for g in &scene.guides {
            assert!(g.shadow.len() >= 3);
            assert!(g.shadow.iter().all(|c| c.z == 0.0), "t = {t}: {g:?}");
            // What casts it: the object's centre and lowest point, or the tool point.
            let (centre, lowest, area) = match g.caster {
                Caster::Object(i) => {
                    let solid = only(scene, Part::Object(i));
                    let Shape::Box { centre, .. } = solid.shape else {
                        panic!("an object is a box");
                    };
                    let low = solid_points(&Scene {
                        solids: vec![solid],
                        ..Scene::default()
                    })
                    .iter()
                    .map(|q| q.z)
                    .fold(f64::INFINITY, f64::min);
                    (centre, low, overlay.objects[i].size_m.powi(2))
                }
                _ => {
                    let tool = arm.tool_pose(&angles(&arm, &p.ticks_at(t)));
                    let q = tool.translation.vector;
                    (q, q.z, POINT_MARK_M.powi(2))
                }
            };
            // The shadow is under it: a convex polygon around its centre's foot, at
            // least as large as its face (a footprint) or the point's mark.
            let n = g.shadow.len();
            let mut twice_area = 0.0;
            for j in 0..n {
                let (a, b) = (g.shadow[j], g.shadow[(j + 1) % n]);
                let turn = (b - a).xy().perp(&(centre - a).xy());
                assert!(turn > 0.0, "t = {t}: {:?} outside its shadow", g.caster);
                twice_area += a.xy().perp(&b.xy());
            }
            assert!(twice_area / 2.0 >= area * (1.0 - 1e-9), "t = {t}");
            match g.drop {
                Some([top, foot]) => {
                    assert!((top - Vector3::new(centre.x, centre.y, lowest)).norm() < 1e-12);
                    assert!((foot - Vector3::new(centre.x, centre.y, 0.0)).norm() < 1e-12);
                    assert_eq!(foot.z, 0.0);
                    if matches!(g.caster, Caster::Object(_)) && lowest > 0.005 {
                        raised += 1;
                    }
                }
                None => assert!(lowest <= 1e-4, "t = {t}: no drop line from {lowest} m"),
            }
        }
    }
    // The blocks were seen in the air (carried, stacked), with their drop lines.
    assert!(raised > 10, "{raised} raised blocks");
}

#[test]
fn the_animation_and_its_strip_as_json_name_both_files_and_every_number() {
    let gif = report::AnimationSummary {
        file: PathBuf::from("r/animation.gif"),
        frames: 10,
        frame_delay_cs: 4,
        playback_fps: 25.0,
        speed: 2.0,
        size: (640, 480),
        program_s: 0.8,
        playback_s: 0.4,
    };
    let strip = report::StripSummary {
        file: PathBuf::from("r/animation-keyframes.png"),
        keyframes: vec![0, 3],
        times_s: vec![0.0, 0.8],
        grid: (2, 1),
        size: (640, 240),
    };
    let j = gif.to_json(&strip);
    assert_eq!(j["gif"], "r/animation.gif");
    assert_eq!(j["strip"], "r/animation-keyframes.png");
    assert_eq!(
        (j["frames"].as_u64(), j["frame_delay_cs"].as_u64()),
        (Some(10), Some(4))
    );
    assert_eq!(j["size_px"], serde_json::json!([640, 480]));
    assert_eq!(j["strip_size_px"], serde_json::json!([640, 240]));
    assert_eq!(j["strip_keyframes"], serde_json::json!([0, 3]));
    assert_eq!(j["strip_times_s"], serde_json::json!([0.0, 0.8]));
    assert_eq!(
        (j["speed"].as_f64(), j["playback_s"].as_f64()),
        (Some(2.0), Some(0.4))
    );
    // In words.
    assert_eq!(
        gif.to_string(),
        "r/animation.gif: 10 frames of 640×480 px, 40 ms each (25.0 fps), 2× speed: 0.80 s of program in 0.40 s"
    );
    assert_eq!(
        strip.to_string(),
        "r/animation-keyframes.png: 2 key frames (640×240 px) at t = 0.00, 0.80 s"
    );
}

/// The corners of a solid \[m\]: a box's eight, a cylinder's ends pushed out by its radius
/// along every base axis.
fn corners(solid: &Solid) -> Vec<Vector3<f64>> {
    match solid.shape {
        Shape::Box {
            centre,
            rotation,
            half_extents: h,
        } => (0..8)
            .map(|i| {
                let s = |bit: usize, v: f64| if i & bit == 0 { -v } else { v };
                centre + rotation * Vector3::new(s(1, h.x), s(2, h.y), s(4, h.z))
            })
            .collect(),
        Shape::Cylinder { start, end, radius } => [start, end]
            .into_iter()
            .flat_map(|p| {
                [Vector3::x(), Vector3::y(), Vector3::z()]
                    .into_iter()
                    .flat_map(move |a| [p + a * radius, p - a * radius])
            })
            .collect(),
    }
}

#[test]
fn the_seam_close_up_draws_whole_solids_only_and_the_wire_in_every_frame() {
    let arm = Arm::nominal();
    let p = Program::read(&root().join("programs/weld-line.csv"), &arm).unwrap();
    let overlay = weld_line_overlay();
    let opts = AnimationOptions {
        framing: Framing::Seam,
        ..quick()
    };
    let cam = fit_camera(&arm, &p, &overlay, &opts);
    assert_eq!(cam.crossing, report::Crossing::LeftOut);
    // It shows the work: from the end of the move out of home to the start of the move
    // back, where the arm is in its box.
    let times = frame_times(&p, &opts);
    let k = &p.keyframes;
    assert_eq!(times[0], k[1].time_s);
    assert_eq!(*times.last().unwrap(), k[k.len() - 2].time_s);
    assert_eq!(
        report::shown_span(&p, &opts),
        (k[1].time_s, k[k.len() - 2].time_s)
    );
    let mut left_out = 0;
    for (t, scene) in times.iter().zip(scenes(&arm, &p, &overlay, &times)) {
        let drawn = report::drawn_solids(&cam, &scene);
        for s in &drawn {
            for c in corners(s) {
                assert!(
                    cam.holds(&c, 1e-6),
                    "t = {t}: {:?} is drawn but reaches {c:?} outside {cam:?}",
                    s.part
                );
            }
        }
        left_out += scene.solids.len() - drawn.len();
        // The wire and the fingers holding it are drawn at every frame.
        for part in [Part::Wire, Part::Arm(Link::FingerMinus)] {
            assert!(
                drawn.iter().any(|s| s.part == part),
                "t = {t}: no {part:?} in the close-up"
            );
        }
    }
    // The rest of the arm crosses the walls: it is left out, not cut.
    assert!(left_out > 0);
    // A camera framed on the work cuts instead, and draws every solid.
    let work = fit_camera(&arm, &p, &overlay, &quick());
    assert_eq!(work.crossing, report::Crossing::Cut);
    let scene = &scenes(&arm, &p, &overlay, &[0.0])[0];
    assert_eq!(report::drawn_solids(&work, scene).len(), scene.solids.len());
}

#[test]
fn the_seam_close_up_holds_the_seam_inside_the_picture_and_from_above_spans_half_of_it() {
    let arm = Arm::nominal();
    let p = Program::read(&root().join("programs/weld-line.csv"), &arm).unwrap();
    let overlay = weld_line_overlay();
    let seam = overlay.seam.clone().unwrap();
    let size = (640, 480);
    let margin = 8;
    for view in [View::Iso, View::Side, View::Top] {
        let opts = AnimationOptions {
            view,
            framing: Framing::Seam,
            ..AnimationOptions::default()
        };
        let cam = fit_camera(&arm, &p, &overlay, &opts);
        let px: Vec<(i32, i32)> = seam.iter().map(|q| cam.project(size, q)).collect();
        for q in &px {
            assert!(
                q.0 >= margin && q.0 < 640 - margin && q.1 >= margin && q.1 < 480 - margin,
                "{view:?}: a seam point at {q:?}"
            );
        }
        if view == View::Top {
            // Seen from above the 100 mm seam runs along y: the view turns so that it
            // runs across the picture, and spans more than half its width.
            assert!(cam.turned());
            let xs = px.iter().map(|q| q.0);
            let span = xs.clone().max().unwrap() - xs.min().unwrap();
            assert!(span > 320, "the seam spans {span} px of 640");
        }
    }
}

#[test]
fn the_strip_labels_read_at_eleven_pixels_where_a_page_shows_it() {
    // A page is at most 72 em (1152 px at 16 px) wide, and shows the strip within it.
    let page_px = 1152.0;
    let strip_px = (report::STRIP_COLUMNS as u32 * AnimationOptions::default().size.0) as f64;
    let shown = f64::from(report::LABEL_PX) * (page_px / strip_px).min(1.0);
    assert!(shown >= 11.0, "labels read at {shown:.1} px");
}
