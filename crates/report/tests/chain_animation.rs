#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

//! A chain arm's animation: its solids are its links' boxes where the chain's FK puts
//! them (the collision crate's, the ones the desk check measures), the camera frames
//! them, and the GIF and the strip decode with the promised frames.

use std::path::{Path, PathBuf};

use arm::chain::{BodyPlace, ChainArm};
use program::{Program, ProgramArm};
use report::{
    AnimatedArm, AnimationOptions, Caster, Link, Overlay, OverlaySim, Part, Scene, Shape,
    animate_gif, fit_camera, frame_times, key_frame_strip,
};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn so101() -> ChainArm {
    let text = std::fs::read_to_string(root().join("programs/arms/so101.toml")).unwrap();
    ChainArm::from_toml_str(&text, "so101.toml").unwrap()
}

fn plan_program(arm: &ChainArm) -> Program<u16> {
    Program::read(&root().join("programs/so101-calibration-poses.csv"), arm).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("chain-animation-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn corners(shape: &Shape) -> Vec<nalgebra::Vector3<f64>> {
    let Shape::Box {
        centre,
        rotation,
        half_extents: h,
    } = *shape
    else {
        panic!("a chain body is a box")
    };
    (0..8)
        .map(|k| {
            let s = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
            centre + rotation * nalgebra::Vector3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)
        })
        .collect()
}

/// At every keyframe of the calibration plan's program, the scene's arm is the
/// description's boxes where the arm places them (each box's corners from the arm's own
/// `body_boxes`), coloured by their place in the chain, and the tool point's guide is at
/// the tool point of the program's FK.
#[test]
fn the_scene_is_the_links_boxes_where_the_chain_puts_them() {
    let arm = so101();
    let p = plan_program(&arm);
    let overlay = Overlay::default();
    let sim = OverlaySim::new(&overlay);
    for k in &p.keyframes {
        let ticks = k.ticks.map(f64::from);
        let scene = Scene::at(&arm, &ticks, &overlay, sim.state());
        let bodies = arm.bodies();
        assert_eq!(scene.solids.len(), bodies.len());
        let q: [f64; 5] = std::array::from_fn(|j| arm.joints[j].servo.angle(ticks[j]));
        let boxes = arm.body_boxes(&q, arm.jaw_angle(ticks[5]));
        for (i, (solid, (r, c))) in scene.solids.iter().zip(&boxes).enumerate() {
            let Part::Body { index, like } = solid.part else {
                panic!("{:?}", solid.part)
            };
            assert_eq!(index, i);
            // The SO-101's seven boxes, one per link, each coloured as the Pioneer's link
            // in its place.
            let want_like = match arm.body_place(i).unwrap() {
                BodyPlace::Base => Link::Base,
                BodyPlace::Joint(0) => Link::ShoulderOffset,
                BodyPlace::Joint(1) => Link::UpperArm,
                BodyPlace::Joint(2) => Link::Forearm,
                BodyPlace::Joint(3) => Link::Wrist,
                BodyPlace::Joint(_) | BodyPlace::Tool => Link::Hand,
                BodyPlace::Jaw => Link::FingerMinus,
            };
            assert_eq!(like, want_like);
            assert_eq!(like, Link::ALL[i.min(5) + usize::from(i == 6) * 2]);
            let h = bodies[i].half_extents();
            let want: Vec<_> = (0..8)
                .map(|k| {
                    let s = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
                    c + r * nalgebra::Vector3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)
                })
                .collect();
            for (a, b) in corners(&solid.shape).iter().zip(&want) {
                assert!((a - b).norm() < 1e-12);
            }
        }
        let guide = scene
            .guides
            .iter()
            .find(|g| g.caster == Caster::ToolPoint)
            .unwrap();
        let [top, _] = guide.drop.unwrap();
        assert!((top - arm.tool_point(&ticks)).norm() < 1e-12);
    }
    // The gripper's parts: the gripper link's box and the jaw's.
    let parts = arm.gripper_parts();
    assert_eq!(parts.len(), 2, "{parts:?}");
}

