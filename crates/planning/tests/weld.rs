#![allow(clippy::unwrap_used)] // test code: a panic is a test failure
//! The weld planner's contract (the paper's section 7), checked from outside: on random
//! seams inside the nominal arm's workspace every reachable point's final, unquantised
//! pose puts the wire tip on the seam and the wire along the torch (or inside its cone)
//! by forward kinematics, with l*_ČL1 = l_ČL1 and every joint inside its limits; the
//! fitted gripper angles agree with an independent bisection; the planar case is solved,
//! not skipped; a seam partly out of reach is refused at its first unreachable point (or
//! welded around it on request); stage 1's error follows its step size as the paper's
//! interpolation predicts; the example jobs plan into valid programs; and no mutation of
//! a job file makes the reader panic.

use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

use arm::{Arm, JointAngles};
use nalgebra::{Unit, UnitVector3, Vector3};
use planning::weld::fit::{FitNode, SOLVED_TOL_M};
use planning::weld::plan::{WeldError, WeldOptions, WeldPlan, plan};
use planning::weld::pose::{WeldPoint, evaluate, planar_poses, wire_of};
use planning::weld::solve::{Solution, SolveSettings, solve, stage1};
use planning::weld::{
    BRANCHES, NEAR_PLANAR, Seam, SweepBranch, WeldJob, closest_sample, l_star_curve, refine_root,
    sweep, sweep_near_planar,
};
use program::Program;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const LINE_TOML: &str = include_str!("../../../programs/weld-line.toml");
const ARC_TOML: &str = include_str!("../../../programs/weld-arc.toml");

/// The stick-out of every seam here \[m\].
const STICK_OUT: f64 = 0.03;
/// Wire tip to seam point, from FK of the final angles \[m\].
const TIP_TOL: f64 = 1e-6;
/// Wire to torch direction (or to the cone's edge), from FK \[rad\].
const TORCH_TOL: f64 = 1e-6;

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// |a − b| modulo 2π.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

fn dir(x: f64, y: f64, z: f64) -> UnitVector3<f64> {
    Unit::new_normalize(Vector3::new(x, y, z))
}

fn settings(cone_rad: f64) -> SolveSettings {
    SolveSettings {
        stick_out_m: STICK_OUT,
        cone_rad,
        sweep_step_rad: 1f64.to_radians(),
    }
}

fn inside_limits(arm: &Arm, q: &JointAngles) -> bool {
    q.iter()
        .zip(arm.all_limits())
        .all(|(q, (lo, hi))| *lo <= *q && *q <= *hi)
}

/// `n` evenly spaced points of `seam`, all with the torch `torch`.
fn points_of(seam: &Seam, n: usize, torch: UnitVector3<f64>) -> Vec<WeldPoint> {
    (0..n)
        .map(|k| {
            let s = seam.length() * k as f64 / (n - 1) as f64;
            WeldPoint {
                s_m: s,
                tip: seam.point(s),
                torch,
            }
        })
        .collect()
}

/// Whether a seam point lies in the region the nominal arm reaches with tilted torches.
fn in_region(p: &Vector3<f64>) -> bool {
    (0.37..=0.45).contains(&p.x) && p.y.abs() <= 0.06 && (0.0..=0.06).contains(&p.z)
}

/// A unit vector within `max_rad` of `axis`, uniformly spread in angle and azimuth.
fn near(rng: &mut StdRng, axis: &UnitVector3<f64>, max_rad: f64) -> UnitVector3<f64> {
    let [e1, e2] = arm::wire_basis(axis);
    let tilt = rng.random_range(0.0..max_rad);
    let az = rng.random_range(-PI..PI);
    Unit::new_normalize(
        axis.into_inner() * tilt.cos() + (e1 * az.cos() + e2 * az.sin()) * tilt.sin(),
    )
}

/// A random line or short arc inside the region, with 5–10 points and a torch within
/// 30° of (0.3, 0.3, −1).
fn random_seam(rng: &mut StdRng) -> (String, Vec<WeldPoint>) {
    let base = dir(0.3, 0.3, -1.0);
    loop {
        let torch = near(rng, &base, 30f64.to_radians());
        let n = rng.random_range(5..=10);
        let c = Vector3::new(
            rng.random_range(0.37..0.45),
            rng.random_range(-0.06..0.06),
            rng.random_range(0.0..0.06),
        );
        let (what, seam) = if rng.random_bool(0.5) {
            let d = near(rng, &Vector3::z_axis(), PI).into_inner();
            let d = Vector3::new(d.x, d.y, 0.3 * d.z);
            let to = c + d * rng.random_range(0.02..0.06);
            (
                format!("line {c:?} → {to:?}"),
                Seam::polyline(vec![c, to]).unwrap(),
            )
        } else {
            let normal = near(rng, &Vector3::z_axis(), 20f64.to_radians());
            let r = rng.random_range(0.01..0.025);
            let from = rng.random_range(-PI..PI);
            let span = rng.random_range(60f64..150.0).to_radians();
            let to = if rng.random_bool(0.5) {
                from + span
            } else {
                from - span
            };
            (
                format!("arc about {c:?}, r {r:.4}, {from:.3} → {to:.3} rad"),
                Seam::arc(c, r, &normal, from, to).unwrap(),
            )
        };
        let pts = points_of(&seam, n, torch);
        if pts.iter().all(|p| in_region(&p.tip)) {
            return (format!("{what}, torch {:?}", torch.into_inner()), pts);
        }
    }
}

struct Case {
    what: String,
    points: Vec<WeldPoint>,
    sol: Solution,
}

/// The random seams (seed 7), solved without a cone; shared by the tests that use them.
fn random_cases() -> &'static [Case] {
    static CASES: OnceLock<Vec<Case>> = OnceLock::new();
    CASES.get_or_init(|| {
        let arm = Arm::nominal();
        let mut rng = StdRng::seed_from_u64(7);
        (0..6)
            .map(|_| {
                let (what, points) = random_seam(&mut rng);
                let sol = solve(&arm, &points, &settings(0.0));
                Case { what, points, sol }
            })
            .collect()
    })
}

/// The worst errors of a set of fitted nodes.
#[derive(Debug, Default)]
struct Worst {
    tip_m: f64,
    torch_rad: f64,
    residual_m: f64,
}

/// Checks one fitted node by FK of its final, unquantised angles: the tip on the seam
/// point, the wire along the node's own wire (its tilt applied) and within `cone_rad`
/// of the torch, the residual solved, every joint inside its limits.
fn check_node(arm: &Arm, what: &str, i: usize, n: &FitNode, cone_rad: f64, worst: &mut Worst) {
    let (tip, wire) = wire_of(arm, &n.eval.q, STICK_OUT);
    let tip_err = (tip - n.point.tip).norm();
    let torch_err = angle_between(&wire, &n.point.torch);
    let own_err = angle_between(&wire, &n.point.wire(n.x[1], n.x[2]));
    let residual = n.eval.residual_m.abs();
    assert!(
        tip_err <= TIP_TOL,
        "{what}, point {i}: wire tip {tip_err:e} m from the seam point ({n:?})"
    );
    assert!(
        torch_err <= cone_rad + TORCH_TOL,
        "{what}, point {i}: wire {torch_err:e} rad from the torch, cone {cone_rad} ({n:?})"
    );
    assert!(
        own_err <= TORCH_TOL,
        "{what}, point {i}: FK wire {own_err:e} rad from the node's tilted wire ({n:?})"
    );
    assert!(
        residual <= SOLVED_TOL_M,
        "{what}, point {i}: |l* − l_ČL1| = {residual:e} m ({n:?})"
    );
    assert!(
        n.eval.violation.is_none() && inside_limits(arm, &n.eval.q),
        "{what}, point {i}: joints {:?} outside the limits {:?}",
        n.eval.q,
        arm.all_limits()
    );
    worst.tip_m = worst.tip_m.max(tip_err);
    worst.torch_rad = worst.torch_rad.max(torch_err);
    worst.residual_m = worst.residual_m.max(residual);
}

