//! Where the gripper can point straight down on the nominal arm: the band of reach the
//! README states, measured.
//!
//! `cargo run --release --example reach_band -- [CLEARANCE_M]` scans the arm's plane
//! (distance r from the yaw axis, height z above the mounting plane) in 1 mm steps with the pick-and-place IK
//! (the paper's section 6: tool pitch 0, wrist roll 0, inside every joint limit) and
//! prints, per height, the range of r that solves; then the same for a pick or place
//! point whose vertical line up to the transfer height (`CLEARANCE_M` plus the 1 mm
//! line tolerance; default 0.065 m as in programs/stacking.toml) solves all the way, as
//! the pick-and-place planner needs it. Every solution found is checked by FK.

use arm::Arm;
use nalgebra::Vector3;

/// The scan step \[m\].
const STEP_M: f64 = 0.001;

/// Whether the tool point `(r, 0, z)` is reached with the gripper straight down.
fn reaches(arm: &Arm, r: f64, z: f64) -> bool {
    let p = Vector3::new(r, 0.0, z);
    let sols = arm.ik_pitch(&p, 0.0);
    let Some(s) = sols.valid().next() else {
        return false;
    };
    let back = arm.tool_pose(&s.q).translation.vector;
    assert!((back - p).norm() < 1e-9, "FK round trip at r {r}, z {z}");
    true
}

/// The runs of `true` in `row` as `(first, last)` indices.
fn runs(row: &[bool]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &b) in row.iter().chain(std::iter::once(&false)).enumerate() {
        match (b, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, i - 1));
                start = None;
            }
            _ => {}
        }
    }
    out
}

fn describe(row: &[bool], r: &[f64]) -> String {
    let parts: Vec<String> = runs(row)
        .iter()
        .map(|&(a, b)| format!("{:.3}–{:.3}", r[a], r[b]))
        .collect();
    if parts.is_empty() {
        "none".to_string()
    } else {
        parts.join(", ")
    }
}

fn main() {
    let clearance_m: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.065);
    let transfer_m = clearance_m + 0.001;
    let arm = Arm::nominal();
    let r: Vec<f64> = (0..=500).map(|i| f64::from(i) * STEP_M).collect();
    let z: Vec<f64> = (0..=450).map(|i| f64::from(i) * STEP_M).collect();
    let grid: Vec<Vec<bool>> = z
        .iter()
        .map(|&z| r.iter().map(|&r| reaches(&arm, r, z)).collect())
        .collect();
    let any = |row: &Vec<bool>| row.iter().any(|&b| b);
    let rows: Vec<usize> = (0..z.len()).filter(|&k| any(&grid[k])).collect();
    let (Some(&lo), Some(&hi)) = (rows.first(), rows.last()) else {
        println!("no point is reached with the gripper straight down");
        return;
    };
    println!("gripper straight down (pitch 0, roll 0), nominal limits, 1 mm steps");
    println!(
        "without a clearance pose: z from {:.3} to {:.3} m",
        z[lo], z[hi]
    );
    let (mut r_lo, mut r_hi) = (f64::INFINITY, 0.0_f64);
    for row in &grid {
        for (i, &b) in row.iter().enumerate() {
            if b {
                r_lo = r_lo.min(r[i]);
                r_hi = r_hi.max(r[i]);
            }
        }
    }
    println!("  r from {r_lo:.3} to {r_hi:.3} m over all heights");
    for zq in [
        0.0, 0.01, 0.02, 0.05, 0.066, 0.09, 0.1, 0.15, 0.2, 0.25, 0.3,
    ] {
        let k = z.iter().position(|&v| (v - zq).abs() < STEP_M / 2.0);
        if let Some(k) = k {
            println!("  z {:+.3} m: r {}", z[k], describe(&grid[k], &r));
        }
    }
    // With the clearance pose: the vertical line from z up to the transfer height.
    let top = z
        .iter()
        .position(|&v| v >= transfer_m - 1e-12)
        .unwrap_or(z.len() - 1);
    println!("with the clearance pose (the line up to {transfer_m:.3} m solves all the way):");
    let (mut b_lo, mut b_hi, mut z_lo) = (f64::INFINITY, 0.0_f64, f64::INFINITY);
    for zq in [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, transfer_m] {
        let Some(k) = z.iter().position(|&v| (v - zq).abs() < STEP_M / 2.0) else {
            continue;
        };
        let row: Vec<bool> = (0..r.len())
            .map(|i| (k.min(top)..=top).all(|j| grid[j][i]))
            .collect();
        println!("  z {:+.3} m: r {}", z[k], describe(&row, &r));
    }
    for (k, &zk) in z.iter().enumerate().take(top + 1) {
        for (i, &ri) in r.iter().enumerate() {
            if (k..=top).all(|j| grid[j][i]) {
                b_lo = b_lo.min(ri);
                b_hi = b_hi.max(ri);
                z_lo = z_lo.min(zk);
            }
        }
    }
    println!(
        "  over all heights from {z_lo:.3} to {transfer_m:.3} m: r from {b_lo:.3} to {b_hi:.3} m"
    );
}
