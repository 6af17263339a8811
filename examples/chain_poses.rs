//! Writes the SO-101 benchmark poses as CSV, or times the chain arm's closed-form IK and
//! its FK on them, for the ikpy comparison in benches/peers/ (compare_ikpy.sh).
//!
//! The arm is programs/arms/so101.toml (made from programs/arms/urdf/so101_new_calib.urdf,
//! tool link `gripper_frame_link`). The configurations are drawn uniformly inside its joint
//! limits (`StdRng`, seed 2026).
//!
//! `cargo run --release --example chain_poses -- dump [N]` prints `q1..q5` \[rad\], the
//! tool point `px,py,pz` \[m\], `base_R_tool` row by row, and the approach `ax,ay,az`
//! (the roll axis, pointing out of the wrist) from our FK.
//! `cargo run --release --example chain_poses -- time [N]` prints one JSON line with the
//! median time per IK call (`ChainArm::ik_into` into a reused buffer, tool point +
//! approach pitch + roll, all branches) and per FK call (`ChainArm::tool_pose`), and the success rate (a valid branch
//! whose FK reproduces the tool point within 1e-6 m and the approach within 1e-6 rad; the
//! rate on the tool point alone too).
//!
//! Both modes first check, on every pose, the approach pitch computed from q (`pitch_of`):
//! fed back to `ik` with q5, every branch reaches the tool point within 1e-9 m and one of
//! them gives q's approach within 1e-7 rad. A pose for which `ik` finds no branch, neither
//! with the pitch nor with the approach direction, is an IK miss: counted (it fails) and
//! listed. Any other outcome is an error: exit code 3.

use std::hint::black_box;
use std::time::Instant;

use arm::chain::{ApproachTarget, ChainAngles, ChainArm};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The arm, relative to the workspace root.
const ARM_FILE: &str = "programs/arms/so101.toml";
/// The seed of the configurations.
const SEED: u64 = 2026;
/// Timed passes over all poses.
const PASSES: usize = 15;
/// Success: a valid branch whose FK is this close to the target tool point \[m\] and
/// whose approach is this close to the target's \[rad\] (the other branches satisfy the
/// pitch in their own plane: the back branches face the other way).
const SUCCESS_M: f64 = 1e-6;
const SUCCESS_RAD: f64 = 1e-6;
/// The pitch round trip: every branch's FK this close to the tool point \[m\], and one
/// branch's approach this close to the configuration's \[rad\] (the IK's Newton step
/// stops at 1e-10 m and 1e-10 in the plane; near a straight elbow the angles, and with
/// them the approach across the plane, are ill-conditioned).
const ROUND_TRIP_M: f64 = 1e-9;
const ROUND_TRIP_RAD: f64 = 1e-7;
/// On a fold of the ideal model (the tool point on the cylinder of radius d round the pan
/// axis) the pan, and with it the approach across the plane, is ill-conditioned: such a
/// pose's approach is counted as reproduced only loosely, within this \[rad\]; beyond
/// it the pitch is wrong (an error).
const LOOSE_ROUND_TRIP_RAD: f64 = 1e-4;
/// A branch that is q itself: each angle this close (sin of the difference, so 2π apart
/// counts as equal) \[rad\]. Reported only: near a straight elbow the branches reach the
/// pose to 1e-9 m with angles ~1e-5 rad from q.
const SAME_Q_RAD: f64 = 1e-5;

/// One IK target: the tool point, the approach's pitch in the arm's plane and the roll.
struct Target {
    p: Vector3<f64>,
    alpha: f64,
    roll: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map(String::as_str).unwrap_or("dump");
    let n = match args.get(1).map(|s| s.parse::<usize>()) {
        None => 10_000,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("chain_poses: N must be a positive integer");
            std::process::exit(2);
        }
    };
    if mode != "dump" && mode != "time" {
        eprintln!("chain_poses: unknown mode {mode:?} (dump | time)");
        std::process::exit(2);
    }
    let path = format!("{}/{ARM_FILE}", env!("CARGO_MANIFEST_DIR"));
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("chain_poses: cannot read {path}: {e}");
            std::process::exit(1);
        }
    };
    let arm = match ChainArm::from_toml_str(&text, ARM_FILE) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("chain_poses: {e}");
            std::process::exit(1);
        }
    };
    let configs = configurations(&arm, n);
    let (targets, check) = match targets(&arm, &configs) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("chain_poses: ABORT: {e}");
            std::process::exit(3);
        }
    };
    eprintln!(
        "chain_poses: pitch round trip on {} poses: {} reproduced ({} with q itself \
         within {SAME_Q_RAD:e} rad), {} only within {LOOSE_ROUND_TRIP_RAD:e} rad {:?}, \
         {} IK miss(es){}",
        configs.len(),
        check.reproduced,
        check.q_itself,
        check.loose.len(),
        check.loose,
        check.misses.len(),
        check
            .misses
            .iter()
            .map(|(i, why)| format!("\n  pose {i}: {why}"))
            .collect::<String>()
    );
    if mode == "dump" {
        dump(&arm, &configs);
    } else {
        time(&arm, &configs, &targets, &check);
    }
}

