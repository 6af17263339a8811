#!/usr/bin/env python3
"""Peer side of the SO-101 comparison: the same URDF in ikpy.

Reads the poses written by `cargo run --release --example chain_poses -- dump N`
(q1..q5 [rad], tool point px,py,pz [m], base_R_tool row-major, approach ax,ay,az),
loads programs/arms/urdf/so101_new_calib.urdf with ikpy as the chain base_link ->
gripper_frame_link (the five revolute joints active, the fixed links inactive), checks
that ikpy's forward kinematics reproduces ours on every pose, then times ikpy's FK and
IK and prints one JSON line on stdout (progress and warnings go to stderr).

    ikpy_peer.py POSES.csv URDF [--tool-link gripper_frame_link] [--arm so101.toml]
                 [--ik-poses 1000] [--fk-rounds 15] [--ik-rounds 3]

The IK is `Chain.inverse_kinematics(target_position, target_orientation=z,
orientation_mode="Z")`, ikpy's defaults otherwise (initial position all zeros, SciPy
least_squares): the tool point plus the direction of the tool frame's z axis, which on the
SO-101's gripper_frame_link is the approach (the wrist roll axis, pointing out of the
wrist) to 1e-5 rad; the script checks that on every pose. The 5-DOF arm cannot reach a
full 6-D pose in general, so this is the mode nearest our problem (tool point + approach).

Run it through compare_ikpy.sh, which makes the virtual environment with the pinned ikpy
and writes the poses.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import sys
import time
import tomllib
import warnings
import xml.etree.ElementTree as ET
from importlib import metadata

import numpy as np
from ikpy.chain import Chain

# Agreement required between ikpy's FK and ours: tool point [m], rotation entries, and
# the approach (unit vector entries).
FK_MATCH_TOL = 1e-9
# The tool frame's z axis must be the approach within this [rad] (the URDF rounds pi).
Z_IS_APPROACH_TOL_RAD = 1e-5
# "Success" of an ikpy solve: FK(q) within this of the target tool point [m] and its
# approach within this of the target approach [rad].
POS_TOL_M = 1e-3
ANGLE_TOL_RAD = math.radians(1.0)


def log(msg: str) -> None:
    print(f"ikpy_peer: {msg}", file=sys.stderr, flush=True)


def chain_path(urdf: str, tool_link: str) -> tuple[list[str], list[dict]]:
    """The URDF path base -> tool as ikpy's base_elements (link, joint, link, ...), walking
    up from the tool link, and each joint's name, type and limits."""
    root = ET.parse(urdf).getroot()
    by_child = {j.find("child").attrib["link"]: j for j in root.findall("joint")}
    links, joints = [tool_link], []
    while links[-1] in by_child:
        j = by_child[links[-1]]
        joints.append(j)
        links.append(j.find("parent").attrib["link"])
    links.reverse()
    joints.reverse()
    elements = [links[0]]
    info = []
    for j, child in zip(joints, links[1:]):
        elements += [j.attrib["name"], child]
        lim = j.find("limit")
        info.append({
            "name": j.attrib["name"],
            "type": j.attrib["type"],
            "lower": float(lim.attrib["lower"]) if lim is not None and "lower" in lim.attrib else None,
            "upper": float(lim.attrib["upper"]) if lim is not None and "upper" in lim.attrib else None,
        })
    return elements, info


def our_limits(path: str, names: list[str]) -> np.ndarray:
    """Our joint limits [rad] from the servo ticks of so101.toml, as crates/arm/src/chain/
    servo.rs computes them: sign * (tick - center) * 2 pi / ticks_per_turn + angle_at_center."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    by_name = {j["name"]: j["servo"] for j in doc["joint"]}
    out = []
    for name in names:
        s = by_name[name]
        a, b = (s["sign"] * (t - s["center"]) * 2 * math.pi / s["ticks_per_turn"]
                + math.radians(s.get("angle_at_center_deg", 0.0)) for t in (s["min"], s["max"]))
        out.append([min(a, b), max(a, b)])
    return np.asarray(out)


def angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two unit vectors, the same formula as ours (atan2(|a x b|, a.b))."""
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


def median(xs) -> float:
    return float(np.median(np.asarray(xs, dtype=float)))


