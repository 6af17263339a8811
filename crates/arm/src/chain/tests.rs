//! The chain arm against the URDF it came from: FK against an FK computed independently
//! from the XML, IK round trips, the description and URDF round trips, and the refusals.

use approx::assert_relative_eq;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng, rngs::StdRng};

use super::*;
use crate::ik::Yaw;

pub(crate) const SO101_URDF: &str =
    include_str!("../../../../programs/arms/urdf/so101_new_calib.urdf");
pub(crate) const SO100_URDF: &str = include_str!("../../../../programs/arms/urdf/so100.urdf");

fn so101() -> ChainArm {
    import_urdf(SO101_URDF, "so101_new_calib.urdf", None, Some("SO-101")).expect("SO-101")
}

fn so100() -> ChainArm {
    import_urdf(SO100_URDF, "so100.urdf", Some("gripper"), Some("SO-100")).expect("SO-100")
}

/// The URDF's FK from the XML alone (roxmltree, quaternions): every link on the path to
/// `tool` as `parent · Translation(xyz) · Rz(y)Ry(p)Rx(r) · Rot(axis, q)`, the movable
/// joints taking `q` in path order.
fn urdf_fk(text: &str, tool: &str, q: &[f64]) -> Isometry3<f64> {
    let doc = roxmltree::Document::parse(text).expect("XML");
    let joints: Vec<_> = doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("joint"))
        .collect();
    let child_of = |j: &roxmltree::Node| {
        j.children()
            .find(|c| c.has_tag_name("child"))
            .and_then(|c| c.attribute("link"))
            .unwrap_or_default()
            .to_string()
    };
    let parent_of = |j: &roxmltree::Node| {
        j.children()
            .find(|c| c.has_tag_name("parent"))
            .and_then(|c| c.attribute("link"))
            .unwrap_or_default()
            .to_string()
    };
    let three = |s: Option<&str>| -> [f64; 3] {
        let v: Vec<f64> = s
            .unwrap_or("0 0 0")
            .split_whitespace()
            .map(|x| x.parse().expect("number"))
            .collect();
        [v[0], v[1], v[2]]
    };
    let mut path = Vec::new();
    let mut link = tool.to_string();
    while let Some(j) = joints.iter().find(|j| child_of(j) == link) {
        path.push(*j);
        link = parent_of(j);
    }
    path.reverse();
    let mut t = Isometry3::identity();
    let mut k = 0;
    for j in path {
        let origin = j.children().find(|c| c.has_tag_name("origin"));
        let xyz = three(origin.and_then(|o| o.attribute("xyz")));
        let [r, p, y] = three(origin.and_then(|o| o.attribute("rpy")));
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), y)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), p)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), r);
        t *= Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), rot);
        if j.attribute("type") != Some("fixed") {
            let axis = three(
                j.children()
                    .find(|c| c.has_tag_name("axis"))
                    .and_then(|a| a.attribute("xyz")),
            );
            let axis = Unit::new_normalize(Vector3::from(axis));
            t *= UnitQuaternion::from_axis_angle(&axis, q[k]);
            k += 1;
        }
    }
    t
}

fn random_q(arm: &ChainArm, rng: &mut StdRng) -> ChainAngles {
    std::array::from_fn(|i| {
        let (lo, hi) = arm.limits()[i];
        rng.random_range(lo..=hi)
    })
}

#[test]
fn fk_is_the_urdfs_to_a_nanometre_for_both_arms() {
    let mut rng = StdRng::seed_from_u64(101);
    for (arm, text) in [(so101(), SO101_URDF), (so100(), SO100_URDF)] {
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            let q = random_q(&arm, &mut rng);
            let expected = urdf_fk(text, &arm.tool.link, &q);
            let (r, p) = arm.tool_pose(&q);
            worst = worst.max((p - expected.translation.vector).norm());
            let er = expected.rotation.to_rotation_matrix();
            assert!(
                (r - er.matrix()).abs().max() < 1e-12,
                "{}: rotation",
                arm.name
            );
            // Every link frame, too.
            let f = arm.frames(&q);
            for (i, j) in arm.joints.iter().enumerate() {
                let e = urdf_fk(text, &j.child, &q[..=i]);
                assert!((f.links[i].1 - e.translation.vector).norm() < 1e-12);
            }
        }
        assert!(worst < 1e-12, "{}: {worst:e} m", arm.name);
    }
}

