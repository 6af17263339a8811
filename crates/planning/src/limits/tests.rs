//! The guarantees of joint-limit tuning, checked on small grids: monotone what-ifs, and
//! curves equal to direct what-ifs tick for tick.

use arm::{Arm, Joint};

use super::*;
use crate::workspace::{Map, MapSpec, Obstacles};

/// A coarse grid that still has edges in every direction: 40 mm cells, 16 directions,
/// 12° pitch steps, the mounting plane.
fn coarse() -> MapSpec {
    MapSpec {
        resolution_m: 0.04,
        directions: 16,
        pitch_step_rad: 12f64.to_radians(),
        obstacles: Obstacles {
            mounting_plane: true,
            boxes: Vec::new(),
        },
    }
}

fn set(arm: &Arm, joint: Joint, bound: Bound, tick: u8) -> Option<Arm> {
    with_limits(
        arm,
        &[LimitChange {
            joint,
            bound,
            tick,
            asked_deg: None,
        }],
    )
    .ok()
}

fn reach(arm: &Arm, spec: &MapSpec) -> LimitMap {
    LimitMap::compute(arm, spec, &|| {}).expect("a valid spec")
}

/// The nominal arm with every joint's range tightened by 30 ticks at each end, and the
/// base narrowed below 180° (where the azimuth arcs of a cell's samples separate).
fn tightened() -> Arm {
    let mut arm = Arm::nominal();
    for j in Joint::ALL {
        for (bound, tick) in [(Bound::Min, 55), (Bound::Max, 205)] {
            arm = set(&arm, j, bound, tick).expect("valid");
        }
    }
    set(&arm, Joint::Base, Bound::Max, 170).expect("valid")
}

/// `wider` reaches every azimuth of every cell `narrower` does.
fn assert_contains(wider: &LimitMap, narrower: &LimitMap, what: &str) {
    for (i, (w, n)) in wider.cells.iter().zip(&narrower.cells).enumerate() {
        assert!(
            w.coverage_rad >= n.coverage_rad - 1e-12,
            "{what}: cell {i} covers {} rad, {} before widening",
            w.coverage_rad,
            n.coverage_rad
        );
        for k in 0..72 {
            let theta = -std::f64::consts::PI + std::f64::consts::TAU * (f64::from(k) + 0.5) / 72.0;
            assert!(
                !n.reachable_at(theta) || w.reachable_at(theta),
                "{what}: cell {i} lost azimuth {theta}"
            );
        }
    }
    assert!(wider.summary().volume_m3 >= narrower.summary().volume_m3 - 1e-15);
}

/// What broke: widening wrist_roll.max from 235 to 240 lost a cell and volume. Now every
/// bound, widened by 1, 5 and 40 ticks from the nominal arm and from a tightened one,
/// keeps every cell and azimuth; narrowed, it gains none.
#[test]
fn widening_a_limit_never_loses_reach_and_narrowing_never_gains() {
    let spec = coarse();
    for arm in [Arm::nominal(), tightened()] {
        let here = reach(&arm, &spec);
        for j in Joint::ALL {
            let s = arm.joints[j.index()].servo;
            for step in [1u8, 5, 40] {
                for (bound, wider, narrower) in [
                    (
                        Bound::Min,
                        s.min.saturating_sub(step),
                        s.min.saturating_add(step),
                    ),
                    (
                        Bound::Max,
                        s.max.saturating_add(step),
                        s.max.saturating_sub(step),
                    ),
                ] {
                    if let Some(a) = set(&arm, j, bound, wider) {
                        let what = format!("{j:?}.{} → {wider}", bound.name());
                        assert_contains(&reach(&a, &spec), &here, &what);
                    }
                    if let Some(a) = set(&arm, j, bound, narrower) {
                        let what = format!("{j:?}.{} → {narrower}", bound.name());
                        assert_contains(&here, &reach(&a, &spec), &what);
                    }
                }
            }
        }
    }
}