/// The camera holds every corner of every box at every keyframe of the work.
#[test]
fn the_camera_frames_the_arm_at_work() {
    let arm = so101();
    let p = plan_program(&arm);
    let opts = AnimationOptions {
        speed: 20.0,
        ..AnimationOptions::default()
    };
    let overlay = Overlay::default();
    let cam = fit_camera(&arm, &p, &overlay, &opts);
    let sim = OverlaySim::new(&overlay);
    let n = p.keyframes.len();
    for k in &p.keyframes[1..n - 1] {
        let scene = Scene::at(&arm, &k.ticks.map(f64::from), &overlay, sim.state());
        for s in &scene.solids {
            for c in corners(&s.shape) {
                assert!(cam.holds(&c, 1e-9), "{c:?} at {}", k.label);
            }
        }
    }
}

#[test]
fn the_gif_and_the_strip_of_a_chain_program_decode() {
    let arm = so101();
    let mut p = plan_program(&arm);
    p.keyframes.truncate(4);
    let opts = AnimationOptions {
        speed: 4.0,
        size: (320, 240),
        ..AnimationOptions::default()
    };
    let dir = scratch("gif");
    let gif = dir.join("a.gif");
    let s = animate_gif(&arm, &p, &Overlay::default(), &opts, &gif).unwrap();
    assert_eq!(s.frames, frame_times(&p, &opts).len());
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert_eq!((decoder.width(), decoder.height()), (320, 240));
    let mut frames = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, s.frames);
    let strip = dir.join("k.png");
    let k = key_frame_strip(&arm, &p, &Overlay::default(), &opts, &strip).unwrap();
    assert!(k.keyframes.len() >= 2, "{:?}", k.keyframes);
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&strip).unwrap(),
    ));
    let info = decoder.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), k.size);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A block under the SO-101's jaws is grasped where they close on it and carried rigidly
/// with the tool frame, then left where they open again.
#[test]
fn the_jaws_grasp_and_carry_a_block() {
    use arm::chain::{ApproachTarget, CHAIN_JOINTS};
    use nalgebra::Vector3;
    use program::Keyframe;
    let arm = so101();
    let g = arm.gripper.as_ref().unwrap().servo;
    let size = 0.025;
    // The jaw's tick whose gap is `gap`: the gap grows with the tick (sign +1).
    let tick_for = |gap: f64| {
        (g.min..=g.max)
            .find(|&t| arm.jaw_gap_m(g.angle(f64::from(t))) >= gap)
            .unwrap()
    };
    let (open, closed) = (tick_for(size + 0.02), tick_for(size - 0.004));
    let pose = |p: Vector3<f64>, jaw: u16| {
        let sols = arm.ik(&p, ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2), 0.0);
        let q = sols.valid().next().unwrap().q;
        let t = arm.nearest_ticks(&q);
        let ticks: [u16; 6] = std::array::from_fn(|j| if j < CHAIN_JOINTS { t[j] } else { jaw });
        ticks
    };
    let (a, b) = (
        Vector3::new(0.22, 0.05, 0.03),
        Vector3::new(0.2, -0.08, 0.06),
    );
    let frames = [
        (pose(a, open), "open over a"),
        (pose(a, closed), "closed on it"),
        (pose(b, closed), "at b"),
        (pose(b, open), "released"),
    ];
    let p = Program {
        keyframes: frames
            .iter()
            .enumerate()
            .map(|(i, (ticks, label))| Keyframe {
                time_s: i as f64,
                ticks: *ticks,
                label: label.to_string(),
            })
            .collect(),
        ..Program::default()
    };
    // The block where the tool point is at the first keyframe (its quantised pose).
    let start = arm.tool_point(&p.keyframes[0].ticks.map(f64::from));
    let overlay = Overlay {
        objects: vec![report::CarriedObject {
            size_m: size,
            start,
            target: None,
        }],
        ..Overlay::default()
    };
    let mut sim = OverlaySim::new(&overlay);
    assert_eq!(sim.advance_to(&arm, &p, 0.5).held, None);
    let held = sim.advance_to(&arm, &p, 1.0).held;
    assert_eq!(held, Some(0), "the jaws closed on it");
    let at_b = arm.tool_point(&p.keyframes[2].ticks.map(f64::from));
    let state = sim.advance_to(&arm, &p, 2.0);
    // Carried with the tool frame: where the tool point went.
    assert!((state.base_t_objects[0].translation.vector - at_b).norm() < 1e-9);
    let state = sim.advance_to(&arm, &p, 3.0);
    assert_eq!(state.held, None);
    assert!((state.base_t_objects[0].translation.vector - at_b).norm() < 1e-9);
}