#[test]
fn random_seams_are_welded_exactly_by_forward_kinematics() {
    let arm = Arm::nominal();
    let mut worst = Worst::default();
    let (mut reached, mut total) = (0, 0);
    for case in random_cases() {
        let sol = &case.sol;
        assert_eq!(sol.fitted.len(), case.points.len(), "{}", case.what);
        for (i, (n, p)) in sol.fitted.iter().zip(&case.points).enumerate() {
            total += 1;
            let Some(n) = n else { continue };
            reached += 1;
            assert_eq!(
                n.point, *p,
                "{}, point {i}: the node is of its point",
                case.what
            );
            // No cone: the wire is not tilted.
            assert_eq!((n.x[1], n.x[2]), (0.0, 0.0), "{}, point {i}", case.what);
            check_node(&arm, &case.what, i, n, 0.0, &mut worst);
        }
        // The passes cover exactly the reachable points, in order.
        let covered: Vec<usize> = sol.passes.iter().flat_map(|r| r.clone()).collect();
        let fitted: Vec<usize> = (0..sol.fitted.len())
            .filter(|&i| sol.fitted[i].is_some())
            .collect();
        assert_eq!(covered, fitted, "{}: passes {:?}", case.what, sol.passes);
    }
    eprintln!("random seams: {reached} of {total} points reachable; worst {worst:?}");
    assert!(
        reached * 3 >= total * 2,
        "only {reached} of {total} random points were reachable"
    );
}

/// The θ bracket of stage 1 that holds the fitted θ of `branch`, if any: from the
/// paper's sweep, or from the fine sweep near the planar case.
fn stage1_bracket(
    arm: &Arm,
    grip: &Vector3<f64>,
    wire: &UnitVector3<f64>,
    branch: SweepBranch,
    theta: f64,
    step: f64,
) -> Option<(f64, f64)> {
    let fine = sweep_near_planar(arm, grip, wire, step)
        .into_iter()
        .map(|(_, _, r)| r);
    sweep(arm, grip, wire, step)
        .into_iter()
        .chain(fine)
        .filter(|r| r.branch == branch)
        .map(|r| r.bracket)
        .find(|&(lo, hi)| {
            let mid = 0.5 * (lo + hi);
            angle_diff(theta, mid) <= 0.5 * (hi - lo) + 1e-12
        })
}

#[test]
fn fitted_gripper_angles_agree_with_an_independent_bisection() {
    let arm = Arm::nominal();
    let s = settings(0.0);
    let (mut checked, mut worst_theta, mut worst_res): (usize, f64, f64) = (0, 0.0, 0.0);
    let mut from_stage1 = 0;
    for case in random_cases() {
        for (i, n) in case.sol.fitted.iter().enumerate() {
            let Some(n) = n else { continue };
            let Some(branch) = n.branch else { continue };
            let wire = n.point.torch;
            let grip = n.point.grip(&wire, STICK_OUT);
            let theta = n.x[0];
            let (lo, hi) = match stage1_bracket(&arm, &grip, &wire, branch, theta, s.sweep_step_rad)
            {
                Some(b) => {
                    from_stage1 += 1;
                    b
                }
                None => {
                    let h = 0.5f64.to_radians();
                    (theta - h, theta + h)
                }
            };
            let r = refine_root(&arm, &grip, &wire, branch, lo, hi, 1e-13).unwrap_or_else(|| {
                panic!(
                    "{}, point {i}: no sign change in [{lo}, {hi}] around θ = {theta}",
                    case.what
                )
            });
            let d = angle_diff(r.theta, theta);
            assert!(
                d <= 1e-7,
                "{}, point {i}: fitted θ {theta} vs bisection {} ({d:e} rad)",
                case.what,
                r.theta
            );
            assert!(
                r.residual_m <= SOLVED_TOL_M,
                "{}, point {i}: {r:?}",
                case.what
            );
            assert!(n.eval.residual_m.abs() <= SOLVED_TOL_M);
            checked += 1;
            worst_theta = worst_theta.max(d);
            worst_res = worst_res.max(r.residual_m.max(n.eval.residual_m.abs()));
        }
    }
    eprintln!(
        "bisection: {checked} roots ({from_stage1} in a stage-1 bracket), worst Δθ \
         {worst_theta:e} rad, worst residual {worst_res:e} m"
    );
    assert!(
        checked >= 20,
        "only {checked} non-planar fitted nodes to check"
    );
    assert!(
        from_stage1 * 10 >= checked * 9,
        "only {from_stage1} of {checked} fitted roots lie in a stage-1 bracket"
    );
}

#[test]
fn with_a_cone_the_wire_stays_inside_it_and_the_pose_is_exact() {
    let arm = Arm::nominal();
    let cone = 5f64.to_radians();
    let mut rng = StdRng::seed_from_u64(11);
    let mut worst = Worst::default();
    let (mut reached, mut total, mut tilted) = (0, 0, 0);
    let (mut worst_tilt, mut least_tilt): (f64, f64) = (0.0, f64::INFINITY);
    for _ in 0..4 {
        let (what, points) = random_seam(&mut rng);
        let sol = solve(&arm, &points, &settings(cone));
        for (i, n) in sol.fitted.iter().enumerate() {
            total += 1;
            let Some(n) = n else { continue };
            reached += 1;
            check_node(&arm, &what, i, n, cone, &mut worst);
            let tilt = n.x[1].hypot(n.x[2]).atan();
            worst_tilt = worst_tilt.max(tilt);
            least_tilt = least_tilt.min(tilt);
            if tilt > 1e-6 {
                tilted += 1;
            }
        }
    }
    eprintln!(
        "cone 5°: {reached} of {total} reachable, {tilted} tilted ({:.3}° to {:.3}°); worst \
         {worst:?}",
        least_tilt.to_degrees(),
        worst_tilt.to_degrees()
    );
    assert!(
        reached * 3 >= total * 2,
        "only {reached} of {total} reachable"
    );
}

#[test]
fn a_torch_straight_down_is_the_planar_case_and_is_solved() {
    let arm = Arm::nominal();
    let seam = Seam::polyline(vec![
        Vector3::new(0.40, -0.05, 0.02),
        Vector3::new(0.40, 0.05, 0.02),
    ])
    .unwrap();
    let points = points_of(&seam, 7, -Vector3::z_axis());
    // The premise: every point has exact planar poses.
    for p in &points {
        assert!(
            !planar_poses(&arm, p, STICK_OUT).is_empty(),
            "no planar pose at {:?}",
            p.tip
        );
    }
    let sol = solve(&arm, &points, &settings(0.0));
    let mut worst = Worst::default();
    for (i, n) in sol.fitted.iter().enumerate() {
        let n = n.unwrap_or_else(|| panic!("torch down: point {i} left unreachable"));
        check_node(&arm, "torch down", i, &n, 0.0, &mut worst);
        assert_eq!(
            n.branch, None,
            "torch down, point {i}: not the planar pose ({n:?})"
        );
    }
    eprintln!("torch straight down: worst {worst:?}");
}