/// `n` configurations drawn uniformly inside the joint limits of `arm` (seed 2026).
fn configurations(arm: &ChainArm, n: usize) -> Vec<ChainAngles> {
    let mut rng = StdRng::seed_from_u64(SEED);
    (0..n)
        .map(|_| {
            std::array::from_fn(|i| {
                let (lo, hi) = arm.limits()[i];
                rng.random_range(lo..hi)
            })
        })
        .collect()
}

/// The approach's angle above the horizontal in the arm's vertical plane, from the
/// direction the arm faces: the horizontal unit vector across the pitch axes.
fn pitch_of(arm: &ChainArm, q: &ChainAngles) -> f64 {
    let f = arm.frames(q);
    let (_, a) = arm.tool_point_and_approach(q);
    let w = f.axes[1];
    let w = (w - Vector3::z() * w.z).normalize();
    let facing = w.cross(&Vector3::z());
    a.z.atan2(a.dot(&facing))
}

/// What the pitch round trip found.
struct Check {
    /// Poses whose tool point and approach some branch reproduces.
    reproduced: usize,
    /// Poses whose approach came back only within `LOOSE_ROUND_TRIP_RAD`.
    loose: Vec<usize>,
    /// Of those, poses with a branch that is q itself (each angle within 1e-7 rad).
    q_itself: usize,
    /// Poses for which `ik` finds no branch at all, with the pitch and with the approach
    /// direction alike (so not because of the pitch): misses of our IK.
    misses: Vec<(usize, String)>,
}

/// The angle between two unit vectors \[rad\].
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The IK targets of `configs`, each checked by feeding its pitch and roll back to `ik`:
/// every branch reaches the tool point within 1e-9 m, and one of them reproduces the
/// configuration's tool point (1e-9 m) and approach (1e-7 rad). A pose with no branch is
/// an IK miss if the approach direction (which needs no pitch) finds none either; any
/// other outcome means the pitch is wrong, and is an error.
fn targets(arm: &ChainArm, configs: &[ChainAngles]) -> Result<(Vec<Target>, Check), String> {
    let mut check = Check {
        reproduced: 0,
        loose: Vec::new(),
        q_itself: 0,
        misses: Vec::new(),
    };
    let mut out = Vec::with_capacity(configs.len());
    for (i, q) in configs.iter().enumerate() {
        let (p, a) = arm.tool_point_and_approach(q);
        let t = Target {
            p,
            alpha: pitch_of(arm, q),
            roll: q[4],
        };
        let sols = arm.ik(&t.p, ApproachTarget::Pitch(t.alpha), t.roll);
        if sols.is_empty() {
            let direct = arm.ik(&t.p, ApproachTarget::Direction(a), t.roll);
            if !direct.is_empty() {
                return Err(format!(
                    "pose {i} {q:?}: pitch {} gives no branch, the approach direction {}",
                    t.alpha,
                    direct.len()
                ));
            }
            check.misses.push((i, sols.status().to_string()));
            out.push(t);
            continue;
        }
        let mut best_angle = f64::INFINITY;
        // Every refined branch (the ones inside their limits, or outside by less than
        // 1e-3 rad); the others are the ideal model's, far outside a limit.
        for s in sols.iter().filter(|s| s.residual_m.is_some()) {
            let (back, b) = arm.tool_point_and_approach(&s.q);
            let e = (back - p).norm();
            if e > ROUND_TRIP_M {
                return Err(format!(
                    "pose {i} {q:?}: branch {} misses the tool point by {e:.3e} m",
                    s.branch
                ));
            }
            best_angle = best_angle.min(angle(&a, &b));
        }
        if best_angle > LOOSE_ROUND_TRIP_RAD {
            return Err(format!(
                "pose {i} {q:?}: pitch {} and roll {} give {} branch(es), none with its \
                 approach",
                t.alpha,
                t.roll,
                sols.len()
            ));
        }
        if best_angle <= ROUND_TRIP_RAD {
            check.reproduced += 1;
        } else {
            check.loose.push(i);
        }
        let itself = sols.iter().any(|s| {
            s.q.iter()
                .zip(q)
                .all(|(a, b)| (a - b).sin().abs() < SAME_Q_RAD && (a - b).cos() > 0.0)
        });
        check.q_itself += usize::from(itself);
        out.push(t);
    }
    Ok((out, check))
}