#[test]
fn the_so101_structure_is_the_one_its_users_measure() {
    let s = *so101().structure();
    let (ahead, up) = s.shoulder_offset_m();
    // The README's figures: shoulder_lift 30.4 mm ahead of the pan axis, 54.2 mm above the
    // pan joint (0.0624 m up); upper arm 116.0 mm at a 14.0° bend, forearm 135.0 mm.
    assert_relative_eq!(ahead, 0.0304, epsilon = 1e-4);
    assert_relative_eq!(up - 0.0624, 0.0542, epsilon = 1e-4);
    assert_relative_eq!(s.upper_arm().0, 0.1160, epsilon = 1e-4);
    assert_relative_eq!(s.forearm().0, 0.1350, epsilon = 1e-4);
    let bend = std::f64::consts::FRAC_PI_2 - s.upper_arm().1;
    assert_relative_eq!(bend.to_degrees(), 14.0, epsilon = 0.05);
    let (along, off) = s.hand_m();
    assert_relative_eq!(along, 0.1593, epsilon = 2e-4);
    assert_relative_eq!(off, 0.0079, epsilon = 2e-4);
    assert!(s.lateral_offset_m().abs() < 5e-4);
    // The approach (the roll axis, outward) is the tool frame's z.
    let mut rng = StdRng::seed_from_u64(3);
    let arm = so101();
    for _ in 0..200 {
        let q = random_q(&arm, &mut rng);
        let (r, _) = arm.tool_pose(&q);
        let (_, a) = arm.tool_point_and_approach(&q);
        assert!(r.column(2).angle(&a) < 1e-5);
    }
}

/// The approach's angle in the arm's plane at `q` (what `ApproachTarget::Pitch` asks),
/// from the FK's approach and the pitch axis of the exact chain (not the ideal model).
fn pitch_of(arm: &ChainArm, q: &ChainAngles) -> f64 {
    let f = arm.frames(q);
    let a = f.approach(arm.structure());
    let w = f.axes[1];
    let w = Vector3::new(w.x, w.y, 0.0).normalize() * arm.structure().s_pitch[0];
    let ef = w.cross(&Vector3::z());
    let pitch = a.z.atan2(a.dot(&ef));
    // The method agrees with it (to the URDF's rounding of the pitch axis, 1e-5 rad).
    assert!((arm.approach_pitch(q) - pitch).sin().abs() < 1e-4);
    pitch
}

