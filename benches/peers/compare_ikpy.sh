#!/usr/bin/env bash
# Peer comparison on the SO-101: our chain-arm closed-form IK/FK vs ikpy on the same URDF.
#
#   benches/peers/compare_ikpy.sh [--runs N] [--poses N] [--ik-poses K]   (from any directory)
#
# Makes benches/peers/.venv-ikpy (pinned ikpy) if missing, dumps N poses of the SO-101
# (default 10 000), then N times (default 3) runs our `chain_poses time` (IK and FK on all
# poses) and ikpy_peer.py (FK on all poses, IK on the first K, default 1000: ikpy takes
# milliseconds per solve), and prints the medians over the runs of each run's median time
# per call. Everything lands in benches/peers/out/ (chain_poses.csv, ours_chain_runK.json,
# ikpy_runK.json, ikpy_result.json).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="$HERE/.venv-ikpy"
OUT="$HERE/out"
URDF="$ROOT/programs/arms/urdf/so101_new_calib.urdf"
ARM="$ROOT/programs/arms/so101.toml"
TOOL_LINK="gripper_frame_link"
RUNS=3
POSES=10000
IK_POSES=1000

while [[ $# -gt 0 ]]; do
    case "$1" in
        --runs) RUNS="$2"; shift 2 ;;
        --poses) POSES="$2"; shift 2 ;;
        --ik-poses) IK_POSES="$2"; shift 2 ;;
        -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
        *) echo "compare_ikpy.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done
[[ "$RUNS" =~ ^[1-9][0-9]*$ && "$POSES" =~ ^[1-9][0-9]*$ && "$IK_POSES" =~ ^[1-9][0-9]*$ ]] \
    || { echo "compare_ikpy.sh: --runs, --poses and --ik-poses take positive integers" >&2; exit 2; }
(( IK_POSES <= POSES )) || IK_POSES=$POSES

# Versions verified to install and run here with Python 3.11 (2026-12-24). sympy and
# mpmath are ikpy's dependencies, pinned too so that the environment is the same every time.
PINS=(
    "ikpy==4.2.1"
    "numpy==2.4.6"
    "scipy==1.17.1"
    "sympy==1.14.0"
    "mpmath==1.3.0"
)

# ---- 1. virtual environment ------------------------------------------------------------
STAMP="$VENV/.pins"
if [[ ! -x "$VENV/bin/python" || ! -f "$STAMP" || "$(cat "$STAMP")" != "${PINS[*]}" ]]; then
    echo "== creating $VENV and installing ${PINS[*]}" >&2
    python3 -m venv "$VENV"
    # The venv ignores itself (as python3 -m venv does from Python 3.13 on).
    printf '*\n' > "$VENV/.gitignore"
    "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input -q "${PINS[@]}"
    printf '%s' "${PINS[*]}" > "$STAMP"
fi
PY="$VENV/bin/python"

mkdir -p "$OUT"
rm -f "$OUT"/ours_chain_run*.json "$OUT"/ikpy_run*.json "$OUT"/ikpy_result.json

# ---- 2. build, poses -------------------------------------------------------------------
cd "$ROOT"
# What is being measured: the commit, and a digest of any uncommitted changes to the
# Rust sources and the arm's files (checked again at the end: the tree may be edited
# while this runs).
SRC_PATHS=(Cargo.toml Cargo.lock crates examples programs/arms)
src_state() {
    { git rev-parse HEAD 2>/dev/null || echo no-git
      git diff HEAD -- "${SRC_PATHS[@]}" 2>/dev/null
      git ls-files --others --exclude-standard -- "${SRC_PATHS[@]}" 2>/dev/null; } | sha256sum | cut -c1-16
}
GIT_HEAD="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
if [[ -n "$(git status --porcelain -- "${SRC_PATHS[@]}" 2>/dev/null)" ]]; then
    GIT_DIRTY=true
else
    GIT_DIRTY=false
fi
SRC_BEFORE="$(src_state)"

