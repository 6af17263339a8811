//! The workspace map (planning::workspace) against independent computations: a brute-force
//! enumeration of the servo lattice, the closed-form IK re-run at every cell centre, the
//! azimuth sweep re-done with IK at other azimuths, and sampled geometry for the
//! obstacles and the direction set; plus determinism across thread counts, argument
//! checks, and the monotonicity of the map in the joint limits and the obstacles.
//!
//! Maps here are coarse (10–20 mm cells, 40–60 directions, 5° pitch steps) so that the
//! whole file runs in a few seconds in a debug build.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::collections::HashSet;
use std::f64::consts::{PI, TAU};

use arm::{Arm, JOINT_COUNT, JointAngles, NOMINAL_TOML};
use nalgebra::{Rotation3, Unit, Vector3};
use planning::workspace::{
    Base, BoxObstacle, Cell, Clearance, Map, MapError, MapSpec, Obstacles, fibonacci_sphere,
    reach_point,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/// The mounting plane only.
fn plane() -> Obstacles {
    Obstacles {
        mounting_plane: true,
        boxes: Vec::new(),
    }
}

/// The Pioneer 3-AT's deck behind the yaw axis, as a box (plus the mounting plane).
fn deck() -> Obstacles {
    Obstacles {
        mounting_plane: true,
        boxes: vec![BoxObstacle {
            min: [-0.3, -0.2, -0.05],
            max: [0.0, 0.2, 0.04],
        }],
    }
}

fn spec(res: f64, directions: usize, obstacles: Obstacles) -> MapSpec {
    MapSpec {
        resolution_m: res,
        directions,
        pitch_step_rad: 5f64.to_radians(),
        obstacles,
    }
}

fn compute(arm: &Arm, spec: &MapSpec) -> Map {
    Map::compute(arm, spec).unwrap_or_else(|e| panic!("{spec:?}: {e}"))
}

/// Same as the map's slack on the limits (1e-12 rad).
const LIMIT_TOL: f64 = 1e-12;

fn joint_inside(arm: &Arm, q: &JointAngles, i: usize) -> bool {
    let (lo, hi) = arm.all_limits()[i];
    q[i] >= lo - LIMIT_TOL && q[i] <= hi + LIMIT_TOL
}

/// Joints 2–5 inside their limits (the base is swept by the map).
fn inside_but_base(arm: &Arm, q: &JointAngles) -> bool {
    (1..JOINT_COUNT).all(|i| joint_inside(arm, q, i))
}

/// Every joint point at or above the mounting plane, and (boxes) no link through a box —
/// written out here rather than through `Obstacles::clear` for the plane.
fn clear(arm: &Arm, q: &JointAngles, obstacles: &Obstacles) -> bool {
    let p = arm.joint_points(q);
    if obstacles.mounting_plane && p.iter().any(|p| p.z < 0.0) {
        return false;
    }
    !p.windows(2)
        .any(|w| obstacles.boxes.iter().any(|b| b.hits_segment(&w[0], &w[1])))
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

/// The base limits `(lo, hi)` contain angle `q` modulo 2π.
fn base_allows(yaw: (f64, f64), q: f64) -> bool {
    (-2..=2).any(|k| {
        let a = q + f64::from(k) * TAU;
        a >= yaw.0 && a <= yaw.1
    })
}

/// `n` ticks evenly spread over `[min, max]` of a servo, both ends included.
fn lattice(min: u8, max: u8, n: usize) -> Vec<u8> {
    let (lo, hi) = (f64::from(min), f64::from(max));
    (0..n)
        .map(|k| (lo + (hi - lo) * k as f64 / (n - 1) as f64).round() as u8)
        .collect()
}

/// The nominal description with the first `key = value` line after `[section]` replaced.
fn edited_toml(section: &str, key: &str, value: &str) -> String {
    let header = format!("[{section}]");
    let start = NOMINAL_TOML.find(&header).unwrap() + header.len();
    let rel = NOMINAL_TOML[start..].find(&format!("\n{key} = ")).unwrap();
    let line_start = start + rel + 1;
    let line_end = line_start + NOMINAL_TOML[line_start..].find('\n').unwrap();
    let line = &NOMINAL_TOML[line_start..line_end];
    // Keep the trailing comment, change the value.
    let comment = line.find('#').map_or("", |i| &line[i..]);
    format!(
        "{}{key} = {value}  {comment}{}",
        &NOMINAL_TOML[..line_start],
        &NOMINAL_TOML[line_end..]
    )
}

/// Indices (ir, iz) of the cells of `map` that satisfy `pred`.
fn cells_where(map: &Map, pred: impl Fn(&Cell) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for iz in 0..map.nz {
        for ir in 0..map.nr {
            if pred(map.cell(ir, iz).unwrap()) {
                out.push((ir, iz));
            }
        }
    }
    out
}

/// The 3×3 block around (ir, iz), clipped to the grid.
fn neighbourhood(map: &Map, ir: usize, iz: usize) -> impl Iterator<Item = (usize, usize)> {
    let (nr, nz) = (map.nr as i64, map.nz as i64);
    (-1i64..=1).flat_map(move |dz| {
        (-1i64..=1).filter_map(move |dr| {
            let (r, z) = (ir as i64 + dr, iz as i64 + dz);
            (r >= 0 && z >= 0 && r < nr && z < nz).then_some((r as usize, z as usize))
        })
    })
}

// ---------------------------------------------------------------------------------------
// 1. Against a brute-force enumeration of the servo lattice
// ---------------------------------------------------------------------------------------

/// The servo lattice of joints 2–5 (base at 0), FK to the tool point, configurations with
/// a joint point below the mounting plane dropped: every tool point falls into (or next
/// to) a reachable cell, and almost every reachable cell holds (or neighbours) a tool point.
/// Whether every azimuth (on a 0.5° grid) at which cell `a` is reachable is one at which
/// cell `b` is: the sets of azimuths, not their arc representations, must nest.
fn azimuths_inside(a: &Cell, b: &Cell, yaw_a: (f64, f64), yaw_b: (f64, f64)) -> bool {
    (0..720).all(|k| {
        let theta = -PI + (f64::from(k) + 0.5) * TAU / 720.0;
        !a.reachable_at(theta, yaw_a) || b.reachable_at(theta, yaw_b)
    })
}

#[test]
fn map_agrees_with_the_servo_lattice() {
    let arm = Arm::nominal();
    // 20 mm cells, 100 directions. With only 40 directions two lattice configurations
    // (elbow and wrist pitch both at a limit, the hand folded back to the base, tool point
    // at (0.057, 0.013)) land next to no reachable cell: the centres around them are reached
    // only along directions between those of the coarser set (at 200 they all are).
    let map = compute(&arm, &spec(0.02, 100, plane()));
    // 14 ticks per joint (every ~16th tick from min to max, both ends): 14⁴ = 38 416
    // configurations, 31 590 of them clear of the plane. Tuned for the converse below:
    // at 20 mm they cover (or neighbour) 100 % of the reachable cells; 6 ticks per joint
    // still give 99 %, 5 ticks 94.8 %, under the 95 % asked.
    let per_joint = 14;
    let ticks: Vec<Vec<u8>> = (1..JOINT_COUNT)
        .map(|i| {
            let s = arm.joints[i].servo;
            lattice(s.min, s.max, per_joint)
        })
        .collect();
    let base_tick = arm.joints[0].nearest_tick(0.0);
    let mut enumerated = 0usize;
    let mut occupied: HashSet<(usize, usize)> = HashSet::new();
    let mut misses = Vec::new();
    for &t2 in &ticks[0] {
        for &t3 in &ticks[1] {
            for &t4 in &ticks[2] {
                for &t5 in &ticks[3] {
                    let mut q = arm.angles_from_ticks(&[base_tick, t2, t3, t4, t5]);
                    q[0] = 0.0;
                    if arm.joint_points(&q).iter().any(|p| p.z < 0.0) {
                        continue;
                    }
                    enumerated += 1;
                    let (p, _) = arm.tool_point_and_approach(&q);
                    let (r, z) = (p.x.hypot(p.y), p.z);
                    let Some((ir, iz)) = map.locate(r, z) else {
                        misses.push(format!("({r:.4}, {z:.4}) outside the grid, q = {q:?}"));
                        continue;
                    };
                    occupied.insert((ir, iz));
                    // A cell is judged at its centre only, with a finite set of approach
                    // directions: a configuration can reach a point of a cell whose centre
                    // lies just outside the workspace (or is reached only with directions
                    // between those of the set), so the test accepts a reachable cell in
                    // the 8-neighbourhood — one cell is the map's resolution.
                    if !neighbourhood(&map, ir, iz)
                        .any(|(a, b)| map.cell(a, b).unwrap().reachable())
                    {
                        misses.push(format!(
                            "({r:.4}, {z:.4}) in cell ({ir}, {iz}) centred at {:?}, no reachable cell around it, q = {q:?}",
                            map.center(ir, iz)
                        ));
                    }
                }
            }
        }
    }
    assert!(
        enumerated > 10_000,
        "only {enumerated} configurations clear of the plane"
    );
    assert!(
        misses.is_empty(),
        "{} of {enumerated} lattice configurations land away from the reachable cells, e.g.:\n{}",
        misses.len(),
        misses
            .iter()
            .take(10)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    // Conversely: reachable cells that hold, or neighbour, an enumerated tool point.
    let reachable = cells_where(&map, Cell::reachable);
    let covered = reachable
        .iter()
        .filter(|&&(ir, iz)| neighbourhood(&map, ir, iz).any(|c| occupied.contains(&c)))
        .count();
    let fraction = covered as f64 / reachable.len() as f64;
    assert!(
        fraction >= 0.95,
        "only {covered} of {} reachable cells ({:.1} %) hold or neighbour a lattice configuration",
        reachable.len(),
        100.0 * fraction
    );
}

// ---------------------------------------------------------------------------------------
// 2. The IK re-run at every cell centre
// ---------------------------------------------------------------------------------------

/// What an independent search over the map's directions finds at one cell centre.
struct CentreSearch {
    /// Some direction has a solution with joints 2–5 inside, clear, FK at the centre.
    any: bool,
    /// Directions with such a solution whose base also lies inside its limits.
    hits: usize,
    /// The best position manipulability over the latter.
    best_manipulability: Option<f64>,
    /// Base angles of the former, wrapped into [−π, π).
    base_angles: Vec<f64>,
}

fn search_centre(arm: &Arm, map: &Map, r: f64, z: f64) -> CentreSearch {
    let target = Vector3::new(r, 0.0, z);
    let yaw = arm.all_limits()[0];
    let mut out = CentreSearch {
        any: false,
        hits: 0,
        best_manipulability: None,
        base_angles: Vec::new(),
    };
    for a in fibonacci_sphere(map.spec.directions) {
        let mut hit = false;
        for s in arm.ik_approach(&target, &a).iter() {
            if !inside_but_base(arm, &s.q) || !clear(arm, &s.q, &map.spec.obstacles) {
                continue;
            }
            let (p, z_t) = arm.tool_point_and_approach(&s.q);
            assert!(
                (p - target).norm() < 1e-9 && (z_t - a.into_inner()).norm() < 1e-9,
                "IK at ({r}, {z}) along {a:?}: FK gives {p:?} along {z_t:?}"
            );
            out.any = true;
            out.base_angles.push(wrap(s.q[0]));
            if joint_inside(arm, &s.q, 0) && base_allows(yaw, s.q[0]) {
                hit = true;
                let m = arm.jacobian(&s.q).position_manipulability();
                out.best_manipulability =
                    Some(out.best_manipulability.map_or(m, |b: f64| b.max(m)));
            }
        }
        out.hits += usize::from(hit);
    }
    out
}

/// Every reachable cell has an IK solution at its centre, inside the limits of joints 2–5
/// and clear of the plane; the index is the fraction of directions with one whose base is
/// inside its limits too; unreachable cells have none; the ends of every pitch range give
/// valid, clear solutions with the tool at that pitch.
#[test]
fn every_cell_is_confirmed_by_ik_at_its_centre() {
    let arm = Arm::nominal();
    let map = compute(&arm, &spec(0.02, 40, plane()));
    let n = map.spec.directions;
    let mut reachable = 0;
    for iz in 0..map.nz {
        for ir in 0..map.nr {
            let c = *map.cell(ir, iz).unwrap();
            let (r, z) = map.center(ir, iz);
            let found = search_centre(&arm, &map, r, z);
            if c.settled_by_position() && !found.any {
                // Reached by no sampled direction: its one base angle is that of a
                // configuration the position-only problem found; an independent solve.
                let w = reach_point(
                    &arm,
                    &map.spec.obstacles,
                    &Vector3::new(r, 0.0, z),
                    Base::Free,
                    Clearance::Here,
                )
                .witness;
                assert!(w.is_some(), "cell ({ir}, {iz}) settled but not reachable");
                reachable += 1;
                continue;
            }
            // Along the directions: the base-angle arc exists exactly when IK finds a
            // solution (cells reached only by the roll-0 pitch sweep are checked below).
            assert_eq!(
                c.yaw_range.is_some(),
                found.any,
                "cell ({ir}, {iz}) at ({r:.3}, {z:.3}): the map has a base arc = {}, the IK search finds a solution: {}",
                c.yaw_range.is_some(),
                found.any
            );
            reachable += usize::from(c.reachable());
            assert_eq!(
                c.index,
                found.hits as f64 / n as f64,
                "cell ({ir}, {iz}) at ({r:.3}, {z:.3}): index {} but {} of {n} directions reach it with the base inside",
                c.index,
                found.hits
            );
            assert!(c.index == 0.0 || c.reachable());
            // The yaw range holds every solution's base angle (modulo 2π), and its ends
            // are solutions' base angles.
            if let Some((lo, hi)) = c.yaw_range {
                let same = |a: f64, b: f64| wrap(a - b).abs() < 1e-12;
                for &q in &found.base_angles {
                    assert!(
                        (-1..=1).any(|k| {
                            let q = q + f64::from(k) * TAU;
                            q >= lo - 1e-12 && q <= hi + 1e-12
                        }),
                        "cell ({ir}, {iz}): base angle {q} outside the yaw range ({lo}, {hi})"
                    );
                }
                assert!(
                    found.base_angles.iter().any(|&q| same(q, lo))
                        && found.base_angles.iter().any(|&q| same(q, hi)),
                    "cell ({ir}, {iz}): the yaw range ({lo}, {hi}) does not end at solutions"
                );
            }
            // Manipulability: the best over the solutions counted by the index.
            match found.best_manipulability {
                Some(m) => {
                    assert!(
                        (c.manipulability - m).abs() <= 1e-12 * m.max(1e-9),
                        "cell ({ir}, {iz}): {} vs {m}",
                        c.manipulability
                    );
                    assert!(
                        c.tick_error_m > 0.0 && c.tick_error_m < 0.05,
                        "cell ({ir}, {iz}): tick error {}",
                        c.tick_error_m
                    );
                }
                None => assert!(c.manipulability == 0.0 && c.tick_error_m == 0.0),
            }
            // The pitch range's ends.
            if let Some((lo, hi)) = c.pitch_range {
                assert!(
                    lo <= hi && lo >= -PI && hi < PI,
                    "cell ({ir}, {iz}): pitch range ({lo}, {hi})"
                );
                for phi in [lo, hi] {
                    let target = Vector3::new(r, 0.0, z);
                    let ok = arm.ik_pitch(&target, phi).valid().any(|s| {
                        let (p, z_t) = arm.tool_point_and_approach(&s.q);
                        // φ0 from straight down, positive away from the yaw axis (azimuth 0: +x).
                        let want = Vector3::new(phi.sin(), 0.0, -phi.cos());
                        arm.within_limits(&s.q, 0.0)
                            && s.q[3] == 0.0
                            && clear(&arm, &s.q, &map.spec.obstacles)
                            && (p - target).norm() < 1e-9
                            && (z_t - want).norm() < 1e-9
                    });
                    assert!(
                        ok,
                        "cell ({ir}, {iz}) at ({r:.3}, {z:.3}): no valid clear pitch solution at φ0 = {phi}"
                    );
                }
            }
        }
    }
    assert!(reachable > 100, "only {reachable} reachable cells");
}

/// A cell where some configuration with every joint inside its limits (the pitch sweep's
/// solutions are checked against all five) reaches the centre is, by `Cell::reachable`'s
/// contract ("any configuration inside the joint limits of joints 2–5 reaches the cell"),
/// reachable — and the summary counts it.
#[test]
fn a_cell_with_a_pitch_range_is_reachable() {
    let arm = Arm::nominal();
    for (res, dirs) in [(0.02, 40), (0.01, 60)] {
        let map = compute(&arm, &spec(res, dirs, plane()));
        let bad = cells_where(&map, |c| c.pitch_range.is_some() && !c.reachable());
        assert!(
            bad.is_empty(),
            "{res} m × {dirs} directions: {} cells have a pitch range (a valid, clear configuration at \
             their centre) but no yaw range, so reachable() is false and the summary leaves them out; e.g. {}",
            bad.len(),
            bad.iter()
                .take(6)
                .map(|&(ir, iz)| {
                    let (r, z) = map.center(ir, iz);
                    format!(
                        "({r:.3}, {z:.3}) pitch {:?}",
                        map.cell(ir, iz).unwrap().pitch_range
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

/// `index` counts the directions reached at azimuth 0 with the base inside its limits, and
/// the roll-0 pitch sweep is done at azimuth 0 inside all limits too, so a cell is
/// reachable at azimuth 0 exactly when its index is positive or it has a pitch range.
#[test]
fn reachable_at_azimuth_zero_iff_the_index_is_positive() {
    let arm = Arm::nominal();
    let map = compute(&arm, &spec(0.02, 40, plane()));
    // (Cells settled by the position-only problem have index 0 and no pitch range.)
    let bad = cells_where(&map, |c| {
        !c.settled_by_position()
            && c.reachable_at(0.0, map.yaw_limits) != (c.index > 0.0 || c.pitch_range.is_some())
    });
    assert!(
        bad.is_empty(),
        "{} cells disagree, e.g. {}",
        bad.len(),
        bad.iter()
            .take(5)
            .map(|&(ir, iz)| {
                let c = map.cell(ir, iz).unwrap();
                let (r, z) = map.center(ir, iz);
                format!(
                    "({r:.3}, {z:.3}): index {}, yaw range {:?}, reachable_at(0) {}",
                    c.index,
                    c.yaw_range,
                    c.reachable_at(0.0, map.yaw_limits)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    );
}

// ---------------------------------------------------------------------------------------
// 3. Determinism
// ---------------------------------------------------------------------------------------

fn in_pool(threads: usize, arm: &Arm, spec: &MapSpec) -> Map {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| compute(arm, spec))
}

fn summary_bits(m: &Map) -> [u64; 5] {
    let s = m.summary();
    [
        s.volume_m3.to_bits(),
        s.mean_index.to_bits(),
        s.max_reach_m.to_bits(),
        s.reachable_cells as u64,
        s.evaluations,
    ]
}

/// The same map, bit for bit, on one thread, on two, and on a second run.
#[test]
fn map_is_the_same_for_any_thread_count() {
    let arm = Arm::nominal();
    for spec in [spec(0.02, 40, plane()), spec(0.025, 30, deck())] {
        let one = in_pool(1, &arm, &spec);
        let two = in_pool(2, &arm, &spec);
        let again = in_pool(2, &arm, &spec);
        assert!(one == two, "1 thread and 2 threads differ");
        assert!(two == again, "two runs on 2 threads differ");
        // `==` on f64 equates 0.0 and −0.0: compare the bits too.
        let bits = |m: &Map| -> Vec<u64> {
            m.cells
                .iter()
                .flat_map(|c| {
                    let (p0, p1) = c.pitch_range.unwrap_or((9.0, 9.0));
                    let (y0, y1) = c.yaw_range.unwrap_or((9.0, 9.0));
                    [c.index, p0, p1, y0, y1, c.manipulability, c.tick_error_m].map(f64::to_bits)
                })
                .collect()
        };
        assert!(bits(&one) == bits(&two) && bits(&two) == bits(&again));
        assert_eq!(summary_bits(&one), summary_bits(&two));
        assert_eq!(summary_bits(&two), summary_bits(&again));
        assert!(one.summary().reachable_cells > 0 && one.evaluations > 0);
    }
}

// ---------------------------------------------------------------------------------------
// 4. Bad arguments
// ---------------------------------------------------------------------------------------

#[test]
fn bad_arguments_are_errors() {
    let arm = Arm::nominal();
    let good = spec(0.02, 20, plane());
    let with_res = |r: f64| MapSpec {
        resolution_m: r,
        ..good.clone()
    };
    for r in [
        0.0,
        -0.01,
        -0.0,
        1e-6,
        4.9e-4,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        match Map::compute(&arm, &with_res(r)) {
            Err(MapError::BadResolution(got)) => assert_eq!(got.to_bits(), r.to_bits()),
            other => panic!("resolution {r}: {other:?}"),
        }
    }
    match Map::compute(&arm, &with_res(f64::NAN)) {
        Err(MapError::BadResolution(got)) => assert!(got.is_nan()),
        other => panic!("resolution NaN: {other:?}"),
    }
    let no_dirs = MapSpec {
        directions: 0,
        ..good.clone()
    };
    assert_eq!(Map::compute(&arm, &no_dirs), Err(MapError::NoDirections(0)));
    for step in [0.0, -0.1, f64::INFINITY] {
        let s = MapSpec {
            pitch_step_rad: step,
            ..good.clone()
        };
        assert_eq!(
            Map::compute(&arm, &s),
            Err(MapError::BadPitchStep(step)),
            "pitch step {step}"
        );
    }
    let s = MapSpec {
        pitch_step_rad: f64::NAN,
        ..good.clone()
    };
    assert!(matches!(Map::compute(&arm, &s), Err(MapError::BadPitchStep(x)) if x.is_nan()));
    // The messages name the value.
    assert!(MapError::BadResolution(-0.01).to_string().contains("-0.01"));
    assert!(MapError::NoDirections(0).to_string().contains('0'));
    // The error is checked before anything is computed: the resolution wins over the rest.
    let all_bad = MapSpec {
        resolution_m: 0.0,
        directions: 0,
        pitch_step_rad: 0.0,
        ..good.clone()
    };
    assert_eq!(
        Map::compute(&arm, &all_bad),
        Err(MapError::BadResolution(0.0))
    );
    // And the same spec with good values computes.
    assert!(Map::compute(&arm, &good).is_ok());
}

// ---------------------------------------------------------------------------------------
// 5. Summary sanity, and narrowing the limits
// ---------------------------------------------------------------------------------------

fn full_reach(arm: &Arm) -> f64 {
    let g = &arm.geometry;
    g.r_sk1 + g.l_cl1 + g.l_cl2 + g.l_cl3 + g.l_cl4 + g.l_pr
}

#[test]
fn summary_is_sane() {
    let arm = Arm::nominal();
    let res = 0.02;
    let map = compute(&arm, &spec(res, 40, plane()));
    let s = map.summary();
    let reach = full_reach(&arm);
    let sphere = 4.0 / 3.0 * PI * reach.powi(3);
    assert!(
        s.volume_m3 > 0.0 && s.volume_m3 < sphere,
        "volume {} vs sphere {sphere}",
        s.volume_m3
    );
    // Above the plane only: less than the half sphere, more than a tenth of it.
    assert!(
        s.volume_m3 < sphere / 2.0 && s.volume_m3 > sphere / 10.0,
        "volume {}",
        s.volume_m3
    );
    assert!(
        s.mean_index > 0.0 && s.mean_index <= 1.0,
        "mean index {}",
        s.mean_index
    );
    assert!(
        s.max_reach_m <= reach,
        "max reach {} beyond the stretched arm {reach}",
        s.max_reach_m
    );
    // Stretched horizontally at shoulder height (q2 = −90° is inside the limits) the arm
    // reaches `reach`: the farthest reachable centre lies within a few cells of it.
    assert!(
        s.max_reach_m > reach - 3.0 * res,
        "max reach {} vs {reach}",
        s.max_reach_m
    );
    assert_eq!(s.reachable_cells, cells_where(&map, Cell::reachable).len());
    assert_eq!(s.evaluations, map.evaluations);
    // Nothing below the plane is reachable (z centres below 0, by the cell's lower half).
    for (ir, iz) in cells_where(&map, Cell::reachable) {
        let (_, z) = map.center(ir, iz);
        assert!(
            z >= 0.0,
            "cell ({ir}, {iz}) at z = {z} is reachable under the mounting plane"
        );
    }
    // The volume is the Pappus sum over the reachable cells.
    let v: f64 = cells_where(&map, Cell::reachable)
        .into_iter()
        .map(|(ir, iz)| {
            map.center(ir, iz).0
                * res
                * res
                * map.cell(ir, iz).unwrap().azimuth_coverage(map.yaw_limits)
        })
        .sum();
    assert!((v - s.volume_m3).abs() < 1e-12, "{v} vs {}", s.volume_m3);
    // An empty map summarises to zeros (an arm whose cells are all cut away by a box).
    let everything = Obstacles {
        mounting_plane: true,
        boxes: vec![BoxObstacle {
            min: [-1.0, -1.0, -1.0],
            max: [1.0, 1.0, 1.0],
        }],
    };
    let empty = compute(&arm, &spec(0.04, 10, everything)).summary();
    assert_eq!(
        (
            empty.volume_m3,
            empty.mean_index,
            empty.max_reach_m,
            empty.reachable_cells
        ),
        (0.0, 0.0, 0.0, 0)
    );
}

/// Narrowing a joint's limits never adds a reachable cell, direction, pitch or base angle.
#[test]
fn narrower_limits_never_grow_the_map() {
    let nominal = Arm::nominal();
    let sp = spec(0.02, 40, plane());
    let wide = compute(&nominal, &sp);
    for (section, value) in [
        ("servo.shoulder", "100"),
        ("servo.elbow", "90"),
        ("servo.wrist_pitch", "80"),
        ("servo.base", "100"),
    ] {
        let text = edited_toml(section, "min", value);
        let arm = Arm::from_toml_str(&text, "t").unwrap_or_else(|e| panic!("{section}: {e}"));
        assert_ne!(
            arm.all_limits(),
            nominal.all_limits(),
            "{section}: the edit changed nothing"
        );
        let narrow = compute(&arm, &sp);
        assert_eq!(
            (narrow.nr, narrow.nz, narrow.r0_m, narrow.z0_m),
            (wide.nr, wide.nz, wide.r0_m, wide.z0_m)
        );
        let mut lost = 0;
        for (i, (n, w)) in narrow.cells.iter().zip(&wide.cells).enumerate() {
            let at = (i % wide.nr, i / wide.nr);
            // The edge cells settled by the position-only problem are searched from each
            // map's own grid of wrist angles, so a single one may differ; the sampled
            // reachability is monotone.
            assert!(
                !n.reachable() || w.reachable() || n.settled_by_position(),
                "{section}: cell {at:?} reachable only with the narrower limits"
            );
            assert!(
                n.index <= w.index,
                "{section}: cell {at:?} index {} > {}",
                n.index,
                w.index
            );
            // The azimuths served only shrink (arcs are representations: compare the sets).
            if let (Some(a), Some(b)) = (n.yaw_range, w.yaw_range)
                && !n.settled_by_position()
                && !w.settled_by_position()
            {
                assert!(
                    azimuths_inside(n, w, narrow.yaw_limits, wide.yaw_limits),
                    "{section}: cell {at:?} yaw range {a:?} outside {b:?}"
                );
            }
            if let Some(a) = n.pitch_range {
                let b = w.pitch_range.unwrap_or_else(|| {
                    panic!("{section}: cell {at:?} has a pitch range only when narrower")
                });
                assert!(
                    a.0 >= b.0 && a.1 <= b.1,
                    "{section}: cell {at:?} pitch range {a:?} outside {b:?}"
                );
            }
            lost += usize::from(w.index > n.index || (w.reachable() && !n.reachable()));
        }
        let (ns, ws) = (narrow.summary(), wide.summary());
        assert!(
            ns.volume_m3 <= ws.volume_m3,
            "{section}: volume {} > {}",
            ns.volume_m3,
            ws.volume_m3
        );
        assert!(ns.reachable_cells <= ws.reachable_cells);
        assert!(lost > 0, "{section}: narrowing the limits changed no cell");
        if section == "servo.base" {
            // The base is swept: its limits change the index, never which cells have
            // solutions along the directions (the arc standing for them may be cut where a
            // gap is wider than the narrower base range).
            for (n, w) in narrow.cells.iter().zip(&wide.cells) {
                assert_eq!(n.yaw_range.is_some(), w.yaw_range.is_some());
            }
        } else {
            assert!(
                ns.reachable_cells < ws.reachable_cells || ns.volume_m3 < ws.volume_m3,
                "{section}: same volume"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// 6. Obstacles
// ---------------------------------------------------------------------------------------

/// Cell by cell, `boxed` (more obstacles) never reaches what `free` does not: returns the
/// cells it removes and those whose index or yaw range it narrows.
fn only_removes(free: &Map, boxed: &Map, what: &str) -> (usize, usize) {
    let (mut removed, mut narrowed) = (0, 0);
    for (i, (b, f)) in boxed.cells.iter().zip(&free.cells).enumerate() {
        let at = free.center(i % free.nr, i / free.nr);
        assert!(
            !b.reachable() || f.reachable(),
            "{what}: cell at {at:?} reachable only with the box"
        );
        assert!(
            b.index <= f.index,
            "{what}: cell at {at:?}: index {} with the box, {} without",
            b.index,
            f.index
        );
        if let Some(p) = b.pitch_range {
            let q = f
                .pitch_range
                .unwrap_or_else(|| panic!("{what}: cell at {at:?} has pitches only with the box"));
            assert!(
                p.0 >= q.0 && p.1 <= q.1,
                "{what}: cell at {at:?}: pitch {p:?} with the box, {q:?} without"
            );
        }
        if let (Some(p), Some(q)) = (b.yaw_range, f.yaw_range) {
            assert!(
                azimuths_inside(b, f, boxed.yaw_limits, free.yaw_limits),
                "{what}: cell at {at:?}: yaw {p:?} with the box, {q:?} without"
            );
        }
        removed += usize::from(f.reachable() && !b.reachable());
        narrowed += usize::from(
            b.index < f.index || b.yaw_range != f.yaw_range || b.pitch_range != f.pitch_range,
        );
    }
    assert!(
        boxed.summary().volume_m3 <= free.summary().volume_m3,
        "{what}: the volume grew"
    );
    (removed, narrowed)
}

/// Boxes only remove: reachable cells, directions, pitches, base angles.
#[test]
fn an_obstacle_only_removes() {
    let arm = Arm::nominal();
    let free = compute(&arm, &spec(0.02, 40, plane()));
    // The deck behind the yaw axis: the map's plane (azimuth 0) lies ahead of it, so it
    // only cuts the solutions that fold back over the base.
    let (_, narrowed) = only_removes(&free, &compute(&arm, &spec(0.02, 40, deck())), "deck");
    assert!(narrowed > 0, "the deck changed no cell");
    // A box on the mounting surface ahead, in the map's plane: cells inside it go.
    let ahead = BoxObstacle {
        min: [0.15, -0.1, -0.05],
        max: [0.3, 0.1, 0.08],
    };
    let obstacles = Obstacles {
        mounting_plane: true,
        boxes: vec![ahead],
    };
    let boxed = compute(&arm, &spec(0.02, 40, obstacles));
    let (removed, narrowed) = only_removes(&free, &boxed, "box ahead");
    assert!(
        removed > 10 && narrowed > removed,
        "the box ahead removed {removed} cells, narrowed {narrowed}"
    );
    for (ir, iz) in cells_where(&boxed, Cell::reachable) {
        let (r, z) = boxed.center(ir, iz);
        // (1 µm in from the faces: a centre on a face is a matter of rounding.)
        let deep = BoxObstacle {
            min: ahead.min.map(|x| x + 1e-6),
            max: ahead.max.map(|x| x - 1e-6),
        };
        assert!(
            !inside(&deep, &Vector3::new(r, 0.0, z)),
            "({r}, {z}) inside the box is reachable"
        );
    }
    assert!(boxed.summary().volume_m3 < free.summary().volume_m3);
}

/// A box is not symmetric about the yaw axis, so clearance found at azimuth 0 says nothing
/// about other azimuths: the swept answers (`reachable_at`, the coverage, the volume) must
/// at least never claim a tool point inside the box itself, where no configuration is
/// clear (its last link ends in the box).
#[test]
fn the_sweep_claims_no_point_inside_a_box() {
    let arm = Arm::nominal();
    let map = compute(&arm, &spec(0.02, 40, deck()));
    let deck = map.spec.obstacles.boxes[0];
    let mut claims = Vec::new();
    for (ir, iz) in cells_where(&map, Cell::reachable) {
        let (r, z) = map.center(ir, iz);
        let c = map.cell(ir, iz).unwrap();
        for k in 0..72 {
            let theta = -PI + k as f64 * TAU / 72.0;
            let p = Vector3::new(r * theta.cos(), r * theta.sin(), z);
            if inside(&deck, &p) && c.reachable_at(theta, map.yaw_limits) {
                // Confirm with IK that nothing is clear there.
                assert!(!reachable_by_ik_at(&arm, &map, r, z, theta));
                claims.push(format!("({:.3}, {:.3}, {:.3})", p.x, p.y, p.z));
            }
        }
    }
    assert!(
        claims.is_empty(),
        "{} (cell, azimuth) pairs on a 5° grid put the tool point inside the deck {deck:?} and are \
         claimed reachable, e.g. {}",
        claims.len(),
        claims
            .iter()
            .take(5)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ")
    );
}

/// Whether a point lies in the closed box.
fn inside(b: &BoxObstacle, p: &Vector3<f64>) -> bool {
    (0..3).all(|i| p[i] >= b.min[i] && p[i] <= b.max[i])
}

/// Distance from a point to the closed box.
fn distance(b: &BoxObstacle, p: &Vector3<f64>) -> f64 {
    (0..3)
        .map(|i| (b.min[i] - p[i]).max(0.0).max(p[i] - b.max[i]))
        .map(|d| d * d)
        .sum::<f64>()
        .sqrt()
}

#[test]
fn box_segment_test_matches_sampling() {
    let mut rng = StdRng::seed_from_u64(20_261_214);
    let samples = 2_000;
    let (mut hits, mut parallel, mut grazing) = (0, 0, 0);
    for case in 0..2_000 {
        let min: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
        let max: [f64; 3] = std::array::from_fn(|i| min[i] + rng.random_range(0.01..0.6));
        let b = BoxObstacle { min, max };
        let mut a = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let mut e = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        match case % 8 {
            // Parallel to one or two axes (the slab test's zero-direction branch).
            0 => e[case / 8 % 3] = a[case / 8 % 3],
            1 => {
                e[0] = a[0];
                e[2] = a[2];
            }
            // A point.
            2 if case % 16 == 2 => e = a,
            // Starting inside the box.
            3 => a = Vector3::from_fn(|i, _| rng.random_range(min[i]..max[i])),
            // Endpoint on a face.
            4 => {
                let k = case / 8 % 3;
                e[k] = if rng.random_bool(0.5) { min[k] } else { max[k] };
            }
            _ => {}
        }
        parallel += usize::from((0..3).any(|i| a[i] == e[i]));
        let got = b.hits_segment(&a, &e);
        let points: Vec<Vector3<f64>> = (0..=samples)
            .map(|k| a + (e - a) * (k as f64 / samples as f64))
            .collect();
        let sampled = points.iter().any(|p| inside(&b, p));
        if sampled {
            assert!(
                got,
                "case {case}: {a:?}–{e:?} passes through {b:?} but hits_segment says no"
            );
        } else if got {
            // A hit between the samples: the segment must pass within a sample step.
            let step = (e - a).norm() / samples as f64;
            let nearest = points
                .iter()
                .map(|p| distance(&b, p))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= step + 1e-12,
                "case {case}: {a:?}–{e:?} said to hit {b:?}, stays {nearest} away"
            );
            grazing += 1;
        }
        hits += usize::from(got);
    }
    assert!(
        hits > 300 && hits < 1_700,
        "{hits} hits: the cases do not test both outcomes"
    );
    assert!(parallel > 400, "{parallel} axis-parallel cases");
    assert!(grazing < 20, "{grazing} hits between samples");
}

// ---------------------------------------------------------------------------------------
// 7. The Fibonacci sphere
// ---------------------------------------------------------------------------------------

#[test]
fn fibonacci_sphere_is_near_uniform() {
    assert!(fibonacci_sphere(0).is_empty());
    for n in [1, 2, 3, 40, 500] {
        let d = fibonacci_sphere(n);
        assert_eq!(d.len(), n);
        assert!(
            d.iter()
                .all(|v| (v.norm() - 1.0).abs() < 1e-12 && v.iter().all(|x| x.is_finite()))
        );
    }
    let n = 500;
    let d = fibonacci_sphere(n);
    let mean: Vector3<f64> = d.iter().map(|v| v.into_inner()).sum::<Vector3<f64>>() / n as f64;
    assert!(mean.norm() < 0.01, "mean {mean:?}");
    let angle = |a: &Unit<Vector3<f64>>, b: &Unit<Vector3<f64>>| a.cross(b).norm().atan2(a.dot(b));
    let nearest: Vec<f64> = (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| j != i)
                .map(|j| angle(&d[i], &d[j]))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let spacing = (4.0 * PI / n as f64).sqrt();
    let worst = nearest.iter().copied().fold(0.0, f64::max);
    let closest = nearest.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        worst < 2.5 * spacing,
        "largest gap {worst} rad vs spacing {spacing}"
    );
    // …and no clumping: no two directions much closer than the spacing.
    assert!(
        closest > 0.3 * spacing,
        "closest pair {closest} rad vs spacing {spacing}"
    );
    // Every hemisphere holds about half of them.
    for axis in [
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, -2.0, 0.5).normalize(),
    ] {
        let up = d.iter().filter(|v| v.dot(&axis) > 0.0).count();
        assert!(
            (up as f64 - n as f64 / 2.0).abs() < 0.05 * n as f64,
            "{up} of {n} on the side of {axis:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// 8. The azimuth sweep against IK at other azimuths
// ---------------------------------------------------------------------------------------

/// Direct check: at azimuth θ, the cell's centre rotated to (r cos θ, r sin θ, z), with the
/// map's direction set rotated with it, has a solution inside all five limits and clear of
/// the plane. (Rotating the directions makes this exactly the map's question at azimuth 0;
/// the plane is symmetric about the yaw axis.)
fn reachable_by_ik_at(arm: &Arm, map: &Map, r: f64, z: f64, theta: f64) -> bool {
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), theta);
    let target = Vector3::new(r * theta.cos(), r * theta.sin(), z);
    fibonacci_sphere(map.spec.directions).into_iter().any(|a| {
        let a = Unit::new_unchecked(rot * a.into_inner());
        arm.ik_approach(&target, &a).iter().any(|s| {
            arm.within_limits(&s.q, LIMIT_TOL)
                && clear(arm, &s.q, &map.spec.obstacles)
                && (arm.tool_point_and_approach(&s.q).0 - target).norm() < 1e-9
        })
    })
}

#[test]
fn azimuth_sweep_agrees_with_ik_at_other_azimuths() {
    let arm = Arm::nominal();
    let map = compute(&arm, &spec(0.02, 40, plane()));
    let yaw = map.yaw_limits;
    assert_eq!(yaw, arm.all_limits()[0]);
    // A far cell ahead at mid height, a high one near the yaw axis, one just above the
    // plane (reached also by folding back over the top), and a low one close in.
    let picks = [
        (0.30, 0.15),
        (0.03, 0.35),
        (0.13, 0.01),
        (0.19, 0.03),
        (0.35, 0.25),
    ];
    let thetas: Vec<f64> = (0..24)
        .map(|k| -PI + (k as f64 + 0.5) * TAU / 24.0)
        .collect();
    let mut problems = Vec::new();
    for (r, z) in picks {
        let (ir, iz) = map.locate(r, z).unwrap();
        let c = *map.cell(ir, iz).unwrap();
        let (r, z) = map.center(ir, iz);
        assert!(
            c.reachable(),
            "the picked cell at ({r}, {z}) is not reachable"
        );
        let mut agree = 0;
        for &theta in &thetas {
            let direct = reachable_by_ik_at(&arm, &map, r, z, theta);
            // IK finds it ⇒ the map says so (never an under-claim)…
            assert!(
                !direct || c.reachable_at(theta, yaw),
                "({r:.3}, {z:.3}) at θ = {theta:.3}: IK reaches it, the map says no"
            );
            // …and the map says so ⇒ IK finds it.
            if c.reachable_at(theta, yaw) && !direct {
                problems.push(format!("({r:.3}, {z:.3}) at θ = {theta:.3}: the map says reachable (yaw range {:?}), no IK solution", c.yaw_range));
            } else {
                agree += 1;
            }
        }
        // The coverage is the measure of the azimuths where IK finds it (± one grid step
        // at each end of each interval).
        let measured = agree_measure(&arm, &map, r, z, map.cell(ir, iz).unwrap());
        let claimed = c.azimuth_coverage(yaw);
        if (measured - claimed).abs() > 4.0 * TAU / 360.0 {
            problems.push(format!(
                "({r:.3}, {z:.3}): azimuth coverage {claimed:.3} rad, IK reaches it over {measured:.3} rad (agreeing at {agree} of 24 azimuths)"
            ));
        }
        // The coverage is also the measure of reachable_at (consistency of the two).
        let n = 3_600;
        let by_flag = (0..n)
            .filter(|k| c.reachable_at(-PI + (*k as f64 + 0.5) * TAU / n as f64, yaw))
            .count() as f64
            * TAU
            / n as f64;
        assert!(
            (by_flag - claimed).abs() < 2.0 * TAU / n as f64,
            "({r}, {z}): reachable_at covers {by_flag}, coverage {claimed}"
        );
    }
    assert!(
        problems.is_empty(),
        "the azimuth sweep over-claims:\n{}",
        problems.join("\n")
    );
}

/// The measure of azimuths \[rad\] where IK reaches the centre, on a 1° grid: the base
/// angles of the solutions at azimuth 0 (collected once), shifted by θ into the limits.
fn agree_measure(arm: &Arm, map: &Map, r: f64, z: f64, c: &Cell) -> f64 {
    let mut angles = search_centre(arm, map, r, z).base_angles;
    // A roll-0 pitch solution at azimuth 0 has its base at 0; one behind, at π.
    if c.pitch_range.is_some() {
        angles.push(0.0);
    }
    if c.behind.pitch_range.is_some() {
        angles.push(PI);
    }
    let yaw = arm.all_limits()[0];
    let n = 360;
    (0..n)
        .filter(|k| {
            let theta = -PI + (*k as f64 + 0.5) * TAU / n as f64;
            angles.iter().any(|q| base_allows(yaw, q + theta))
        })
        .count() as f64
        * TAU
        / n as f64
}

/// The summary's volume against the volume swept by the solutions' actual base angles
/// (not the interval between the smallest and the largest, which wraps across ±π).
#[test]
fn volume_counts_only_azimuths_that_are_reached() {
    let arm = Arm::nominal();
    let res = 0.02;
    let map = compute(&arm, &spec(res, 40, plane()));
    let mut exact = 0.0;
    let mut worst = (0.0, (0.0, 0.0));
    for (ir, iz) in cells_where(&map, Cell::reachable) {
        let (r, z) = map.center(ir, iz);
        if map.cell(ir, iz).unwrap().settled_by_position() {
            // One base angle: the base range's width of azimuths, exactly.
            let (lo, hi) = map.yaw_limits;
            let c = map.cell(ir, iz).unwrap().azimuth_coverage(map.yaw_limits);
            assert!((c - (hi - lo)).abs() < 1e-12);
            exact += r * res * res * c;
            continue;
        }
        let measured = agree_measure(&arm, &map, r, z, map.cell(ir, iz).unwrap());
        exact += r * res * res * measured;
        let over = map.cell(ir, iz).unwrap().azimuth_coverage(map.yaw_limits) - measured;
        if over > worst.0 {
            worst = (over, (r, z));
        }
    }
    let s = map.summary();
    assert!(
        (s.volume_m3 - exact).abs() < 0.01 * exact,
        "volume {:.5} m³, swept by the solutions {:.5} m³ ({:+.1} %); worst cell at {:?} over-claims {:.2} rad",
        s.volume_m3,
        exact,
        100.0 * (s.volume_m3 / exact - 1.0),
        worst.1,
        worst.0
    );
}

// ---------------------------------------------------------------------------------------
// The grid: locate, center, nearest_reachable
// ---------------------------------------------------------------------------------------

#[test]
fn grid_lookups_are_consistent() {
    let arm = Arm::nominal();
    let res = 0.02;
    let map = compute(&arm, &spec(res, 20, plane()));
    assert_eq!(map.cells.len(), map.nr * map.nz);
    // The grid covers the stretched arm in every direction.
    let g = &arm.geometry;
    let l = g.l_cl1 + g.forearm() + g.hand();
    assert!(map.center(map.nr - 1, 0).0 + res / 2.0 >= full_reach(&arm));
    assert!(
        map.z0_m - res / 2.0 <= g.h_sk1 - l
            && map.center(0, map.nz - 1).1 + res / 2.0 >= g.h_sk1 + l
    );
    for iz in 0..map.nz {
        for ir in 0..map.nr {
            let (r, z) = map.center(ir, iz);
            assert_eq!(map.locate(r, z), Some((ir, iz)));
            // Points well inside the cell locate to it.
            for (dr, dz) in [(0.49, 0.49), (-0.49, 0.49), (0.49, -0.49), (-0.49, -0.49)] {
                assert_eq!(map.locate(r + dr * res, z + dz * res), Some((ir, iz)));
            }
        }
    }
    assert_eq!(map.locate(-res, 0.1), None);
    assert_eq!(map.locate(full_reach(&arm) + 2.0 * res, 0.1), None);
    assert_eq!(map.locate(0.1, 1.0), None);
    assert_eq!(map.cell(map.nr, 0), None);
}

/// With a box the sweep may under-claim but never over-claim: wherever a cell's swept
/// answer says reachable at azimuth θ, the IK at θ (the direction sample turned with it,
/// and the roll-0 pitch sweep) finds a configuration inside every limit and clear of the
/// plane and the box. Checked on every reachable cell of a coarse map with the deck, at
/// 36 azimuths, for the deck behind the axis, a block ahead and a wall to the left.
#[test]
fn with_a_box_the_sweep_never_over_claims() {
    let boxed = |min: [f64; 3], max: [f64; 3]| Obstacles {
        mounting_plane: true,
        boxes: vec![BoxObstacle { min, max }],
    };
    for obstacles in [
        deck(),
        boxed([0.15, -0.1, -0.05], [0.3, 0.1, 0.08]),
        boxed([-0.3, 0.15, -0.05], [0.3, 0.25, 0.3]),
    ] {
        never_over_claims(obstacles);
    }
}

fn never_over_claims(obstacles: Obstacles) {
    let arm = Arm::nominal();
    let map = compute(&arm, &spec(0.03, 30, obstacles));
    let yaw = map.yaw_limits;
    let steps = (TAU / map.spec.pitch_step_rad).round() as usize;
    let mut claims = 0;
    let mut over = Vec::new();
    for (ir, iz) in cells_where(&map, Cell::reachable) {
        let (r, z) = map.center(ir, iz);
        let c = map.cell(ir, iz).unwrap();
        if c.settled_by_position() {
            continue;
        }
        for k in 0..36 {
            let theta = -PI + (k as f64 + 0.5) * TAU / 36.0;
            if !c.reachable_at(theta, yaw) {
                continue;
            }
            claims += 1;
            let target = Vector3::new(r * theta.cos(), r * theta.sin(), z);
            let by_pitch = (0..steps).any(|s| {
                let phi = -PI + s as f64 * map.spec.pitch_step_rad;
                arm.ik_pitch(&target, phi).iter().any(|s| {
                    arm.within_limits(&s.q, LIMIT_TOL) && clear(&arm, &s.q, &map.spec.obstacles)
                })
            });
            if !by_pitch && !reachable_by_ik_at(&arm, &map, r, z, theta) {
                over.push(format!("({r:.3}, {z:.3}) at θ = {theta:.3}"));
            }
        }
    }
    assert!(claims > 1000, "only {claims} claims checked");
    assert!(
        over.is_empty(),
        "{:?}: {} of {claims} claims have no clear configuration, e.g. {}",
        map.spec.obstacles.boxes,
        over.len(),
        over.iter().take(5).cloned().collect::<Vec<_>>().join(", ")
    );
}

#[test]
fn the_cell_count_is_the_cells_computed_and_the_ticks_given() {
    let arm = Arm::nominal();
    for res in [0.02, 0.0137, 0.05] {
        let spec = spec(res, 8, plane());
        let ticks = std::sync::atomic::AtomicU64::new(0);
        let map = Map::compute_with_progress(&arm, &spec, &|| {
            ticks.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        let count = spec.cell_count(&arm);
        assert_eq!(count, (map.nr * map.nz) as u64, "{res} m");
        assert_eq!(count, map.cells.len() as u64, "{res} m");
        assert_eq!(count, ticks.into_inner(), "{res} m");
    }
}

#[test]
fn an_analysis_holds_the_map_its_voxels_layer_and_levels_and_says_them_in_json() {
    use planning::workspace::{Analysis, LevelReach, VoxelMap, programmable_accuracy};
    let arm = Arm::nominal();
    let heights = [0.02, 0.1];
    let boxed = compute(&arm, &spec(0.04, 8, deck()));
    let a = Analysis::of_map(&arm, boxed.clone(), &heights, 0.0).unwrap();
    assert_eq!(a.map, boxed);
    assert_eq!(a.voxels, VoxelMap::for_map(&arm, &boxed.spec).unwrap());
    assert!(a.voxels.is_some());
    assert_eq!(a.accuracy, programmable_accuracy(&arm, &boxed, 0.0));
    assert_eq!(
        a.levels,
        heights.map(|z| LevelReach::compute(&arm, &boxed, z, 0.0))
    );
    let j = a.to_json();
    let s = boxed.summary();
    assert_eq!(j["cells"], boxed.nr * boxed.nz);
    assert_eq!(j["reachable_cells"], s.reachable_cells);
    // With a box, the volume over the azimuths reached, and the conservative one beside.
    let az = a.azimuths.as_ref().unwrap();
    assert_eq!(
        *az,
        planning::workspace::AzimuthReach::compute(&arm, &boxed)
    );
    assert_eq!(j["volume_m3"], az.volume_m3(&boxed));
    assert_eq!(j["volume_every_azimuth_m3"], s.volume_m3);
    assert!(az.volume_m3(&boxed) >= s.volume_m3);
    let (v, _) = a.voxels.as_ref().unwrap().volume_and_mean_index();
    assert_eq!(j["voxels"]["volume_m3"], v);
    assert_eq!(
        j["programmable_accuracy"]["cells"],
        a.accuracy.summary().cells
    );
    // In words.
    assert_eq!(
        s.to_string(),
        format!(
            "reachable volume: {:.4} m³; mean reachability index: {:.3}; maximum reach: {:.4} m",
            s.volume_m3, s.mean_index, s.max_reach_m
        )
    );
    let words = a.voxels.as_ref().unwrap().to_string();
    assert!(
        words.starts_with("on a 3-D grid of 40 mm voxels and 8 directions: reachable volume "),
        "{words}"
    );
    // Without boxes the map's volume is exact: no voxels.
    let free = Analysis::of_map(&arm, compute(&arm, &spec(0.04, 8, plane())), &[], 0.0).unwrap();
    assert_eq!(free.voxels, None);
    assert!(free.levels.is_empty());
    assert!(free.to_json()["voxels"].is_null());
}

#[test]
fn the_work_estimate_counts_the_evaluations_a_map_makes() {
    // The estimate's formula against the evaluations counted (small maps).
    let arm = Arm::nominal();
    for (res, directions) in [(0.02, 1), (0.02, 60), (0.04, 300)] {
        let s = spec(res, directions, plane());
        let estimate = s.work_estimate(&arm);
        let map = Map::compute(&arm, &s).unwrap();
        let counted = map.summary().evaluations as f64;
        let ratio = estimate.evaluations / counted;
        assert!(
            (0.67..=1.5).contains(&ratio),
            "{res} m, {directions} directions: estimated {} evaluations, counted {counted}",
            estimate.evaluations
        );
        assert_eq!(estimate.cells, s.cell_count(&arm) as f64);
    }
    // Boxes make every evaluation dearer, and add the voxel map.
    let plain = spec(0.005, 500, plane()).work_estimate(&arm);
    let boxed = spec(0.005, 500, deck()).work_estimate(&arm);
    assert!(boxed.seconds > 1.25 * plain.seconds, "{plain:?} {boxed:?}");
    // The default map is seconds; 0.5 mm with 100 000 directions is hours.
    assert!(plain.seconds < 60.0, "{plain:?}");
    let huge = spec(0.0005, 100_000, plane()).work_estimate(&arm);
    assert!(huge.seconds > 3600.0, "{huge:?}");
}