#[test]
fn ik_round_trips_through_fk_on_every_branch_and_finds_the_pose_it_came_from() {
    let mut rng = StdRng::seed_from_u64(7);
    for arm in [so101(), so100()] {
        let mut found = 0;
        let mut worst_ideal: f64 = 0.0;
        let n = 20_000;
        for _ in 0..n {
            let q = random_q(&arm, &mut rng);
            let (p, _) = arm.tool_point_and_approach(&q);
            let phi = pitch_of(&arm, &q);
            let sols = arm.ik(&p, ApproachTarget::Pitch(phi), q[4]);
            assert!(!sols.is_empty(), "{}: {q:?}", arm.name);
            for s in sols.iter() {
                let (t, _) = arm.tool_point_and_approach(&s.q);
                let e = (t - p).norm();
                let d = pitch_of(&arm, &s.q) - phi;
                assert_eq!(s.q[4], q[4]);
                match s.residual_m {
                    Some(r) => {
                        assert!(e < 1e-9, "{}: {e:e} at {q:?}, {:?}", arm.name, s.branch);
                        assert!((r - e).abs() < 1e-15);
                        assert!(d.sin().abs() < 1e-9, "{}: pitch off by {d:e}", arm.name);
                    }
                    // Far outside a limit: the ideal model's solution, micrometres off.
                    None => {
                        assert!(s.violation.is_some_and(|v| v.by_rad > 1e-3));
                        worst_ideal = worst_ideal.max(e);
                        assert!(e < 1e-5, "{}: ideal {e:e}", arm.name);
                        assert!(d.sin().abs() < 1e-4);
                    }
                }
            }
            let near = sols.iter().any(|s| {
                s.q.iter()
                    .zip(&q)
                    .all(|(a, b)| (a - b).sin().abs() < 1e-5 && (a - b).cos() > 0.0)
            });
            found += usize::from(near);
        }
        // The configuration itself is one of the branches (a pose on a singularity, the
        // elbow straight, is the only excuse; random draws almost never hit one).
        assert!(found >= n - 3, "{}: {found} of {n}", arm.name);
        eprintln!(
            "{}: the ideal model's branches within {worst_ideal:.2e} m",
            arm.name
        );
    }
}

#[test]
fn a_direction_across_the_plane_is_projected_and_its_angle_reported() {
    let arm = so101();
    let q = [0.3, 0.2, -0.4, 0.5, 0.1];
    let (p, a) = arm.tool_point_and_approach(&q);
    // Tilt the approach 5° across the arm's plane.
    let side = a.cross(&Vector3::z()).normalize();
    let tilt = 5f64.to_radians();
    let u = (a * tilt.cos() + side * tilt.sin()).normalize();
    let sols = arm.ik(&p, ApproachTarget::Direction(u), q[4]);
    let front = sols
        .iter()
        .find(|s| s.branch.yaw == Yaw::Front && s.is_valid())
        .expect("front branch");
    assert_relative_eq!(front.off_plane_rad, tilt, epsilon = 1e-3);
    assert_relative_eq!(front.approach_error_rad, tilt, epsilon = 1e-3);
    let (t, got) = arm.tool_point_and_approach(&front.q);
    assert!((t - p).norm() < 1e-9);
    assert!(got.dot(&a) > (1e-3f64).cos());
}

#[test]
fn gripper_down_is_solved_across_the_desk() {
    let arm = so101();
    let mut solved = 0;
    let mut total = 0;
    for ix in 0..12 {
        for iy in -6..=6 {
            let p = Vector3::new(0.12 + 0.02 * f64::from(ix), 0.02 * f64::from(iy), 0.02);
            total += 1;
            let sols = arm.ik(&p, ApproachTarget::Pitch(-std::f64::consts::FRAC_PI_2), 0.0);
            for s in sols.iter().filter(|s| s.residual_m.is_some()) {
                let (t, a) = arm.tool_point_and_approach(&s.q);
                assert!((t - p).norm() < 1e-9);
                assert!(a.z < -1.0 + 1e-9, "{a:?}");
            }
            solved += usize::from(sols.valid().next().is_some());
        }
    }
    assert!(solved > total / 2, "{solved} of {total}");
}

#[test]
fn out_of_reach_and_too_near_are_statuses_with_numbers() {
    let arm = so101();
    let far = arm.ik(
        &Vector3::new(1.0, 0.0, 0.2),
        ApproachTarget::Pitch(0.0),
        0.0,
    );
    assert!(far.is_empty());
    match far.status() {
        ChainIkStatus::OutOfReach {
            reach: crate::ik::Reach::TooFar { beyond_m },
        } => assert!(beyond_m > 0.3),
        s => panic!("{s:?}"),
    }
    let nan = arm.ik(
        &Vector3::new(f64::NAN, 0.0, 0.2),
        ApproachTarget::Pitch(0.0),
        0.0,
    );
    assert!(nan.valid().next().is_none());
}