echo "== building the chain_poses example (release)" >&2
# Build once and run that binary directly, so every run times the same code even if
# the sources change meanwhile.
BENCH_BIN="$(cargo build --release -q --example chain_poses --message-format=json \
    | "$PY" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "chain_poses" and m.get("executable"):
        print(m["executable"])')"
[[ -x "$BENCH_BIN" ]] || { echo "compare_ikpy.sh: cannot find the built chain_poses binary" >&2; exit 1; }

echo "== dumping $POSES poses to $OUT/chain_poses.csv" >&2
"$BENCH_BIN" dump "$POSES" > "$OUT/chain_poses.csv"

# ---- 3. timings, interleaved ---------------------------------------------------------
for ((r = 1; r <= RUNS; r++)); do
    echo "== run $r/$RUNS: ours" >&2
    "$BENCH_BIN" time "$POSES" > "$OUT/ours_chain_run$r.json" 2> "$OUT/ours_chain_run$r.err"
    echo "== run $r/$RUNS: ikpy" >&2
    "$PY" "$HERE/ikpy_peer.py" "$OUT/chain_poses.csv" "$URDF" --tool-link "$TOOL_LINK" \
        --arm "$ARM" --ik-poses "$IK_POSES" > "$OUT/ikpy_run$r.json"
done

SRC_CHANGED=false
if [[ "$(src_state)" != "$SRC_BEFORE" ]]; then
    SRC_CHANGED=true
    echo "== WARNING: the sources changed during the comparison; the binary timed is the one built at the start" >&2
fi

# ---- 4. table and ikpy_result.json -------------------------------------------------------
"$PY" - "$OUT" "$RUNS" "$GIT_HEAD" "$GIT_DIRTY" "$SRC_CHANGED" <<'EOF'
import json, os, statistics, sys, datetime

out, runs = sys.argv[1], int(sys.argv[2])
git = {"commit": sys.argv[3], "uncommitted_changes": sys.argv[4] == "true",
       "sources_changed_during_run": sys.argv[5] == "true"}
ours = [json.load(open(os.path.join(out, f"ours_chain_run{r}.json"))) for r in range(1, runs + 1)]
peer = [json.load(open(os.path.join(out, f"ikpy_run{r}.json"))) for r in range(1, runs + 1)]
med = statistics.median

def cpu():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None

o0, p0 = ours[0], peer[0]
k = p0["ik_poses"]
ours_fk = med([o["fk_ns_median"] for o in ours])
ours_ik = med([o["ik_ns_median"] for o in ours])
peer_fk = med([p["fk_ns_median"] for p in peer])
peer_ik = med([p["ik_ns_median"] for p in peer])
# Ours on the same first K poses that ikpy solves.
ours_ok_k = 1 - sum(1 for i in o0["failed_poses"] if i < k) / k
same_accuracy = (all(o["failed_poses"] == o0["failed_poses"] for o in ours)
                 and all(p["success_rate"] == p0["success_rate"]
                         and p["failed_poses"] == p0["failed_poses"] for p in peer))