#[test]
fn a_torch_in_the_radial_plane_of_one_point_is_solved_there_and_near_it() {
    let arm = Arm::nominal();
    let torch = dir(0.5, 0.0, -1.0);
    // A line across y = 0 at x = 0.40, densest near the crossing.
    let ys = [
        -0.05, -0.02, -0.005, -0.001, -0.0002, 0.0, 0.0002, 0.001, 0.005, 0.02, 0.05,
    ];
    let points: Vec<WeldPoint> = ys
        .iter()
        .map(|&y| WeldPoint {
            s_m: y + 0.05,
            tip: Vector3::new(0.40, y, 0.02),
            torch,
        })
        .collect();
    let mid = 5;
    assert!(!planar_poses(&arm, &points[mid], STICK_OUT).is_empty());
    for (i, p) in points.iter().enumerate() {
        if i != mid {
            // Near-planar, not planar: the torch leaves the radial plane of the grip
            // point by less than NEAR_PLANAR (the fine sweep's range).
            let g = p.grip(&torch, STICK_OUT);
            let off = torch.dot(&Vector3::new(-g.y, g.x, 0.0).normalize()).abs();
            assert!(off > 0.0 && off < NEAR_PLANAR, "point {i}: {off}");
            assert!(planar_poses(&arm, p, STICK_OUT).is_empty(), "point {i}");
        }
    }
    let sol = solve(&arm, &points, &settings(0.0));
    let mut worst = Worst::default();
    let mut planar = Vec::new();
    for (i, n) in sol.fitted.iter().enumerate() {
        let n =
            n.unwrap_or_else(|| panic!("radial torch: point {i} (y = {}) left unreachable", ys[i]));
        check_node(&arm, "radial torch", i, &n, 0.0, &mut worst);
        if n.branch.is_none() {
            planar.push(i);
        }
    }
    // Only the crossing point can take the exact planar pose.
    assert!(planar.iter().all(|&i| i == mid), "planar nodes {planar:?}");
    assert!(sol.flips.is_empty(), "flips at {:?}", sol.flips);
    eprintln!("radial torch: planar nodes {planar:?}; worst {worst:?}");
}