#[test]
fn the_description_reads_back_to_the_same_arm() {
    for arm in [so101(), so100()] {
        let text = arm.to_toml();
        let back = ChainArm::from_toml_str(&text, "x.toml").expect("reads back");
        assert_eq!(back, arm);
        assert_eq!(back.to_toml(), text);
    }
}

#[test]
fn the_urdf_export_imports_to_the_same_joints() {
    for arm in [so101(), so100()] {
        let urdf = arm.to_urdf();
        let back =
            import_urdf(&urdf, "x.urdf", Some(&arm.tool.link), Some(&arm.name)).expect("imports");
        assert_eq!(back.joints, arm.joints);
        assert_eq!(back.tool, arm.tool);
        assert_eq!(back.gripper, arm.gripper);
        // The same boxes: each corner set equal to rounding.
        assert_eq!(back.bodies().len(), arm.bodies().len());
        for (a, b) in arm.bodies().iter().zip(back.bodies()) {
            assert_eq!(a.link, b.link);
            assert_relative_eq!(a.mass_kg, b.mass_kg, max_relative = 1e-12);
            assert!(same_box(a, b), "{a:?} vs {b:?}");
        }
        let q = [0.1, -0.2, 0.3, -0.4, 0.5];
        let expected = urdf_fk(&urdf, &arm.tool.link, &q);
        assert!((arm.tool_pose(&q).1 - expected.translation.vector).norm() < 1e-12);
    }
}

#[test]
fn a_roll_pitch_wrist_is_refused_naming_its_joint() {
    let urdf = crate::Arm::nominal().to_urdf();
    let e = import_urdf(&urdf, "pioneer.urdf", Some("tool"), None).expect_err("roll-pitch");
    let text = e.to_string();
    assert!(text.contains("pioneer.urdf"), "{text}");
    assert!(
        text.contains("wrist_roll") || text.contains("joint `"),
        "{text}"
    );
    assert!(text.contains("roll–pitch"), "{text}");
}

#[test]
fn chains_of_another_shape_are_refused_naming_what_breaks_them() {
    // The tool link one joint earlier: four revolute joints.
    let e = import_urdf(SO101_URDF, "so101.urdf", Some("wrist_link"), None).expect_err("4");
    assert!(e.to_string().contains("has 4 revolute joints"), "{e}");
    // A prismatic joint on the way.
    let text = SO101_URDF.replacen(
        "<joint name=\"elbow_flex\" type=\"revolute\">",
        "<joint name=\"elbow_flex\" type=\"prismatic\">",
        1,
    );
    let e = import_urdf(&text, "so101.urdf", None, None).expect_err("prismatic");
    assert!(
        e.to_string()
            .contains("joint `elbow_flex`: a prismatic joint"),
        "{e}"
    );
    // A pan axis tilted 10°.
    let text = SO101_URDF.replacen(
        "<origin xyz=\"0.0388353 -8.97657e-09 0.0624\" rpy=\"3.14159 4.18253e-17 -3.14159\"/>",
        "<origin xyz=\"0.0388353 -8.97657e-09 0.0624\" rpy=\"2.96706 4.18253e-17 -3.14159\"/>",
        1,
    );
    let e = import_urdf(&text, "so101.urdf", None, None).expect_err("tilted");
    assert!(e.to_string().contains("joint `shoulder_pan`"), "{e}");
    // A NaN, and limits out of order.
    let text = SO101_URDF.replacen(
        "<origin xyz=\"-0.1349 0.0052 3.62355e-17\"",
        "<origin xyz=\"NaN 0.0052 3.62355e-17\"",
        1,
    );
    let e = import_urdf(&text, "so101.urdf", None, None).expect_err("NaN");
    assert!(
        e.to_string().contains("joint `wrist_flex`: its origin xyz"),
        "{e}"
    );
    let text = SO101_URDF.replacen(
        "lower=\"-1.69\" upper=\"1.69\"",
        "lower=\"1.69\" upper=\"-1.69\"",
        1,
    );
    let e = import_urdf(&text, "so101.urdf", None, None).expect_err("limits");
    assert!(
        e.to_string().contains("joint `elbow_flex`: its limits"),
        "{e}"
    );
    // Not a URDF at all.
    let e = import_urdf("\0\0\0", "zero.urdf", None, None).expect_err("garbage");
    assert!(e.to_string().starts_with("zero.urdf: not a URDF"), "{e}");
    // No tool link named, none by default.
    let e = import_urdf(SO100_URDF, "so100.urdf", None, None).expect_err("no tool");
    assert!(e.to_string().contains("--tool-link"), "{e}");
}