result = {
    "date": datetime.date.today().isoformat(),
    "machine": {"cpus": os.cpu_count(), "cpu": cpu()},
    "git": git,
    "arm": o0["arm"],
    "poses": o0["poses"],
    "ikpy_ik_poses": k,
    "runs": runs,
    "statistic": "median over runs of each run's median (over passes) of the mean ns per call",
    "peer": {"package": "ikpy", "version": p0["version"], "numpy": p0["numpy"],
             "scipy": p0["scipy"], "sympy": p0["sympy"], "python": p0["python"],
             "chain": p0["chain"], "active_links_mask": p0["active_links_mask"],
             "fk_check_max_position_err_m": max(p["fk_check_max_position_err_m"] for p in peer),
             "fk_check_max_rotation_err": max(p["fk_check_max_rotation_err"] for p in peer),
             "fk_check_max_approach_err": max(p["fk_check_max_approach_err"] for p in peer),
             "tool_z_vs_approach_max_rad": p0["tool_z_vs_approach_max_rad"]},
    "fk": {"ours_api": "ChainArm::tool_pose", "ours_ns": ours_fk,
           "ikpy_api": p0["fk_api"], "ikpy_ns": peer_fk, "ratio_ikpy_over_ours": peer_fk / ours_fk},
    "ik": {"ours_api": "ChainArm::ik_into(p, ApproachTarget::Pitch(alpha), roll, buffer): closed form, all branches",
           "ours_ns": ours_ik, "ikpy_api": p0["ik_api"], "ikpy_ns": peer_ik,
           "ratio_ikpy_over_ours": peer_ik / ours_ik,
           "ours_success_rate": o0["success_rate"],
           "ours_success_rate_first_k": ours_ok_k,
           "ours_success_tol": [o0["success_tol_m"], o0["success_tol_rad"]],
           "ours_max_position_residual_m": o0["max_position_residual_m"],
           "ours_max_approach_residual_rad": o0["max_approach_residual_rad"],
           "ours_ik_misses": o0["ik_misses"],
           "ikpy_success_rate": p0["success_rate"],
           "ikpy_success_rate_inside_our_limits": p0["success_rate_inside_our_limits"],
           "ikpy_success_tol": [p0["success_tol_m"], p0["success_tol_rad"]],
           "ikpy_position_err_m": p0["position_err_m"],
           "ikpy_approach_err_rad": p0["approach_err_rad"],
           "ikpy_max_position_err_successful_m": p0["max_position_err_successful_m"],
           "ikpy_max_approach_err_successful_rad": p0["max_approach_err_successful_rad"],
           "ikpy_deterministic": all(p["ik_deterministic"] for p in peer)},
    "accuracy_identical_across_runs": same_accuracy,
    "per_run": {"ours": ours, "ikpy": peer},
}
with open(os.path.join(out, "ikpy_result.json"), "w") as f:
    json.dump(result, f, indent=2)

def ns(x):
    return f"{x:,.0f}" if x >= 100 else f"{x:.1f}"

def e(x):
    return "-" if x is None else f"{x:.1e}"

ik = result["ik"]
print(f"\n{o0['arm']}: ours vs ikpy {p0['version']}, {o0['poses']} poses (ikpy IK: first {k}), "
      f"{runs} run(s); ns per call = median over runs of per-run medians")
print(f"ours: commit {git['commit']}{' + uncommitted changes' if git['uncommitted_changes'] else ''}; "
      f"ikpy FK agrees with ours to {e(result['peer']['fk_check_max_position_err_m'])} m, "
      f"{e(result['peer']['fk_check_max_rotation_err'])} in R")
print(f"{'':6} {'ours ns':>9} {'ikpy ns':>12} {'ikpy/ours':>10}  success ours | ikpy")
print(f"{'FK':6} {ns(ours_fk):>9} {ns(peer_fk):>12} {peer_fk / ours_fk:>9.0f}x  -")
ours_k = f"{ik['ours_success_rate_first_k']:.4f}"
print(f"{'IK':6} {ns(ours_ik):>9} {ns(peer_ik):>12} {peer_ik / ours_ik:>9.0f}x  "
      f"{ik['ours_success_rate']:.4f} (all {o0['poses']}), {ours_k} (first {k}) | "
      f"{ik['ikpy_success_rate']:.4f} (first {k}; {ik['ikpy_success_rate_inside_our_limits']:.4f} inside our limits)")
print(f"success: ours = a valid branch within {o0['success_tol_m']:g} m and {o0['success_tol_rad']:g} rad; "
      f"ikpy = FK within {p0['success_tol_m'] * 1e3:g} mm and 1 deg of the approach, inside the URDF limits")
if ik["ours_ik_misses"]:
    print(f"our IK misses (no branch at all): poses {[m['pose'] for m in ik['ours_ik_misses']]}")
print(f"\nwrote {os.path.join(out, 'ikpy_result.json')}")
EOF