def time_rounds(fn, args, rounds: int):
    """Median over `rounds` passes of the mean time per call [ns] (the statistic our side
    reports), plus every pass's results. GC is off while timing, as in timeit."""
    per_call, results = [], []
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(rounds):
            out = [None] * len(args)
            t0 = time.perf_counter_ns()
            for i, a in enumerate(args):
                out[i] = fn(a)
            per_call.append((time.perf_counter_ns() - t0) / len(args))
            results.append(out)
    finally:
        if gc_was:
            gc.enable()
    return median(per_call), per_call, results


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("poses", help="CSV from `chain_poses dump`")
    ap.add_argument("urdf", help="the URDF (programs/arms/urdf/so101_new_calib.urdf)")
    ap.add_argument("--tool-link", default="gripper_frame_link")
    ap.add_argument("--arm", help="our description (so101.toml), for its servo limits (optional)")
    ap.add_argument("--ik-poses", type=int, default=1000, help="IK on the first K poses (0: all)")
    ap.add_argument("--fk-rounds", type=int, default=15, help="passes over all poses for FK (ours: 15)")
    ap.add_argument("--ik-rounds", type=int, default=3, help="passes over the IK poses")
    args = ap.parse_args()

    # ---- the chain --------------------------------------------------------------------
    elements, joints = chain_path(args.urdf, args.tool_link)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # ikpy prepends an "origin" link of its own; then one ikpy link per URDF joint.
        mask = [False] + [j["type"] in ("revolute", "continuous", "prismatic") for j in joints]
        chain = Chain.from_urdf_file(args.urdf, base_elements=elements, active_links_mask=mask,
                                     name="SO-101")
    for w in caught:
        log(f"ikpy warned while loading: {w.message}")
    names = [link.name for link in chain.links]
    log(f"chain: {names}, active {list(map(bool, chain.active_links_mask))}")
    if names[1:] != [j["name"] for j in joints] or sum(mask) != 5:
        log(f"ABORT: ikpy's chain {names} is not the URDF path {elements} with 5 moving joints")
        return 3
    active = [i for i, m in enumerate(mask) if m]
    roll_link = active[-1]  # the wrist roll: its axis, pointing out of the wrist, is the approach
    roll_axis = np.asarray(chain.links[roll_link].rotation, dtype=float)
    bounds = np.array([chain.links[i].bounds for i in active], dtype=float)

    data = np.loadtxt(args.poses, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != 20:
        log(f"expected 20 columns in {args.poses}, got {data.shape[1]}")
        return 2
    n = len(data)
    Q = data[:, :5]
    P = data[:, 5:8]
    R = data[:, 8:17].reshape(-1, 3, 3)
    A = data[:, 17:20]
    full = [np.ascontiguousarray(np.concatenate([[0.0], q, [0.0]])) for q in Q]

    # ---- 1. the models must be the same: ikpy FK == our FK on every pose ------------------
    outside = int(np.sum(np.any((Q < bounds[:, 0]) | (Q > bounds[:, 1]), axis=1)))
    if outside:
        log(f"ABORT: {outside} poses lie outside ikpy's bounds (the URDF limits); ours differ")
        return 3
    worst_p = worst_r = worst_a = 0.0
    worst_z = 0.0
    sign = None
    bad = 0
    for i in range(n):
        frames = chain.forward_kinematics(full[i], full_kinematics=True)
        T = frames[-1]
        roll = frames[roll_link][:3, :3] @ roll_axis
        if sign is None:
            sign = 1.0 if roll @ A[i] > 0 else -1.0
        ep = float(np.max(np.abs(T[:3, 3] - P[i])))
        er = float(np.max(np.abs(T[:3, :3] - R[i])))
        ea = float(np.max(np.abs(sign * roll - A[i])))
        worst_p, worst_r, worst_a = max(worst_p, ep), max(worst_r, er), max(worst_a, ea)
        worst_z = max(worst_z, angle(R[i][:, 2], A[i]))
        if ep > FK_MATCH_TOL or er > FK_MATCH_TOL or ea > FK_MATCH_TOL:
            if bad < 5:
                log(f"FK MISMATCH at pose {i}: q={Q[i].tolist()} |dp|max={ep:.3e} m "
                    f"|dR|max={er:.3e} |da|max={ea:.3e}")
            bad += 1
    if bad:
        log(f"ABORT: ikpy's FK differs from ours on {bad}/{n} poses (worst dp {worst_p:.3e} m, "
            f"dR {worst_r:.3e}, da {worst_a:.3e}); the two models are not the same arm")
        return 3
    if worst_z > Z_IS_APPROACH_TOL_RAD:
        log(f"ABORT: the tool frame's z axis is up to {worst_z:.3e} rad from the approach; "
            f"orientation_mode='Z' would not be our problem")
        return 3
    log(f"FK check passed on {n} poses: max |dp| {worst_p:.3e} m, max |dR| {worst_r:.3e}, "
        f"max |da| {worst_a:.3e}; tool z vs approach at most {worst_z:.3e} rad")

    # ---- 2. FK timing -------------------------------------------------------------------
    fk_med, fk_rounds, _ = time_rounds(chain.forward_kinematics, full, args.fk_rounds)
    log(f"FK Chain.forward_kinematics: {fk_med:.0f} ns/call")

    # ---- 3. IK timing: position + the tool frame's z axis, from ikpy's default start -----
    k = n if args.ik_poses <= 0 else min(args.ik_poses, n)
    ik_targets = [(np.ascontiguousarray(P[i]), np.ascontiguousarray(R[i][:, 2])) for i in range(k)]

    def ik(target):
        p, z = target
        return chain.inverse_kinematics(p, target_orientation=z, orientation_mode="Z")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ik_med, ik_rounds, runs = time_rounds(ik, ik_targets, args.ik_rounds)
    for msg in sorted({str(w.message) for w in caught}):
        log(f"ikpy warned during IK: {msg}")
    deterministic = all(
        all(np.array_equal(x, y) for x, y in zip(runs[0], other)) for other in runs[1:]
    )

    # ---- 4. scoring ---------------------------------------------------------------------
    ok = ok_ours_limits = 0
    ours = our_limits(args.arm, [j["name"] for j in joints if j["type"] != "fixed"]) if args.arm else None
    pos_err, ang_err, failed = [], [], []
    for i, q in enumerate(runs[0]):
        frames = chain.forward_kinematics(q, full_kinematics=True)
        em = float(np.linalg.norm(frames[-1][:3, 3] - P[i]))
        er = angle(sign * (frames[roll_link][:3, :3] @ roll_axis), A[i])
        pos_err.append(em)
        ang_err.append(er)
        qa = chain.active_from_full(q)
        inside = bool(np.all(qa >= bounds[:, 0]) and np.all(qa <= bounds[:, 1]))
        if inside and em <= POS_TOL_M and er <= ANGLE_TOL_RAD:
            ok += 1
            if ours is not None and np.all(qa >= ours[:, 0]) and np.all(qa <= ours[:, 1]):
                ok_ours_limits += 1
        else:
            failed.append(i)
    pos_err = np.asarray(pos_err)
    ang_err = np.asarray(ang_err)
    good = np.setdiff1d(np.arange(k), failed)
    log(f"IK Chain.inverse_kinematics ({k} poses): {ik_med / 1e6:.2f} ms/call, success "
        f"{ok / k:.4f}, deterministic {deterministic}")

    def pct(x, p):
        return float(np.percentile(x, p)) if len(x) else None

    out = {
        "tool": "ikpy",
        "version": metadata.version("ikpy"),
        "numpy": np.__version__,
        "scipy": metadata.version("scipy"),
        "sympy": metadata.version("sympy"),
        "python": sys.version.split()[0],
        "urdf": args.urdf,
        "chain": names,
        "active_links_mask": [bool(m) for m in chain.active_links_mask],
        "poses": n,
        "fk_check_max_position_err_m": worst_p,
        "fk_check_max_rotation_err": worst_r,
        "fk_check_max_approach_err": worst_a,
        "tool_z_vs_approach_max_rad": worst_z,
        "fk_api": "Chain.forward_kinematics (numpy backend, symbolic=True link matrices)",
        "fk_ns_median": fk_med,
        "fk_ns_rounds": fk_rounds,
        "ik_api": "Chain.inverse_kinematics(p, target_orientation=z_T, orientation_mode='Z'), "
                  "defaults otherwise (initial position zeros, scipy least_squares)",
        "ik_poses": k,
        "ik_ns_median": ik_med,
        "ik_ns_rounds": ik_rounds,
        "ik_deterministic": deterministic,
        "success_tol_m": POS_TOL_M,
        "success_tol_rad": ANGLE_TOL_RAD,
        "success_rate": ok / k,
        # Of the same solves, those also inside our servo limits (so101.toml; they lie up to
        # ~1e-3 rad inside the URDF limits that bound ikpy's search).
        "success_rate_inside_our_limits": ok_ours_limits / k if ours is not None else None,
        "failed_poses": failed,
        "position_err_m": {"median": pct(pos_err, 50), "p90": pct(pos_err, 90),
                           "max": float(pos_err.max())},
        "approach_err_rad": {"median": pct(ang_err, 50), "p90": pct(ang_err, 90),
                             "max": float(ang_err.max())},
        "max_position_err_successful_m": float(pos_err[good].max()) if len(good) else None,
        "max_approach_err_successful_rad": float(ang_err[good].max()) if len(good) else None,
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