#[test]
fn bad_numbers_in_a_description_are_located() {
    let text = so101().to_toml();
    for (from, to, key) in [
        (
            "ticks_per_turn = 4096",
            "ticks_per_turn = 0",
            "joint[1].servo.ticks_per_turn",
        ),
        ("min = ", "min = 99999 #", "joint[1].servo.min"),
        ("sign = 1", "sign = 2", "joint[1].servo.sign"),
    ] {
        let bad = text.replacen(from, to, 1);
        let e = ChainArm::from_toml_str(&bad, "bad.toml").expect_err(key);
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert!(e.line.is_some());
    }
    let bad = text
        .replacen("xyz = [", "xyz = [1e308, ", 1)
        .replacen(", 0.0624]", "]", 1);
    let e = ChainArm::from_toml_str(&bad, "bad.toml").expect_err("1e308");
    assert!(e.to_string().contains("within ±1 m"), "{e}");
}

/// A servo's Homing_Offset from `calibrate --port` is kept through the file and the
/// description's values; without one the text and the hash are as before.
#[test]
fn a_calibrated_homing_offset_round_trips_and_is_bounded() {
    let plain = so101();
    assert!(plain.joints.iter().all(|j| j.servo.homing_offset.is_none()));
    assert!(!plain.to_toml().contains("homing_offset"));
    assert!(
        !plain
            .fields()
            .iter()
            .any(|(k, _)| k.contains("homing_offset"))
    );
    let mut homed = plain.clone();
    homed.joints[0].servo.homing_offset = Some(-5);
    homed.joints[3].servo.homing_offset = Some(2047);
    let text = homed.to_toml();
    let back = ChainArm::from_toml_str(&text, "homed.toml").expect("reads back");
    assert_eq!(back.joints[0].servo.homing_offset, Some(-5));
    assert_eq!(back.joints[3].servo.homing_offset, Some(2047));
    assert_eq!(back.joints[1].servo.homing_offset, None);
    assert_eq!(back.to_toml(), text);
    assert!(back.fields().contains(&(
        "joint.shoulder_pan.servo.homing_offset".to_string(),
        "-5".to_string()
    )));
    let bad = text.replacen("homing_offset = -5", "homing_offset = 2048", 1);
    let e = ChainArm::from_toml_str(&bad, "bad.toml").expect_err("2048");
    assert_eq!(
        e.key.as_deref(),
        Some("joint[1].servo.homing_offset"),
        "{e}"
    );
    assert!(e.line.is_some());
}