fn dump(arm: &ChainArm, configs: &[ChainAngles]) {
    println!("q1,q2,q3,q4,q5,px,py,pz,r11,r12,r13,r21,r22,r23,r31,r32,r33,ax,ay,az");
    for q in configs {
        let (r, p) = arm.tool_pose(q);
        let (_, a) = arm.tool_point_and_approach(q);
        let mut row: Vec<String> = q.iter().map(|v| format!("{v:.17e}")).collect();
        row.extend(p.iter().map(|v| format!("{v:.17e}")));
        for i in 0..3 {
            for j in 0..3 {
                row.push(format!("{:.17e}", r[(i, j)]));
            }
        }
        row.extend(a.iter().map(|v| format!("{v:.17e}")));
        println!("{}", row.join(","));
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time(arm: &ChainArm, configs: &[ChainAngles], targets: &[Target], check: &Check) {
    let mut ik_ns = Vec::new();
    let mut fk_ns = Vec::new();
    // Into one reused buffer, as hot loops (and `benches/chain.rs`) call it.
    let mut sols = arm::chain::ChainIkSolutions::default();
    for _ in 0..PASSES {
        let t0 = Instant::now();
        for t in targets {
            arm.ik_into(
                black_box(&t.p),
                ApproachTarget::Pitch(black_box(t.alpha)),
                black_box(t.roll),
                &mut sols,
            );
            black_box(&sols);
        }
        ik_ns.push(t0.elapsed().as_nanos() as f64 / targets.len() as f64);
        let t0 = Instant::now();
        for q in configs {
            black_box(arm.tool_pose(black_box(q)));
        }
        fk_ns.push(t0.elapsed().as_nanos() as f64 / configs.len() as f64);
    }
    let mut ok = 0usize;
    let mut ok_point = 0usize;
    let mut failed = Vec::new();
    let mut branches = 0usize;
    let mut worst_m = 0.0f64;
    let mut worst_rad = 0.0f64;
    for (i, (t, q)) in targets.iter().zip(configs).enumerate() {
        let (_, want) = arm.tool_point_and_approach(q);
        let sols = arm.ik(&t.p, ApproachTarget::Pitch(t.alpha), t.roll);
        branches += sols.len();
        let errors: Vec<(f64, f64)> = sols
            .valid()
            .map(|s| {
                let (p, a) = arm.tool_point_and_approach(&s.q);
                ((p - t.p).norm(), angle(&a, &want))
            })
            .collect();
        ok_point += usize::from(errors.iter().any(|e| e.0 <= SUCCESS_M));
        let best = errors
            .into_iter()
            .filter(|e| e.0 <= SUCCESS_M && e.1 <= SUCCESS_RAD)
            .min_by(|x, y| (x.0 + x.1).total_cmp(&(y.0 + y.1)));
        if let Some((em, er)) = best {
            ok += 1;
            worst_m = worst_m.max(em);
            worst_rad = worst_rad.max(er);
        } else {
            failed.push(i.to_string());
        }
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.1}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let misses = check
        .misses
        .iter()
        .map(|(i, why)| format!("{{\"pose\": {i}, \"status\": {why:?}}}"))
        .collect::<Vec<_>>()
        .join(", ");
    println!(
        "{{\"arm\": {:?}, \"poses\": {}, \"passes\": {PASSES}, \"ik_ns_median\": {:.1}, \"fk_ns_median\": {:.1}, \"ik_ns_passes\": [{}], \"fk_ns_passes\": [{}], \"success_rate\": {:.6}, \"success_tol_m\": {SUCCESS_M:e}, \"success_tol_rad\": {SUCCESS_RAD:e}, \"success_rate_point_only\": {:.6}, \"mean_branches\": {:.4}, \"max_position_residual_m\": {:.3e}, \"max_approach_residual_rad\": {:.3e}, \"round_trip_reproduced\": {}, \"round_trip_q_itself\": {}, \"failed_poses\": [{}], \"ik_misses\": [{misses}]}}",
        arm.name,
        targets.len(),
        median(ik_ns.clone()),
        median(fk_ns.clone()),
        list(&ik_ns),
        list(&fk_ns),
        ok as f64 / targets.len() as f64,
        ok_point as f64 / targets.len() as f64,
        branches as f64 / targets.len() as f64,
        worst_m,
        worst_rad,
        check.reproduced,
        check.q_itself,
        failed.join(", ")
    );
}