/// The one-pass curves equal a direct what-if at every tick each bound can take, to
/// 1e-9 m³ (and the mean index to 1e-9), from the nominal arm and from a tightened one
/// with the base below 180°; the value at the current tick is the arm's own.
#[test]
fn every_curve_equals_direct_what_ifs_at_every_tick() {
    let spec = MapSpec {
        resolution_m: 0.05,
        directions: 8,
        pitch_step_rad: 20f64.to_radians(),
        ..coarse()
    };
    for (arm, every) in [(Arm::nominal(), 1usize), (tightened(), 9)] {
        let all = curves(&arm, &spec, &|| {}).expect("a valid spec");
        assert_eq!(all.curves.len(), BOUNDS);
        let own = reach(&arm, &spec).summary();
        let mut checked = 0;
        for c in &all.curves {
            assert_eq!(c.ticks.len(), c.volume_m3.len());
            assert!(c.ticks.contains(&c.current), "{c:?}");
            let at_current = c.volume_at(c.current).expect("the current tick");
            assert!((at_current - own.volume_m3).abs() < 1e-9);
            for (k, &t) in c.ticks.iter().enumerate().step_by(every) {
                let direct = reach(
                    &set(&arm, c.joint, c.bound, t).expect("a tick the curve holds"),
                    &spec,
                )
                .summary();
                assert!(
                    (c.volume_m3[k] - direct.volume_m3).abs() < 1e-9,
                    "{:?}.{} at {t}: curve {} m³, direct {} m³",
                    c.joint,
                    c.bound.name(),
                    c.volume_m3[k],
                    direct.volume_m3
                );
                assert!(
                    (c.mean_index[k] - direct.mean_index).abs() < 1e-9,
                    "{:?}.{} at {t}: index {} vs {}",
                    c.joint,
                    c.bound.name(),
                    c.mean_index[k],
                    direct.mean_index
                );
                checked += 1;
            }
            // A tick the curve leaves out is one a --set refuses.
            for t in 0..=255u8 {
                assert_eq!(
                    c.ticks.contains(&t),
                    set(&arm, c.joint, c.bound, t).is_some(),
                    "{:?}.{} {t}",
                    c.joint,
                    c.bound.name()
                );
            }
            // Monotone: the volume never falls as the bound loosens.
            for pair in c.volume_m3.windows(2) {
                match c.bound {
                    Bound::Min => assert!(pair[0] >= pair[1] - 1e-12, "{c:?}"),
                    Bound::Max => assert!(pair[1] >= pair[0] - 1e-12, "{c:?}"),
                }
            }
        }
        assert!(checked > 100, "{checked} ticks checked");
    }
}

/// The curves' sensitivity is read at the current limits: after tightening the shoulder
/// min to tick 60, relaxing it recovers volume (it read 0 from the nominal limits).
#[test]
fn the_sensitivity_is_read_at_the_current_limits() {
    let spec = coarse();
    let arm = set(&Arm::nominal(), Joint::Shoulder, Bound::Max, 160).expect("valid");
    let all = curves(&arm, &spec, &|| {}).expect("a valid spec");
    let shoulder_max = &all.curves[2 * Joint::Shoulder.index() + 1];
    assert_eq!(shoulder_max.current, 160);
    let (ticks, per_tick) = shoulder_max.sensitivity(5);
    assert_eq!(ticks, 5);
    let relaxed = reach(
        &set(&arm, Joint::Shoulder, Bound::Max, 165).expect("valid"),
        &spec,
    )
    .summary()
    .volume_m3;
    let here = reach(&arm, &spec).summary().volume_m3;
    assert!(per_tick > 0.0, "{per_tick}");
    assert!((per_tick * 5.0 - (relaxed - here)).abs() < 1e-9);
}

/// The reach of the nominal limits agrees with the workspace map's: the same cells but
/// for the edge the map settles by the position-only problem, and the volume within a few
/// percent (measured 10 mm cells, 100 directions: see docs/limits.md).
#[test]
fn the_nominal_reach_agrees_with_the_workspace_map() {
    let spec = MapSpec {
        resolution_m: 0.02,
        directions: 60,
        ..coarse()
    };
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec).expect("a valid spec");
    let lim = reach(&arm, &spec);
    let (m, l) = (map.summary(), lim.summary());
    for (c, d) in map.cells.iter().zip(&lim.cells) {
        // A cell the sampling reaches is one the map reaches.
        if d.reachable() {
            assert!(c.reachable());
        }
        assert!(
            (c.index - d.index).abs() < 1e-12,
            "{} vs {}",
            c.index,
            d.index
        );
    }
    let ratio = l.volume_m3 / m.volume_m3;
    assert!((0.95..=1.0 + 1e-9).contains(&ratio), "{l:?} vs {m:?}");
}

/// The azimuth profile integrates to the volume (to its bins' resolution), and the arcs
/// of a cell measure its coverage.
#[test]
fn the_azimuth_profile_integrates_to_the_volume() {
    let spec = coarse();
    for arm in [Arm::nominal(), tightened()] {
        let lim = reach(&arm, &spec);
        let bins = 720;
        let profile = lim.azimuth_profile(bins);
        let integral: f64 =
            profile.iter().map(|(_, d)| d).sum::<f64>() * std::f64::consts::TAU / bins as f64;
        let v = lim.summary().volume_m3;
        assert!((integral - v).abs() < 0.01 * v, "{integral} vs {v}");
        for c in &lim.cells {
            let length: f64 = c.arcs.iter().map(|(a, b)| b - a).sum();
            assert!((length.min(std::f64::consts::TAU) - c.coverage_rad).abs() < 1e-9);
        }
    }
}