/// A job file with a polyline seam and a fixed torch (0.3, 0.4, −1).
fn polyline_job(points: &[[f64; 3]], cone_deg: f64) -> WeldJob {
    let text = format!(
        "name = \"partial\"\n[seam]\nkind = \"polyline\"\npoints = {points:?}\n\
         [wire]\nstick_out_m = {STICK_OUT}\n[torch]\ndirection = [0.3, 0.4, -1.0]\n\
         cone_deg = {cone_deg}\n"
    );
    WeldJob::from_toml_str(&text, "partial.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The point of `job` at arc length `s`, as the planner makes it.
fn job_point(job: &WeldJob, s: f64) -> WeldPoint {
    WeldPoint {
        s_m: s,
        tip: job.seam.point(s),
        torch: job.torch_at(s),
    }
}

/// Whether stage 1 finds a root inside the joint limits at arc length `s`.
fn has_valid_root(arm: &Arm, job: &WeldJob, s: f64) -> bool {
    let set = SolveSettings {
        stick_out_m: job.stick_out_m,
        cone_rad: job.cone_rad,
        sweep_step_rad: job.sweep_step_rad,
    };
    stage1(arm, &job_point(job, s), &set)
        .candidates
        .iter()
        .any(|c| !c.seed && c.eval.violation.is_none())
}

/// The planner's first arc lengths, written out: evenly spaced at most `spacing` apart,
/// with every polyline corner.
fn first_points(job: &WeldJob, spacing: f64) -> Vec<f64> {
    let len = job.seam.length();
    let n = (len / spacing).ceil() as usize;
    let mut s: Vec<f64> = (0..=n).map(|k| len * k as f64 / n as f64).collect();
    s.extend_from_slice(job.seam.corners());
    s.sort_by(f64::total_cmp);
    s.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    s
}

/// Out of reach: the end of a line, the corner of a polyline (a gap in the middle),
/// both ends of a V.
#[test]
fn a_seam_partly_out_of_reach_is_refused_at_its_first_unreachable_point() {
    let arm = Arm::nominal();
    let seams: [&[[f64; 3]]; 3] = [
        &[[0.40, -0.05, 0.02], [0.50, 0.05, 0.02]],
        &[[0.40, -0.05, 0.02], [0.49, 0.0, 0.02], [0.40, 0.05, 0.02]],
        &[[0.50, -0.05, 0.02], [0.40, 0.0, 0.02], [0.50, 0.05, 0.02]],
    ];
    for (case, seam) in seams.iter().enumerate() {
        let job = polyline_job(seam, 0.0);
        let opts = WeldOptions::default();
        // The independent scan over the planner's first points.
        let grid = first_points(&job, opts.initial_spacing_m);
        let reach: Vec<bool> = grid
            .iter()
            .map(|&s| has_valid_root(&arm, &job, s))
            .collect();
        let bad: Vec<f64> = grid
            .iter()
            .zip(&reach)
            .filter(|(_, r)| !**r)
            .map(|(s, _)| *s)
            .collect();
        let runs = reach
            .iter()
            .enumerate()
            .filter(|&(i, r)| *r && (i == 0 || !reach[i - 1]))
            .count();
        assert!(
            !bad.is_empty() && bad.len() < grid.len(),
            "seam {case} must be partly reachable: {} of {} unreachable",
            bad.len(),
            grid.len()
        );
        let err = plan(&arm, &job, &opts, "partial.toml").unwrap_err();
        let msg = err.to_string();
        let WeldError::Unreachable {
            first,
            count,
            total,
        } = &err
        else {
            panic!("seam {case}: expected Unreachable, got {err:?}");
        };
        assert!(
            (first.s_m - bad[0]).abs() < 1e-9,
            "seam {case}: first unreachable at s = {} m, the scan's at {} m ({msg})",
            first.s_m,
            bad[0]
        );
        let p = job_point(&job, bad[0]);
        assert_eq!(first.tip, <[f64; 3]>::from(p.tip), "seam {case}");
        // Its residual is the sweep's closest approach, and is named in the message.
        let grip = p.grip(&p.torch, job.stick_out_m);
        let (_, _, closest) = closest_sample(&arm, &grip, &p.torch, job.sweep_step_rad).unwrap();
        assert!(
            closest > 1e-4 && (first.residual_m - closest).abs() <= 1e-15,
            "seam {case}: residual {} vs the sweep's closest {closest}",
            first.residual_m
        );
        assert!(
            msg.contains(&format!("{:.2} mm", first.residual_m * 1e3)),
            "seam {case}: the message names the residual: {msg}"
        );
        // Truly out of reach: a sweep ten times finer never comes near l_ČL1 either.
        let l1 = arm.geometry.l_cl1;
        let finest = l_star_curve(&arm, &grip, &p.torch, 3600)
            .iter()
            .map(|(_, _, l)| (l - l1).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(finest > 0.5 * closest, "seam {case}: {finest} vs {closest}");
        assert_eq!(*count, bad.len(), "seam {case}: {msg}");
        assert!(*total >= grid.len(), "seam {case}: {msg}");
        eprintln!("seam {case} partly out of reach: {msg}");

        let skip = WeldOptions {
            skip_unreachable: true,
            ..opts
        };
        let plan = plan(&arm, &job, &skip, "partial.toml").unwrap();
        let faults = plan.program.validate(&arm);
        assert!(faults.is_empty(), "seam {case}: {faults:?}");
        let skipped: Vec<f64> = plan.skipped.iter().map(|u| u.s_m).collect();
        assert_eq!(
            skipped.len(),
            bad.len(),
            "seam {case}: skipped {skipped:?}, scan {bad:?}"
        );
        for (a, b) in skipped.iter().zip(&bad) {
            assert!(
                (a - b).abs() < 1e-9,
                "seam {case}: skipped {skipped:?}, scan {bad:?}"
            );
        }
        assert_eq!(plan.skipped[0], **first, "seam {case}");
        for r in &plan.points {
            assert!(
                skipped.iter().all(|s| (s - r.s_m).abs() > 1e-9),
                "seam {case}: point at s = {} both welded and skipped",
                r.s_m
            );
            assert!(r.fitted.tip_error_m <= TIP_TOL, "seam {case}: {r:?}");
        }
        assert_eq!(plan.points.len() + plan.skipped.len(), *total);
        // Each gap is a retreat and a new approach.
        assert_eq!(plan.passes.len(), runs, "seam {case}: {:?}", plan.passes);
        let labels: Vec<&str> = plan
            .program
            .keyframes
            .iter()
            .map(|k| k.label.as_str())
            .filter(|l| !l.starts_with("seam ") && !l.contains(", step "))
            .collect();
        let mut expected = vec!["home".to_string()];
        for n in 1..=runs {
            expected.push(format!("approach pass {n}"));
            expected.push(format!("retreat pass {n}"));
        }
        expected.push("home".to_string());
        assert_eq!(labels, expected, "seam {case}");
    }
}

/// Stage 1's non-planar roots at `point` for a θ step.
fn stage1_roots(arm: &Arm, point: &WeldPoint, step: f64) -> Vec<(SweepBranch, f64)> {
    let s = SolveSettings {
        sweep_step_rad: step,
        ..settings(0.0)
    };
    stage1(arm, point, &s)
        .candidates
        .iter()
        .filter_map(|c| c.branch.map(|b| (b, c.x[0])))
        .collect()
}

#[test]
fn stage_1_error_follows_the_square_of_its_step() {
    // The full stage 1 (`solve::stage1`) at points of weld-line.toml, steps 4°, 2°, 1°,
    // 0.5°, against the bisected root (the unit test in weld_sweep.rs covers `sweep` on
    // FK-made points).
    let arm = Arm::nominal();
    let job = WeldJob::from_toml_str(LINE_TOML, "weld-line.toml").unwrap();
    let steps_deg = [4.0, 2.0, 1.0, 0.5];
    let mut slopes = Vec::new();
    let mut ratios = Vec::new();
    let (mut worst_rel, mut worst_at): (f64, f64) = (0.0, 0.0);
    let mut predicted_checks = 0;
    for k in 0..9 {
        let s = job.seam.length() * f64::from(k) / 8.0;
        let point = WeldPoint {
            s_m: s,
            tip: job.seam.point(s),
            torch: job.torch_at(s),
        };
        let wire = point.torch;
        let grip = point.grip(&wire, job.stick_out_m);
        // The premise: not near the planar case, so stage 1 is the paper's sweep alone.
        assert!(sweep_near_planar(&arm, &grip, &wire, 0.5f64.to_radians()).is_empty());
        let fine = 0.5f64.to_radians();
        let roots = sweep(&arm, &grip, &wire, fine);
        assert!(!roots.is_empty(), "point {k}: no root");
        for root in roots {
            let (lo, hi) = root.bracket;
            let exact = refine_root(&arm, &grip, &wire, root.branch, lo, hi, 1e-13).unwrap();
            let f = |t: f64| {
                evaluate(&arm, &point, job.stick_out_m, root.branch, &[t, 0.0, 0.0])
                    .unwrap()
                    .residual_m
            };
            // The interpolation's leading error: θ_h − θ* = −f''/(2f') · t(1 − t) · h²,
            // with t the root's place between its two samples.
            let d = 1e-4;
            let t0 = exact.theta;
            let f1 = (f(t0 + d) - f(t0 - d)) / (2.0 * d);
            let f2 = (f(t0 + d) - 2.0 * f(t0) + f(t0 - d)) / (d * d);
            let mut errs = Vec::new();
            for &deg in &steps_deg {
                let step = f64::to_radians(deg);
                let found = stage1_roots(&arm, &point, step)
                    .into_iter()
                    .filter(|(b, _)| *b == root.branch)
                    .map(|(_, t)| t)
                    .min_by(|a, b| angle_diff(*a, t0).total_cmp(&angle_diff(*b, t0)));
                let Some(theta) = found.filter(|t| angle_diff(*t, t0) < step) else {
                    errs.clear();
                    break;
                };
                let signed = (theta - t0 + PI).rem_euclid(TAU) - PI;
                let n = (TAU / step).round();
                let h = TAU / n;
                let u = (t0 + PI) / h;
                let frac = u - u.floor();
                let predicted = -f2 / (2.0 * f1) * frac * (1.0 - frac) * h * h;
                if frac * (1.0 - frac) > 0.05 {
                    let rel = (signed - predicted).abs() / predicted.abs();
                    if rel > worst_rel {
                        (worst_rel, worst_at) = (rel, deg);
                    }
                    predicted_checks += 1;
                    // The next term is O(h³): the agreement tightens with the step.
                    assert!(
                        rel < 0.02 + 0.08 * deg,
                        "point {k}, {:?}, step {deg}°: error {signed:e} rad, predicted \
                         {predicted:e} (t = {frac:.3})",
                        root.branch
                    );
                }
                errs.push(signed.abs());
            }
            if errs.len() == steps_deg.len() && errs.iter().all(|e| *e > 1e-14) {
                for w in errs.windows(2) {
                    ratios.push(w[0] / w[1]);
                }
                // Least-squares slope of log e against log h.
                let xs: Vec<f64> = steps_deg.iter().map(|d: &f64| d.ln()).collect();
                let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
                let (mx, my) = (xs.iter().sum::<f64>() / 4.0, ys.iter().sum::<f64>() / 4.0);
                let num: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
                let den: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
                slopes.push(num / den);
            }
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    assert!(
        slopes.len() >= 5,
        "only {} roots followed over every step",
        slopes.len()
    );
    let slope = median(&mut slopes);
    // Per halving the error ratio is 4·g(t)/g(t′) with g(t) = t(1 − t) and t′ = 2t mod 1
    // the root's new place between samples: its geometric mean is 4 (its median ~3).
    let ratio = (ratios.iter().map(|r| r.ln()).sum::<f64>() / ratios.len() as f64).exp();
    eprintln!(
        "stage 1: {} roots, median log-log slope {slope:.3}, geometric-mean error ratio \
         per halving {ratio:.3}; {predicted_checks} errors match the h² prediction (worst {:.1}% off, at {worst_at}°)",
        slopes.len(),
        100.0 * worst_rel
    );
    assert!((slope - 2.0).abs() <= 0.5, "median slope {slope}");
    assert!((2.5..=6.0).contains(&ratio), "mean ratio {ratio}");
    assert!(predicted_checks >= 10);
}

/// The end-to-end checks of a planned example job.
fn check_plan(arm: &Arm, job: &WeldJob, plan: &WeldPlan, name: &str) {
    let p = &plan.program;
    let faults = p.validate(arm);
    assert!(faults.is_empty(), "{name}: {faults:?}");
    for w in p.keyframes.windows(2) {
        assert!(w[1].time_s > w[0].time_s, "{name}: times {w:?}");
    }
    let sv = arm.servos();
    for k in &p.keyframes {
        for (t, s) in k.ticks.iter().zip(&sv) {
            assert!((s.min..=s.max).contains(t), "{name}: {k:?}");
        }
    }
    // The file round trip.
    let csv = p.to_csv();
    let back = Program::parse(&csv, name, arm).unwrap();
    assert_eq!(back.to_csv(), csv, "{name}: the CSV does not read back");
    // Labels `seam N` in order, one per state of the path, with its ticks; every move
    // between two of them a one-tick step.
    let seam: Vec<_> = p
        .keyframes
        .iter()
        .filter_map(|k| {
            k.label
                .strip_prefix("seam ")
                .map(|n| (n.parse::<usize>().unwrap(), k.ticks))
        })
        .collect();
    assert_eq!(seam.len(), plan.path.states.len(), "{name}");
    for (i, ((n, ticks), s)) in seam.iter().zip(&plan.path.states).enumerate() {
        assert_eq!(*n, i, "{name}: labels out of order");
        assert_eq!(*ticks, s.ticks, "{name}: seam {i}");
    }
    for w in seam.windows(2) {
        assert!(program::is_step(&w[0].1, &w[1].1), "{name}: {w:?}");
    }
    for (i, r) in plan.points.iter().enumerate() {
        assert_eq!(r.index, i, "{name}");
    }
    assert!(plan.skipped.is_empty(), "{name}: {:?}", plan.skipped);
    assert!(
        (plan.points[plan.points.len() - 1].s_m - job.seam.length()).abs() < 1e-12
            && plan.points[0].s_m == 0.0,
        "{name}: the whole seam is welded"
    );
    for w in plan.points.windows(2) {
        assert!(w[1].s_m > w[0].s_m, "{name}: arc lengths increase");
    }
    assert!(
        plan.max_interpolation_error_m <= job.tolerance_m,
        "{name}: interpolation error {} m > tolerance {} m",
        plan.max_interpolation_error_m,
        job.tolerance_m
    );
    let mut worst_q: f64 = 0.0;
    for r in &plan.points {
        let e = &r.fitted;
        assert!(e.tip_error_m <= TIP_TOL, "{name}: {r:?}");
        assert!(e.torch_error_rad <= TORCH_TOL, "{name}: {r:?}");
        assert!(e.residual_m <= SOLVED_TOL_M, "{name}: {r:?}");
        assert!(
            e.tip_error_quantised_m > e.tip_error_m && e.tip_error_quantised_m <= 4e-3,
            "{name}: quantised tip error {} m ({r:?})",
            e.tip_error_quantised_m
        );
        assert!(
            e.torch_error_quantised_rad > e.torch_error_rad,
            "{name}: {r:?}"
        );
        // The quantised error recomputed from the point's ticks.
        let t = &r.ticks;
        let q = arm.angles_from_ticks(&[t[0], t[1], t[2], t[3], t[4]]);
        let (tip, wire) = wire_of(arm, &q, job.stick_out_m);
        let target = Vector3::from(r.tip);
        assert!(
            ((tip - target).norm() - e.tip_error_quantised_m).abs() < 1e-12,
            "{name}: {r:?}"
        );
        let torch = job.torch_at(r.s_m);
        assert!((angle_between(&wire, &torch) - e.torch_error_quantised_rad).abs() < 1e-9);
        worst_q = worst_q.max(e.tip_error_quantised_m);
    }
    assert!(
        plan.fitted.residual_m.max <= SOLVED_TOL_M,
        "{name}: {:?}",
        plan.fitted
    );
    assert!(
        plan.fitted.tip_error_m.max <= TIP_TOL,
        "{name}: {:?}",
        plan.fitted
    );
    eprintln!(
        "{name}: {} points, {} rounds, {} keyframes, {:.1} s; interpolation {:.3} mm, \
         fitted tip ≤ {:e} m, residual ≤ {:e} m; quantised tip ≤ {:.2} mm, program tip ≤ {:.2} mm",
        plan.points.len(),
        plan.rounds,
        p.keyframes.len(),
        plan.duration_s,
        plan.max_interpolation_error_m * 1e3,
        plan.fitted.tip_error_m.max,
        plan.fitted.residual_m.max,
        worst_q * 1e3,
        plan.verdict.worst_between_m * 1e3
    );
}

#[test]
fn the_example_jobs_plan_into_valid_programs() {
    let arm = Arm::nominal();
    for (text, name) in [(LINE_TOML, "weld-line.toml"), (ARC_TOML, "weld-arc.toml")] {
        let job = WeldJob::from_toml_str(text, name).unwrap();
        let plan = plan(&arm, &job, &WeldOptions::default(), name)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        check_plan(&arm, &job, &plan, name);
    }
}

#[test]
fn job_file_mutations_never_panic() {
    let mut rng = StdRng::seed_from_u64(2024);
    let base = LINE_TOML.as_bytes();
    // Bytes worth trying: TOML's punctuation, digits, signs, letters of the keys.
    let alphabet = b"[]{}=\"'#.,-+_0123456789eEinfa \n\t\\xyz\xc3\xa9\xff";
    let (mut ok, mut failed) = (0, 0);
    for case in 0..2000 {
        let mut text = base.to_vec();
        for _ in 0..rng.random_range(1..=4) {
            let at = rng.random_range(0..text.len());
            let byte = if rng.random_bool(0.7) {
                alphabet[rng.random_range(0..alphabet.len())]
            } else {
                rng.random()
            };
            match rng.random_range(0..4) {
                0 => text[at] = byte,
                1 => text.insert(at, byte),
                2 => {
                    text.remove(at);
                }
                _ => {
                    // Duplicate a short run (a repeated key, table or value).
                    let end = (at + rng.random_range(1..16)).min(text.len());
                    let run = text[at..end].to_vec();
                    text.splice(at..at, run);
                }
            }
        }
        let text = String::from_utf8_lossy(&text).into_owned();
        let result = std::panic::catch_unwind(|| WeldJob::from_toml_str(&text, "m.toml"));
        match result {
            Err(_) => panic!("case {case}: the reader panicked on\n{text}"),
            Ok(Ok(job)) => {
                ok += 1;
                // What is accepted is sound.
                assert!(
                    job.seam.length().is_finite() && job.seam.length() > 0.0,
                    "{text}"
                );
                assert!((0.0..=0.2).contains(&job.stick_out_m), "{text}");
                assert!(job.torch_at(0.0).into_inner().iter().all(|c| c.is_finite()));
                assert!(job.tolerance_m > 0.0 && job.sweep_step_rad > 0.0, "{text}");
            }
            Ok(Err(e)) => {
                failed += 1;
                assert!(e.to_string().starts_with("m.toml"), "{e}");
            }
        }
    }
    eprintln!("mutations: {ok} accepted, {failed} refused, none panicked");
}

#[test]
fn the_l_star_curve_crosses_l_cl1_at_the_roots() {
    // Fig. 11 of the paper: on each branch, the sampled curve changes side of l_ČL1
    // exactly between the samples bracketing a root of the sweep at the same step.
    let arm = Arm::nominal();
    let wire = dir(0.3, 0.4, -1.0);
    let tip = Vector3::new(0.40, 0.0, 0.02);
    let grip = tip - wire.into_inner() * STICK_OUT;
    let steps = 360;
    let curve = l_star_curve(&arm, &grip, &wire, steps);
    let roots = sweep(&arm, &grip, &wire, TAU / steps as f64);
    let l1 = arm.geometry.l_cl1;
    let mut crossings = 0;
    for b in BRANCHES {
        let c: Vec<(f64, f64)> = curve
            .iter()
            .filter(|(_, br, _)| *br == b)
            .map(|(t, _, l)| (*t, *l))
            .collect();
        for w in c.windows(2) {
            let dt = w[1].0 - w[0].0;
            if (dt - TAU / steps as f64).abs() > 1e-9 {
                continue; // the branch is missing in between
            }
            if (w[0].1 < l1) != (w[1].1 < l1) {
                crossings += 1;
                assert!(
                    roots.iter().any(|r| r.branch == b
                        && angle_diff(r.bracket.0, w[0].0) < 1e-9
                        && angle_diff(r.bracket.1, w[1].0) < 1e-9),
                    "{b:?}: a crossing in [{}, {}] without a root",
                    w[0].0,
                    w[1].0
                );
            }
        }
    }
    assert!(crossings > 0);
}

/// The exact pose (root of eq. 16, inside every joint limit) with the wire tilted at
/// most `cone` from the torch of `p` that keeps farthest from the limits, searched over
/// a polar grid of tilts and refined by bisection: (tilt (u, v), θ, angles, margin).
fn valid_pose_in_cone(
    arm: &Arm,
    p: &WeldPoint,
    cone: f64,
) -> Option<([f64; 2], f64, JointAngles, f64)> {
    let t = cone.tan();
    let margin = |q: &JointAngles| {
        q.iter()
            .zip(arm.all_limits())
            .map(|(q, (lo, hi))| (q - lo).min(hi - q))
            .fold(f64::INFINITY, f64::min)
    };
    let mut best: Option<([f64; 2], f64, JointAngles, f64)> = None;
    for r in 1..=6 {
        for a in 0..36 {
            let (sa, ca) = (TAU * f64::from(a) / 36.0).sin_cos();
            let rr = t * f64::from(r) / 6.0;
            let (u, v) = (rr * ca, rr * sa);
            let wire = p.wire(u, v);
            let grip = p.grip(&wire, STICK_OUT);
            for root in sweep(arm, &grip, &wire, 1f64.to_radians()) {
                let (lo, hi) = root.bracket;
                let Some(x) = refine_root(arm, &grip, &wire, root.branch, lo, hi, 1e-12) else {
                    continue;
                };
                let g = arm::gripper_direction(&wire, x.theta);
                let found = arm
                    .weld_candidates(&grip, &wire, &g)
                    .into_iter()
                    .find(|c| {
                        c.yaw == root.branch.yaw && c.forearm_sign == root.branch.forearm_sign
                    })
                    .filter(|c| c.violation.is_none());
                if let Some(c) = found {
                    let m = margin(&c.q);
                    if best.is_none_or(|b| m > b.3) {
                        best = Some(([u, v], x.theta, c.q, m));
                    }
                }
            }
        }
    }
    best
}

#[test]
fn a_cone_reaches_points_whose_untilted_roots_break_a_joint_limit() {
    let arm = Arm::nominal();
    let cone = 5f64.to_radians();
    let p = WeldPoint {
        s_m: 0.0,
        tip: Vector3::new(0.376, 0.005, 0.003),
        torch: dir(0.11, 0.17, -0.98),
    };
    // The premise: with the wire exactly along the torch there are roots, all outside
    // the limits (the elbow, by 0.7°)…
    let s1 = stage1(&arm, &p, &settings(cone));
    assert!(s1.candidates.iter().any(|c| !c.seed));
    assert!(
        s1.candidates
            .iter()
            .filter(|c| !c.seed)
            .all(|c| c.eval.violation.is_some()),
        "{s1:?}"
    );
    // …so the tilt gets seeds inside the limits to start from.
    assert!(
        s1.candidates
            .iter()
            .any(|c| c.seed && c.eval.violation.is_none())
    );
    // …and inside the cone an exact pose within every limit exists, checked by FK.
    let ([u, v], _, q, margin) = valid_pose_in_cone(&arm, &p, cone).unwrap();
    let (tip, wire) = wire_of(&arm, &q, STICK_OUT);
    assert!((tip - p.tip).norm() < 1e-9, "{tip:?}");
    let tilt = angle_between(&wire, &p.torch);
    assert!(
        tilt <= cone + 1e-12 && inside_limits(&arm, &q),
        "tilt {tilt}, q {q:?}"
    );
    eprintln!(
        "witness: tilt (u, v) = ({u:.4}, {v:.4}), {:.2}° from the torch, {:.2}° inside \
         every limit, q = {q:?}",
        tilt.to_degrees(),
        margin.to_degrees()
    );
    // The contract: the planner reaches the point with the cone.
    let sol = solve(&arm, &[p], &settings(cone));
    let n = sol.fitted[0].unwrap_or_else(|| panic!("refused; stage 1: {:?}", sol.stage1[0]));
    let mut worst = Worst::default();
    check_node(&arm, "cone rescue", 0, &n, cone, &mut worst);
}

/// The lattice search against brute force on short seams: every tick vector of a box
/// around the seam is judged, and a breadth-first search over one-tick steps (the tip never
/// falling back too far), bisected over the errors, finds the least error at which the
/// start and the end are linked. The search finds that error, its path lies in the box, and FK of its
/// states gives the errors it reports.
#[test]
fn the_path_search_finds_the_best_tube_brute_force_finds() {
    use arm::ticks::TickFk;
    use planning::weld::lattice::{
        End, FALL_BACK_M, PROGRESS_GRID_M, Reference, Start, Stretch, search,
    };
    let arm = Arm::nominal();
    let fk = TickFk::new(&arm);
    for (cone_deg, to_y) in [(5.0f64, -0.038), (0.0, -0.040)] {
        let text = format!(
            "name = \"t\"\n[seam]\nkind = \"line\"\nfrom = [0.40, -0.05, 0.02]\nto = [0.40, {to_y}, 0.02]\n[wire]\nstick_out_m = 0.03\n[torch]\ndirection = [0.3, 0.4, -1.0]\ncone_deg = {cone_deg}\n"
        );
        let job = WeldJob::from_toml_str(&text, "t.toml").unwrap();
        let plan = plan(&arm, &job, &WeldOptions::default(), "t.toml").unwrap();
        let states = &plan.path.states;
        let stretch = Stretch {
            curve: &job.seam,
            s0: plan.points[0].s_m,
            s1: plan.points[plan.points.len() - 1].s_m,
            reference: Reference::Torch(&job),
            cone_rad: job.cone_rad,
            stick_out_m: job.stick_out_m,
            max_error_m: planning::weld::lattice::MAX_ERROR_M,
        };
        let seeds: Vec<[u8; 5]> = states
            .iter()
            .map(|s| std::array::from_fn(|j| s.ticks[j]))
            .collect();
        let found = search(&fk, &stretch, &Start::Near(vec![seeds[0]]), End::Near).unwrap();
        // The box: the path's span widened by 3 ticks (base to elbow) and 8 (the wrist).
        let widen = [3i16, 3, 3, 8, 8];
        let lo: [i16; 5] = std::array::from_fn(|j| {
            seeds.iter().map(|t| i16::from(t[j])).min().unwrap() - widen[j]
        });
        let hi: [i16; 5] = std::array::from_fn(|j| {
            seeds.iter().map(|t| i16::from(t[j])).max().unwrap() + widen[j]
        });
        let dims: [usize; 5] = std::array::from_fn(|j| (hi[j] - lo[j] + 1) as usize);
        let count: usize = dims.iter().product();
        let index = |t: &[i16; 5]| -> usize {
            (0..5)
                .rev()
                .fold(0, |acc, j| acc * dims[j] + (t[j] - lo[j]) as usize)
        };
        let p0 = job.seam.point(stretch.s0);
        let p1 = job.seam.point(stretch.s1);
        // Every vector of the box judged: (cost, arc length, start key, end key).
        let mut judged: Vec<Option<(f64, f64, f64, f64)>> = Vec::with_capacity(count);
        let mut vectors: Vec<[i16; 5]> = Vec::with_capacity(count);
        for code in 0..count {
            let mut c = code;
            let t: [i16; 5] = std::array::from_fn(|j| {
                let v = lo[j] + (c % dims[j]) as i16;
                c /= dims[j];
                v
            });
            vectors.push(t);
            let ticks: [u8; 5] = std::array::from_fn(|j| t[j] as u8);
            // FK of the angles, on its own, against the search's judgement.
            let (tip, wire) = arm.tip_and_wire(&arm.angles_from_ticks(&ticks), job.stick_out_m);
            let j = stretch.judge(&fk, &ticks);
            if let Some(j) = j {
                assert!((j.tip - tip).norm() < 1e-12);
                let torch = job.torch_at(j.s_m).into_inner();
                let angle = wire.cross(&torch).norm().atan2(wire.dot(&torch));
                assert!((angle - j.wire_rad).abs() < 1e-9);
            }
            judged.push(j.map(|j| {
                (
                    j.cost,
                    j.s_m,
                    j.cost.max((tip - p0).norm()),
                    j.cost.max((tip - p1).norm()),
                )
            }));
        }
        let grid = |s: f64| ((s - stretch.s0).max(0.0) / PROGRESS_GRID_M).floor() as i64;
        // Whether a path of error at most `tau` exists: a breadth-first search over
        // (vector, furthest grid step reached), every rule checked as stated.
        let linked = |tau: f64| -> bool {
            let mut seen = std::collections::HashSet::new();
            let mut queue = std::collections::VecDeque::new();
            for (code, j) in judged.iter().enumerate() {
                if let Some((c, s, start, _)) = j
                    && *c <= tau
                    && *start <= tau
                {
                    queue.push_back((code, grid(*s)));
                    seen.insert((code, grid(*s)));
                }
            }
            while let Some((code, reached)) = queue.pop_front() {
                if judged[code].is_some_and(|j| j.3 <= tau) {
                    return true;
                }
                let t = vectors[code];
                for d in 1..243usize {
                    let mut c = d;
                    let n: [i16; 5] = std::array::from_fn(|j| {
                        let v = t[j] + (c % 3) as i16 - 1;
                        c /= 3;
                        v
                    });
                    if !(0..5).all(|j| n[j] >= lo[j] && n[j] <= hi[j]) {
                        continue;
                    }
                    let m = index(&n);
                    let Some((cost, s, _, _)) = judged[m] else {
                        continue;
                    };
                    let furthest = stretch.s0 + reached as f64 * PROGRESS_GRID_M;
                    if cost > tau || s < furthest - FALL_BACK_M {
                        continue;
                    }
                    let next = (m, reached.max(grid(s)));
                    if seen.insert(next) {
                        queue.push_back(next);
                    }
                }
            }
            false
        };
        // The least error linked: bisection over the sorted candidate values.
        let mut values: Vec<f64> = judged
            .iter()
            .flatten()
            .flat_map(|j| [j.0, j.2, j.3])
            .collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        let (mut lo_i, mut hi_i) = (0usize, values.len() - 1);
        assert!(linked(values[hi_i]));
        while lo_i < hi_i {
            let mid = (lo_i + hi_i) / 2;
            if linked(values[mid]) {
                hi_i = mid;
            } else {
                lo_i = mid + 1;
            }
        }
        let best = values[lo_i];
        assert!(found.states.len() >= 3, "{:?}", found.states);
        eprintln!(
            "cone {cone_deg}: {} states, best tube {:.3} mm; brute force over {count} vectors",
            found.states.len(),
            best * 1e3
        );
        assert!(
            (found.error_m - best).abs() < 1e-12,
            "cone {cone_deg}: search {} m, brute force {best} m over {count} vectors",
            found.error_m
        );
        for (t, j) in found.states.iter().zip(&found.judged) {
            assert!((0..5).all(|k| i16::from(t[k]) >= lo[k] && i16::from(t[k]) <= hi[k]));
            let (tip, _) = arm.tip_and_wire(&arm.angles_from_ticks(t), job.stick_out_m);
            let d = job.seam.distance_between(&tip, stretch.s0, stretch.s1);
            assert!((d - j.distance_m).abs() < 1e-12 && j.cost <= found.error_m + 1e-15);
        }
        for w in found.states.windows(2) {
            assert!(w[0].iter().zip(&w[1]).all(|(a, b)| a.abs_diff(*b) <= 1));
        }
        // The plan's seam path is as good (it searched from more seeds).
        assert!(plan.path.best_tube_m <= found.error_m + 1e-12);
    }
}

#[test]
fn the_plan_and_fig11_as_json_hold_every_point_pass_branch_and_root() {
    let arm = Arm::nominal();
    let job = WeldJob::from_toml_str(LINE_TOML, "weld-line.toml").unwrap();
    let plan = plan(&arm, &job, &WeldOptions::default(), "weld-line.toml").unwrap();
    let j = plan.to_json();
    assert_eq!(j["keyframes"], plan.program.keyframes.len());
    assert_eq!(j["points"].as_array().unwrap().len(), plan.points.len());
    let passes: Vec<[usize; 2]> = plan.passes.iter().map(|r| [r.start, r.end]).collect();
    assert_eq!(j["passes"], serde_json::json!(passes));
    assert_eq!(j["densification_rounds"], plan.rounds);
    assert_eq!(j["path_error_m"]["max"], plan.path.error_m.max);
    assert_eq!(j["best_tube_m"], plan.path.best_tube_m);
    assert_eq!(
        j["path"]["states"].as_array().unwrap().len(),
        plan.path.states.len()
    );
    assert_eq!(
        j["travel_speed_m_s"]["mean_m_s"],
        plan.verdict.travel.mean_m_s
    );
    let i = plan.points.len() / 2;
    let f = planning::weld::figures::fig11(&arm, &job, &plan, i).unwrap();
    let j = f.to_json();
    assert_eq!(j["point"], i);
    let curves = j["curves"].as_array().unwrap();
    assert_eq!(curves.len(), planning::weld::BRANCHES.len());
    let samples: usize = curves
        .iter()
        .map(|c| c["theta_rad_l_star_m"].as_array().unwrap().len())
        .sum();
    assert_eq!(samples, f.curve.len());
    assert_eq!(j["roots"].as_array().unwrap().len(), f.roots.len());
    assert_eq!(j["stage1"]["theta_rad"], f.stage1.0);
    assert_eq!(
        j["theta_reference"],
        planning::weld::figures::THETA_REFERENCE
    );
    assert!(["front", "back"].contains(&curves[0]["branch"]["yaw"].as_str().unwrap()));
}

#[test]
fn a_plan_notes_what_it_does_otherwise_than_its_job_asks_in_order() {
    use planning::weld::notes::Note;
    use planning::weld::plan::{Shortened, Unreachable};
    let arm = Arm::nominal();
    let job = WeldJob::from_toml_str(LINE_TOML, "weld-line.toml").unwrap();
    let mut plan = plan(&arm, &job, &WeldOptions::default(), "weld-line.toml").unwrap();
    // The example keeps its speed and tolerance, with nothing shortened, flipped or left.
    assert!(plan.verdict.travel.within_margin);
    assert!(plan.notes(&job).is_empty(), "{:?}", plan.notes(&job));
    // A job asking more than the plan gives.
    let mut asked = job.clone();
    asked.tolerance_m = plan.path.best_tube_m / 2.0;
    plan.verdict.travel.within_margin = false;
    plan.verdict.meets_tolerance = false;
    plan.flips = vec![1];
    plan.shortened = vec![Shortened {
        pass: 2,
        what: "approach",
        length_m: 0.004,
    }];
    plan.skipped = vec![Unreachable {
        index: 7,
        s_m: 0.05,
        tip: [0.3, 0.0, 0.1],
        residual_m: 0.0,
        reason: "out of reach".to_string(),
    }];
    let notes = plan.notes(&asked);
    assert!(matches!(notes[0], Note::Slowed { .. }));
    assert!(
        matches!(notes[1], Note::OffSeam { best_tube_m, .. } if best_tube_m == plan.path.best_tube_m)
    );
    assert!(matches!(notes[2], Note::Shortened(s, a) if s.pass == 2 && a == job.approach_m));
    assert_eq!(notes[3], Note::Flip(1, plan.points[1].s_m));
    assert!(matches!(notes[4], Note::Skipped(u) if u.index == 7));
    assert_eq!(notes.len(), 5);
    assert_eq!(
        notes[4].to_string(),
        "skipped: point at s = 50.0 mm (0.3000, 0.0000, 0.1000): out of reach"
    );
    assert!(
        notes[0]
            .to_string()
            .starts_with("warning: travel speed: over 4 s windows the tip advances at ")
    );
    assert!(
        notes[2]
            .to_string()
            .starts_with("approach of pass 2 shortened to 4.0 mm: ")
    );
}

/// Every state the servos are commanded through from `a` to `b`: each servo linear in
/// the step k/n (n the largest change), rounded to the nearest tick, halves upwards —
/// in integers, computed here on its own.
fn replayed_states(a: &[u8; 6], b: &[u8; 6]) -> Vec<[u8; 6]> {
    let n = (0..6).map(|i| a[i].abs_diff(b[i])).max().unwrap() as i64;
    (0..=n)
        .map(|k| {
            std::array::from_fn(|i| {
                let (x, d) = (i64::from(a[i]), i64::from(b[i]) - i64::from(a[i]));
                let m = n.max(1);
                let v = if d >= 0 {
                    x + (2 * d * k + m) / (2 * m)
                } else {
                    x - (2 * -d * k + m - 1) / (2 * m)
                };
                v as u8
            })
        })
        .collect()
}

#[test]
fn the_verdict_is_that_of_every_commanded_state_replayed_against_the_sampled_seam() {
    let arm = Arm::nominal();
    for (text, name) in [(LINE_TOML, "weld-line.toml"), (ARC_TOML, "weld-arc.toml")] {
        let job = WeldJob::from_toml_str(text, name).unwrap();
        let plan = plan(&arm, &job, &WeldOptions::default(), name).unwrap();
        let v = plan.verdict;
        // The seam, sampled every 0.05 mm.
        let n = (job.seam.length() / 5e-5).ceil() as usize;
        let seam: Vec<Vector3<f64>> = (0..=n)
            .map(|i| job.seam.point(job.seam.length() * i as f64 / n as f64))
            .collect();
        let off = |ticks: &[u8; 6]| {
            let q: JointAngles = std::array::from_fn(|j| arm.joints[j].angle(f64::from(ticks[j])));
            let t = arm.tool_pose(&q);
            let tip = t.translation.vector + t.rotation * Vector3::x() * job.stick_out_m;
            seam.iter()
                .map(|s| (s - tip).norm())
                .fold(f64::INFINITY, f64::min)
        };
        let k = &plan.program.keyframes;
        let seam_keyframes: Vec<usize> = (0..k.len())
            .filter(|&i| k[i].label.starts_with("seam "))
            .collect();
        assert_eq!(seam_keyframes.len(), v.points, "{name}");
        let (mut worst, mut over, mut segments) = (0.0_f64, 0, 0);
        for w in seam_keyframes.windows(2).filter(|w| w[1] == w[0] + 1) {
            segments += 1;
            let here = replayed_states(&k[w[0]].ticks, &k[w[1]].ticks)
                .iter()
                .map(off)
                .fold(0.0, f64::max);
            worst = worst.max(here);
            over += usize::from(here > job.tolerance_m);
        }
        assert_eq!(v.segments, segments, "{name}");
        // Sampling the seam at 0.05 mm overstates a distance by at most 0.025 mm.
        assert!(
            (v.worst_between_m - worst).abs() < 3e-5,
            "{name}: {} against {worst}",
            v.worst_between_m
        );
        assert_eq!(v.segments_over_tolerance, over, "{name}");
        let worst_at = seam_keyframes
            .iter()
            .map(|&i| off(&k[i].ticks))
            .fold(0.0, f64::max);
        assert!((v.worst_at_points_m - worst_at).abs() < 3e-5, "{name}");
        assert_eq!(
            v.meets_tolerance,
            worst_at <= job.tolerance_m && worst <= job.tolerance_m,
            "{name}"
        );
        let j = plan.to_json();
        assert_eq!(j["tolerance_m"], serde_json::json!(job.tolerance_m));
        assert_eq!(j["meets_tolerance"], serde_json::json!(v.meets_tolerance));
        assert_eq!(
            j["points_over_tolerance"],
            serde_json::json!(v.points_over_tolerance)
        );
        let line = v.to_string();
        assert!(line.starts_with("verdict: "), "{line}");
        assert_eq!(line.contains("NOT within"), !v.meets_tolerance, "{line}");
    }
}

/// A seam that closes (a circle) and one that turns straight back (a U two millimetres
/// wide) are searched in open pieces and welded round, not jumped across: every move a
/// one-tick step, the wire tip never more than the fall-back behind the furthest point
/// reached along the seam (followed round by the verdict's own measure), within the best
/// tube, inside the cone and at the travel speed.
#[test]
fn closed_and_folded_seams_are_welded_round_in_open_pieces() {
    use planning::weld::lattice::{FALL_BACK_M, PROGRESS_GRID_M};
    use planning::weld::path::pieces;
    let arm = Arm::nominal();
    let seams = [
        (
            "circle",
            "kind = \"circle\"\ncenter = [0.40, 0.0, 0.05]\nradius = 0.02\nnormal = [0.0, 0.0, 1.0]",
            2,
        ),
        (
            "u",
            "kind = \"polyline\"\npoints = [[0.40, -0.02, 0.03], [0.40, 0.02, 0.03], [0.402, -0.02, 0.03]]",
            2,
        ),
        (
            "line",
            "kind = \"line\"\nfrom = [0.40, -0.02, 0.03]\nto = [0.40, 0.02, 0.03]",
            1,
        ),
    ];
    for (name, seam, n) in seams {
        let text = format!(
            "name = \"{name}\"\n[seam]\n{seam}\n[wire]\nstick_out_m = 0.03\n[torch]\ndirection = [0.3, 0.4, -1.0]\ncone_deg = 5\n[motion]\ntolerance_m = 0.0015\n"
        );
        let job = WeldJob::from_toml_str(&text, "t.toml").unwrap();
        assert_eq!(pieces(&job.seam, 0.0, job.seam.length()).len(), n, "{name}");
        let plan = plan(&arm, &job, &WeldOptions::default(), "t.toml").unwrap();
        assert_eq!(plan.path.passes.len(), 1, "{name}");
        assert_eq!(plan.path.passes[0].pieces, n, "{name}");
        let states = &plan.path.states;
        for w in states.windows(2) {
            assert!(program::is_step(&w[0].ticks, &w[1].ticks), "{name}: {w:?}");
        }
        let mut furthest = f64::NEG_INFINITY;
        for s in states {
            assert!(
                s.s_m >= furthest - FALL_BACK_M - PROGRESS_GRID_M - 1e-9,
                "{name}: {} m behind {furthest} m",
                s.s_m
            );
            furthest = furthest.max(s.s_m);
        }
        // Round the whole seam: from within the tube of its start to within it of its end.
        let v = &plan.verdict;
        let tube = plan.path.best_tube_m;
        assert!(
            states[0].s_m <= tube + 1e-9,
            "{name}: starts at {}",
            states[0].s_m
        );
        assert!(
            furthest >= job.seam.length() - tube - 1e-9,
            "{name}: reaches {furthest} of {}",
            job.seam.length()
        );
        assert!(v.worst_between_m <= tube + 1e-12, "{name}");
        assert!(v.meets_job, "{name}: {v}; {}", v.travel_words());
    }
}

/// Approaches of no length or shorter than a tick: the program still goes home →
/// `approach pass 1` (through the air at the job's fraction of the servos' speed) → every
/// seam state labelled `seam 0`, `seam 1`, … → `retreat pass 1` → home, the seam rows
/// exactly the path's states.
#[test]
fn an_approach_of_no_length_or_under_a_tick_keeps_every_row() {
    let arm = Arm::nominal();
    for approach in ["0.0", "0.0005", "0.001"] {
        let text = format!(
            "name = \"t\"\n[seam]\nkind = \"line\"\nfrom = [0.40, -0.01, 0.03]\nto = [0.40, 0.01, 0.03]\n[wire]\nstick_out_m = 0.03\n[torch]\ndirection = [0.3, 0.4, -1.0]\ncone_deg = 5\n[motion]\napproach_m = {approach}\n"
        );
        let job = WeldJob::from_toml_str(&text, "t.toml").unwrap();
        let plan = plan(&arm, &job, &WeldOptions::default(), "t.toml").unwrap();
        let k = &plan.program.keyframes;
        let labels: Vec<&str> = k.iter().map(|f| f.label.as_str()).collect();
        assert_eq!(labels[0], "home", "{approach}: {labels:?}");
        assert_eq!(labels[1], "approach pass 1", "{approach}: {labels:?}");
        assert_eq!(labels[labels.len() - 1], "home");
        assert!(labels.contains(&"retreat pass 1"), "{approach}: {labels:?}");
        let seam: Vec<&str> = labels
            .iter()
            .copied()
            .filter(|l| l.starts_with("seam "))
            .collect();
        let want: Vec<String> = (0..plan.path.states.len())
            .map(|i| format!("seam {i}"))
            .collect();
        assert_eq!(seam, want, "{approach}");
        // The move through the air is made at the job's fraction of the servos' speed.
        let (t, _) = planning::timing::joint_move_time(
            &arm,
            &k[0].ticks,
            &k[1].ticks,
            job.joint_speed_fraction,
        );
        assert!(
            k[1].time_s >= t - 1e-3,
            "{approach}: {} s for {t} s",
            k[1].time_s
        );
    }
}