#[test]
fn poses_at_the_ideal_models_edges_are_solved() {
    // Found by the ikpy comparison's 10 000 poses: tool points within a micrometre of the
    // cylinder |d| round the pan axis, and an elbow 1e-3 rad from straight, where the
    // ideal model says "out of reach" and the exact chain reaches; and a start moved off
    // the pan's fold, whose reported residual once disagreed with FK.
    let arm = so101();
    for q in [
        [
            -1.1180914700099098,
            0.5551233752106373,
            0.7863443409275712,
            1.4441056751510033,
            1.5893241871136867,
        ],
        [
            0.018058528620536807,
            1.1762953036171333,
            -1.2857142950993405,
            -1.3818508316554698,
            -0.5926730516568144,
        ],
        [
            -1.874748367806057,
            0.1277618910036149,
            -1.4110528764868278,
            -1.0353767285810807,
            1.1457994159030047,
        ],
    ] {
        let (p, _) = arm.tool_point_and_approach(&q);
        let sols = arm.ik(&p, ApproachTarget::Pitch(arm.approach_pitch(&q)), q[4]);
        assert!(!sols.is_empty(), "{q:?}: {}", sols.status());
        assert!(sols.valid().next().is_some());
        for s in sols.iter().filter(|s| s.residual_m.is_some()) {
            let (t, _) = arm.tool_point_and_approach(&s.q);
            assert!((t - p).norm() < 1e-9, "{q:?}: {:e}", (t - p).norm());
            assert!((s.residual_m.unwrap_or(1.0) - (t - p).norm()).abs() < 1e-12);
        }
        // On the fold and at a straight elbow the angles are ill-conditioned: the pose is
        // what is asked, the angles need not be q's to the last digits.
        for s in sols.iter() {
            assert!(
                (arm.approach_pitch(&s.q) - arm.approach_pitch(&q))
                    .sin()
                    .abs()
                    < 1e-6
            );
        }
    }
}

#[test]
fn the_tick_error_bound_is_the_sum_of_each_servos_half_tick_swing() {
    // Against FK alone: each joint moved half a tick either way, the swings summed; and
    // no corner of the ±½-tick box moves the tool point farther than the bound.
    let arm = so101();
    let mut rng = StdRng::seed_from_u64(11);
    for _ in 0..200 {
        let q = random_q(&arm, &mut rng);
        let bound = arm.tick_error_bound_m(&q);
        let (p, _) = arm.tool_point_and_approach(&q);
        let mut swings = 0.0;
        for i in 0..CHAIN_JOINTS {
            let h = 0.5 * arm.joints[i].servo.rad_per_tick();
            let (mut up, mut down) = (q, q);
            up[i] += h;
            down[i] -= h;
            let (a, _) = arm.tool_point_and_approach(&up);
            let (b, _) = arm.tool_point_and_approach(&down);
            swings += (a - b).norm() / 2.0;
        }
        assert_relative_eq!(bound, swings, max_relative = 1e-4);
        let mut worst: f64 = 0.0;
        for corner in 0..32u32 {
            let mut c = q;
            for (i, a) in c.iter_mut().enumerate() {
                let h = 0.5 * arm.joints[i].servo.rad_per_tick();
                *a += if corner >> i & 1 == 1 { h } else { -h };
            }
            worst = worst.max((arm.tool_point_and_approach(&c).0 - p).norm());
        }
        assert!(worst <= bound * (1.0 + 1e-4), "{worst} > {bound}");
    }
}

/// Whether two bodies are the same box: every corner of one is a corner of the other.
fn same_box(a: &LinkBody, b: &LinkBody) -> bool {
    let cb = b.corners();
    a.corners()
        .iter()
        .all(|p| cb.iter().any(|q| (p - q).norm() < 1e-9))
}

/// Each link's `<inertial>` read from the XML alone: (mass, origin xyz, origin rpy,
/// [ixx, ixy, ixz, iyy, iyz, izz]).
fn urdf_inertial(text: &str, link: &str) -> (f64, [f64; 3], [f64; 3], [f64; 6]) {
    let doc = roxmltree::Document::parse(text).expect("XML");
    let l = doc
        .descendants()
        .find(|n| n.has_tag_name("link") && n.attribute("name") == Some(link))
        .expect("the link");
    let i = l
        .children()
        .find(|c| c.has_tag_name("inertial"))
        .expect("inertial");
    let child = |t: &str| i.children().find(|c| c.has_tag_name(t)).expect(t);
    let three = |s: Option<&str>| -> [f64; 3] {
        let v: Vec<f64> = s
            .unwrap_or("0 0 0")
            .split_whitespace()
            .map(|x| x.parse().expect("number"))
            .collect();
        [v[0], v[1], v[2]]
    };
    let o = child("origin");
    let t = child("inertia");
    let a = |k: &str| t.attribute(k).expect(k).parse::<f64>().expect("number");
    (
        child("mass")
            .attribute("value")
            .expect("mass")
            .parse()
            .expect("number"),
        three(o.attribute("xyz")),
        three(o.attribute("rpy")),
        ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"].map(a),
    )
}