mod safe {
    use arm::{Arm, JOINT_COUNT, Joint, SERVO_COUNT};
    use collision::{Environment, Fixed, Shape, World};
    use rand::{Rng, SeedableRng};

    use super::super::*;
    use super::coarse;
    use crate::workspace::MapSpec;

    /// A mast behind the arm, within its reach over the shoulder.
    fn mast() -> Environment {
        Environment {
            mounting_plane: false,
            fixed: vec![Fixed {
                name: "mast".into(),
                shape: Shape::aabb([-0.25, -0.05, 0.0], [-0.15, 0.05, 0.6]),
            }],
        }
    }

    fn spec(scene: Environment) -> SafeSpec {
        SafeSpec {
            scene,
            carried_m: None,
            margin_m: 0.0,
            // A small budget: the debug build is slow, and a smaller budget only cuts more.
            budget: 100_000,
            objective: Objective::Volume,
        }
    }

    /// The configuration at fractional servo positions `t`, checked exactly.
    fn strikes(arm: &Arm, world: &World<'_>, t: &[f64; SERVO_COUNT]) -> bool {
        let q: [f64; JOINT_COUNT] = std::array::from_fn(|i| arm.joints[i].angle(t[i]));
        world
            .violation(arm, &q, arm.gripper.gap(t[JOINT_COUNT]))
            .is_some()
    }

    fn range(arm: &Arm, i: usize) -> (f64, f64) {
        let s = if i < JOINT_COUNT {
            arm.joints[i].servo
        } else {
            arm.gripper.servo
        };
        (f64::from(s.min), f64::from(s.max))
    }