/// Every imported body, placed by the arm at random angles and jaw openings, has the
/// URDF link's centre of mass and inertia tensor in the base frame, as the URDF's own
/// FK (computed from the XML) places them; and each box is a solid of the link's mass
/// and that tensor.
#[test]
fn the_bodies_carry_each_links_urdf_mass_centre_and_inertia() {
    let mut rng = StdRng::seed_from_u64(7);
    let arm = so101();
    let names: Vec<&str> = arm.bodies().iter().map(|b| b.link.as_str()).collect();
    assert_eq!(
        names,
        [
            "base_link",
            "shoulder_link",
            "upper_arm_link",
            "lower_arm_link",
            "wrist_link",
            "gripper_link",
            "moving_jaw_so101_v1_link"
        ]
    );
    for _ in 0..50 {
        let q = random_q(&arm, &mut rng);
        let jaw = rng.random_range(-0.2..=1.7);
        let boxes = arm.body_boxes(&q, jaw);
        for (b, (r, centre)) in arm.bodies().iter().zip(&boxes) {
            let (mass, xyz, rpy, t) = urdf_inertial(SO101_URDF, &b.link);
            assert_eq!(b.mass_kg, mass);
            let mut qs = q.to_vec();
            qs.push(jaw);
            let link = urdf_fk(SO101_URDF, &b.link, &qs);
            let com = link * nalgebra::Point3::from(Vector3::from(xyz));
            assert!((centre - com.coords).norm() < 1e-12, "{}", b.link);
            let ri = link.rotation.to_rotation_matrix().into_inner() * rpy_matrix(rpy);
            let local =
                nalgebra::Matrix3::new(t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5]);
            let want = ri * local * ri.transpose();
            let h = b.half_extents() * 2.0;
            let (a2, b2, c2) = (h.x * h.x, h.y * h.y, h.z * h.z);
            let principal =
                nalgebra::Matrix3::from_diagonal(&Vector3::new(b2 + c2, a2 + c2, a2 + b2))
                    * (mass / 12.0);
            let got = r * principal * r.transpose();
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "{}: {got} vs {want}",
                b.link
            );
        }
    }
    // The SO-100's base has a placeholder inertia and no body; its other links have one.
    let imported = import_urdf_report(SO100_URDF, "so100.urdf", Some("gripper"), Some("SO-100"))
        .expect("SO-100");
    assert_eq!(imported.left_out.len(), 1);
    assert_eq!(imported.left_out[0].link, "base");
    assert_eq!(imported.arm.bodies().len(), 6);
}

/// A description's bodies are checked: a link not of the arm, an edge of zero or over a
/// metre, a mass of NaN are refused with the body's key and line.
#[test]
fn bad_bodies_in_a_description_are_located() {
    let text = so101().to_toml();
    for (from, to, key) in [
        (
            "link = \"upper_arm_link\"",
            "link = \"elsewhere\"",
            "body[3].link",
        ),
        ("mass_kg = 0.103", "mass_kg = nan", "body[3].mass_kg"),
        ("mass_kg = 0.103", "mass_kg = 1e308", "body[3].mass_kg"),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let e = ChainArm::from_toml_str(&bad, "a.toml").expect_err(to);
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        let line = bad.lines().position(|l| l == to).expect("the bad line") + 1;
        assert_eq!(e.line, Some(line), "{e}");
    }
    let size = arm_size_line(&text, "upper_arm_link");
    for edge in ["0.0", "1.5", "-0.1", "inf"] {
        let bad = text.replacen(&size, &format!("size = [{edge}, 0.05, 0.04]"), 1);
        let e = ChainArm::from_toml_str(&bad, "a.toml").expect_err(edge);
        assert_eq!(e.key.as_deref(), Some("body[3].size"), "{e}");
    }
}

fn arm_size_line(text: &str, link: &str) -> String {
    let at = text.find(&format!("link = \"{link}\"")).expect("the body");
    text[at..]
        .lines()
        .find(|l| l.starts_with("size = "))
        .expect("its size")
        .to_string()
}

/// The lowest point is the lowest of the tool point, the joint origins from the elbow on
/// and the eight corners of each moving body, each placed by the URDF's own FK (the XML's
/// link frames and the inertials' boxes), over random configurations.
#[test]
fn the_lowest_point_is_the_lowest_corner_the_urdf_places() {
    let mut rng = StdRng::seed_from_u64(11);
    let arm = so101();
    assert!(arm.pan_is_vertical());
    let mut body_lowest = 0;
    for _ in 0..200 {
        let q = random_q(&arm, &mut rng);
        let jaw = rng.random_range(-0.17..=1.7);
        let mut qs = q.to_vec();
        qs.push(jaw);
        let mut want = urdf_fk(SO101_URDF, &arm.tool.link, &qs).translation.z;
        for j in &arm.joints[2..] {
            want = want.min(urdf_fk(SO101_URDF, &j.child, &qs).translation.z);
        }
        for b in arm.bodies() {
            if b.link == "base_link" || b.link == "shoulder_link" {
                continue;
            }
            let link = urdf_fk(SO101_URDF, &b.link, &qs);
            for c in b.corners() {
                want = want.min((link * nalgebra::Point3::from(c)).z);
            }
        }
        let (got, part) = arm.lowest_point(&q, jaw);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        if matches!(part, LowestPart::Body(_)) {
            body_lowest += 1;
        }
    }
    // The boxes are wider than the skeleton: they are the lowest in most poses.
    assert!(body_lowest > 100, "{body_lowest}");
}

/// The jaw gap is the distance the tool point's place on the moving jaw travels from the
/// jaw's zero, as the URDF's own FK of the jaw link moves it; nothing past closed.
#[test]
fn the_jaw_gap_is_the_chord_the_urdf_jaw_sweeps_at_the_tool_point() {
    let arm = so101();
    let q = [0.3, -0.4, 0.6, 0.2, -0.9];
    let jaw_link = &arm.gripper.as_ref().expect("a gripper").child;
    let mut qs = q.to_vec();
    qs.push(0.0);
    let closed = urdf_fk(SO101_URDF, jaw_link, &qs);
    let tool = urdf_fk(SO101_URDF, &arm.tool.link, &qs).translation.vector;
    let on_jaw = closed.inverse() * nalgebra::Point3::from(tool);
    for jaw in [0.1, 0.5, 1.0, 1.7] {
        qs[5] = jaw;
        let open = urdf_fk(SO101_URDF, jaw_link, &qs) * on_jaw;
        let want = (open.coords - tool).norm();
        assert!((arm.jaw_gap_m(jaw) - want).abs() < 1e-12, "{jaw}");
    }
    assert_eq!(arm.jaw_gap_m(0.0), 0.0);
    assert_eq!(arm.jaw_gap_m(-0.17), 0.0);
    assert_eq!(arm.jaw_gap_m(f64::NAN), 0.0);
    // Fully open, the SO-101's jaw is 122 mm from the fixed one at the tool point.
    let full = arm.jaw_gap_m(arm.gripper.as_ref().map_or(0.0, |g| g.servo.limits().1));
    assert!((full - 0.1223).abs() < 5e-4, "{full}");
}