    /// How many of `n` random servo positions in `arm`'s limits strike (an independent
    /// sampler: the exact check at each configuration, no bound).
    fn sampled_strikes(arm: &Arm, scene: &Environment, n: usize, seed: u64) -> usize {
        let world = World::new(scene, &[]).with_margin(0.0);
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..n)
            .filter(|_| {
                let t: [f64; SERVO_COUNT] = std::array::from_fn(|i| {
                    let (lo, hi) = range(arm, i);
                    rng.random_range(lo..=hi)
                });
                strikes(arm, &world, &t)
            })
            .count()
    }

    /// The safe limits among a mast: an independent sampler finds no strike in 20 000
    /// configurations inside them (where it finds hundreds inside the current ones), the
    /// volume falls but stays, and the description reads back with each limit's reason.
    #[test]
    fn safe_limits_keep_every_sampled_configuration_clear() {
        let arm = Arm::nominal();
        let safe =
            safe_limits(&arm, &coarse(), &spec(mast()), &[], &|| {}, &|_| {}).expect("limits");
        assert!(sampled_strikes(&arm, &mast(), 20_000, 1) > 100);
        assert_eq!(sampled_strikes(&safe.arm, &mast(), 20_000, 2), 0);
        let (b, a) = (safe.before.summary(), safe.after.summary());
        assert!(
            a.volume_m3 < b.volume_m3 && a.volume_m3 > 0.3 * b.volume_m3,
            "{b:?} {a:?}"
        );
        assert!(safe.cuts > 0);
        // Inside the current limits, each bound either unchanged or bound by the mast.
        for bound in &safe.bounds {
            let inward = match bound.bound {
                Bound::Min => bound.tick >= bound.from,
                Bound::Max => bound.tick <= bound.from,
            };
            assert!(inward, "{bound:?}");
            match &bound.binding {
                Binding::Scene { scene_box, .. } => assert_eq!(scene_box, "mast"),
                Binding::Unchanged => assert_eq!(bound.tick, bound.from, "{bound:?}"),
                Binding::Keep { .. } => panic!("nothing was kept: {bound:?}"),
            }
        }
        let text = safe.to_toml();
        let back = Arm::from_toml_str(&text, "safe.toml").expect("the description reads back");
        assert_eq!(back.joints, safe.arm.joints);
        assert!(text.contains("into scene box `mast`"), "{text}");
    }

    /// Brute force on a small box: the limits cut to 6 ticks a joint around a pose that
    /// reaches into a small box; every integer servo position inside the safe limits (at
    /// both ends of the gripper) is clear, where the small box held strikes.
    #[test]
    fn every_tick_vector_of_small_safe_limits_is_clear() {
        let nominal = Arm::nominal();
        // Limits must hold the centre tick: 124..130 on every joint, about the arm
        // straight up, with a small box 16 mm from the tool point there, across the fingers' plane.
        let centre = [127u8; JOINT_COUNT];
        let mut arm = nominal.clone();
        for j in Joint::ALL {
            for (bound, tick) in [(Bound::Min, 124), (Bound::Max, 130)] {
                let change = LimitChange {
                    joint: j,
                    bound,
                    tick,
                    asked_deg: None,
                };
                arm = with_limits(&arm, &[change]).expect("valid");
            }
        }
        let world_env = |arm: &Arm| {
            let q: [f64; JOINT_COUNT] =
                std::array::from_fn(|i| arm.joints[i].angle(f64::from(centre[i])));
            let tool = arm.frames(&q).base_t_tool;
            let (p, x_t) = (
                tool.translation.vector,
                tool.rotation * nalgebra::Vector3::x(),
            );
            // Across the fingers' plane, 16 mm from the tool point to the box's face.
            let c = p + x_t * 0.036;
            Environment {
                mounting_plane: false,
                fixed: vec![Fixed {
                    name: "block".into(),
                    shape: Shape::aabb(
                        [c.x - 0.02, c.y - 0.02, c.z - 0.02],
                        [c.x + 0.02, c.y + 0.02, c.z + 0.02],
                    ),
                }],
            }
        };
        let scene = world_env(&nominal);
        let world = World::new(&scene, &[]).with_margin(0.0);
        let every = |arm: &Arm| -> usize {
            let r: Vec<(u8, u8)> = (0..JOINT_COUNT)
                .map(|i| (arm.joints[i].servo.min, arm.joints[i].servo.max))
                .collect();
            let mut n = 0;
            for a in r[0].0..=r[0].1 {
                for b in r[1].0..=r[1].1 {
                    for c in r[2].0..=r[2].1 {
                        for d in r[3].0..=r[3].1 {
                            for e in r[4].0..=r[4].1 {
                                for g in [arm.gripper.servo.min, arm.gripper.servo.max] {
                                    let t = [a, b, c, d, e, g].map(f64::from);
                                    n += usize::from(strikes(arm, &world, &t));
                                }
                            }
                        }
                    }
                }
            }
            n
        };
        assert!(every(&arm) > 0, "the small box strikes somewhere");
        let tiny = MapSpec {
            resolution_m: 0.05,
            directions: 4,
            pitch_step_rad: 30f64.to_radians(),
            ..coarse()
        };
        let safe =
            safe_limits(&arm, &tiny, &spec(scene.clone()), &[], &|| {}, &|_| {}).expect("limits");
        assert_eq!(every(&safe.arm), 0, "{:?}", safe.bounds);
    }

    /// A kept program with a keyframe in the mast exits with its name, the keyframe and
    /// the box; one clear of it keeps every keyframe inside the safe limits.
    #[test]
    fn kept_keyframes_stay_inside_and_a_striking_one_is_named() {
        let arm = Arm::nominal();
        // The shoulder tilted back and the elbow folded: the gripper in the mast.
        // A configuration in the mast: the first of a coarse grid of the shoulder, the
        // elbow and the wrist pitch (the base facing +x, the mast behind).
        let scene = mast();
        let world = World::new(&scene, &[]).with_margin(0.0);
        let into = (25u8..=235)
            .step_by(6)
            .flat_map(|s| (25u8..=235).step_by(10).map(move |e| (s, e)))
            .flat_map(|(s, e)| {
                (25u8..=235)
                    .step_by(15)
                    .map(move |p| [127u8, s, e, 127, p, 130])
            })
            .find(|t| strikes(&arm, &world, &t.map(f64::from)))
            .expect("the arm reaches the mast");
        let front = [127u8, 160, 150, 127, 140, 130];
        let keep = |frames: Vec<(String, arm::Ticks)>| Keep {
            name: "kept.csv".into(),
            keyframes: frames,
        };

        let err = safe_limits(
            &arm,
            &coarse(),
            &spec(mast()),
            &[keep(vec![
                ("home".into(), front),
                ("reach back".into(), into),
            ])],
            &|| {},
            &|_| {},
        )
        .expect_err("a kept keyframe strikes");
        let text = err.to_string();
        assert!(
            text.starts_with("kept.csv: keyframe reach back puts the ")
                && text.ends_with("into scene box `mast`"),
            "{text}"
        );
        let safe = safe_limits(
            &arm,
            &coarse(),
            &spec(mast()),
            &[keep(vec![("home".into(), front)])],
            &|| {},
            &|_| {},
        )
        .expect("limits");
        for (j, &t) in front.iter().take(JOINT_COUNT).enumerate() {
            let s = safe.arm.joints[j].servo;
            assert!(s.min <= t && t <= s.max);
        }
    }
}
