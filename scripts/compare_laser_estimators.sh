#!/usr/bin/env bash
# Compares the laser vital's two estimators on simulated ground truth (docs/vitals.md §5,
# "Which estimator"): the Cartesian image's σ (range_image: false) and the range image's σ²
# (range_image: true, §III-E as worded).
#
# 1. A fit set, nominal only (seeds 6001–6006 point to point, 6101–6103 patrols with turns):
#    `robot-vitals fit` on it from the husky profile, once per estimator, and only the laser
#    vital's fitted a and b taken into a copy of profiles/husky.yaml, so that the two profiles
#    differ in the laser vital alone.
# 2. An evaluation set on other seeds: four experiments (stuck, high friction, uneven terrain,
#    laser noise; 4 levels × 4 trials, the first level without the fault) and 6 nominal patrols
#    of 600 s (turns at each end, the scene changing along the hall).
# 3. `robot-vitals evaluate` on it with both fitted profiles side by side (--compare), and the
#    profiles with the paper's a = 5, b = 1 for reference; a table from the JSON reports.
#
# Usage: scripts/compare_laser_estimators.sh [WORK_DIR]   (default /tmp/laser-estimators)
# BIN=path/to/robot-vitals to use another binary (default: target/release/robot-vitals, built
# with --no-default-features if missing). Nothing here reads a seed of the evaluation set
# before step 3.
set -euo pipefail

cd "$(dirname "$0")/.."
WORK=${1:-/tmp/laser-estimators}
TARGET=${CARGO_TARGET_DIR:-target}
BIN=${BIN:-$TARGET/release/robot-vitals}
if [[ ! -x $BIN ]]; then
    nice -n 15 cargo build --release --no-default-features
fi
rm -rf "$WORK"
mkdir -p "$WORK/fit" "$WORK/eval/faults" "$WORK/eval/patrol" "$WORK/profiles" "$WORK/reports"

echo "== fit set (nominal only)"
for seed in 6001 6002 6003 6004 6005 6006; do
    "$BIN" simulate "$WORK/fit/nominal_$seed.mcap" --seed "$seed" > /dev/null
done
for seed in 6101 6102 6103; do
    "$BIN" simulate "$WORK/fit/patrol_$seed.mcap" --scenario patrol --duration 600 --seed "$seed" > /dev/null
done

# A copy of profiles/husky.yaml with the laser vital's range_image, a and b set.
laser_profile() { # range_image a b out
    awk -v image="$1" -v a="$2" -v b="$3" '
        /^  [a-z_]+:/ { in_laser = ($1 == "laser_noise:") }
        in_laser && $1 == "range_image:" { sub(/range_image: [a-z]+/, "range_image: " image) }
        in_laser && $1 == "a:" { sub(/a: [-0-9.e]+/, "a: " a) }
        in_laser && $1 == "b:" { sub(/b: [-0-9.e]+/, "b: " b) }
        { print }
    ' profiles/husky.yaml > "$4"
}
# The laser vital's fitted `key` in a profile `fit` wrote.
fitted() { # profile key
    awk -v key="$2:" '
        /^  [a-z_]+:/ { in_laser = ($1 == "laser_noise:") }
        in_laser && $1 == key { print $2; exit }
    ' "$1"
}

echo "== fit each estimator's a and b on the fit set"
laser_profile false 5.0 1.0 "$WORK/profiles/cartesian_paper.yaml"
laser_profile true 5.0 1.0 "$WORK/profiles/range_image_paper.yaml"
for estimator in cartesian range_image; do
    "$BIN" fit "$WORK/fit" --base "$WORK/profiles/${estimator}_paper.yaml" \
        --out "$WORK/profiles/${estimator}_fit_all.yaml" > "$WORK/reports/fit_$estimator.txt"
    image=false
    [[ $estimator == range_image ]] && image=true
    a=$(fitted "$WORK/profiles/${estimator}_fit_all.yaml" a)
    b=$(fitted "$WORK/profiles/${estimator}_fit_all.yaml" b)
    laser_profile "$image" "$a" "$b" "$WORK/profiles/$estimator.yaml"
    echo "$estimator: a = $a, b = $b"
done

echo "== evaluation set (other seeds)"
"$BIN" simulate --experiment "$WORK/eval/faults/stuck" --scenario stuck --trials 4 --seed 7101 > /dev/null
"$BIN" simulate --experiment "$WORK/eval/faults/high_friction" --scenario high-friction --trials 4 --seed 7201 > /dev/null
"$BIN" simulate --experiment "$WORK/eval/faults/uneven_terrain" --scenario uneven-terrain --trials 4 --seed 7301 > /dev/null
"$BIN" simulate --experiment "$WORK/eval/faults/laser_noise" --scenario laser-noise --trials 4 --seed 7401 > /dev/null
for seed in 7501 7502 7503 7504 7505 7506; do
    "$BIN" simulate "$WORK/eval/patrol/patrol_$seed.mcap" --scenario patrol --duration 600 --seed "$seed" > /dev/null
done

P="$WORK/profiles"
evaluate() { # name recordings...
    local name=$1
    shift
    "$BIN" evaluate "$@" --profile "$P/cartesian.yaml" --compare "$P/range_image.yaml" \
        --compare "$P/cartesian_paper.yaml" --compare "$P/range_image_paper.yaml" \
        --out "$WORK/reports/$name.json" > "$WORK/reports/$name.txt"
}
echo "== evaluate"
evaluate faults "$WORK/eval/faults"
for exp in stuck high_friction uneven_terrain laser_noise; do
    evaluate "$exp" "$WORK/eval/faults/$exp"
done
evaluate nominal "$WORK/eval/patrol" "$WORK"/eval/faults/*/{stuck_0s,slip_0.00,terrain_0.00,noise_0.000}

# The laser vital's event tick by tick, under each fitted profile, on the nominal runs and the
# laser-noise experiment: how far the noise lifts it above what a clean scan gives.
mkdir -p "$WORK/events"
for estimator in cartesian range_image; do
    for run in "$WORK"/eval/patrol/*.mcap "$WORK"/eval/faults/*/{stuck_0s,slip_0.00,terrain_0.00}/*.mcap \
        "$WORK"/eval/faults/laser_noise/*/*.mcap; do
        rel=${run#"$WORK"/eval/}
        out="$WORK/events/$estimator/${rel%.mcap}.csv"
        mkdir -p "$(dirname "$out")"
        "$BIN" analyze "$run" --profile "$P/$estimator.yaml" --out "$out" > /dev/null
    done
done

python3 - "$WORK/reports" "$WORK/events" "$WORK/eval" <<'EOF'
import json, sys
reports = sys.argv[1]
load = lambda name: json.load(open(f"{reports}/{name}.json"))
names = ["Cartesian σ, fitted", "range image σ², fitted", "Cartesian σ, a = 5, b = 1", "range image σ², a = 5, b = 1"]

def profiles(r):
    return [(r["health"], r["vitals"])] + [(c["health"], c["vitals"]) for c in r["compared"]]

def laser(vitals):
    return next(v for v in vitals if v["vital"] == "laser_noise")

def rho(s):
    return "–" if s is None else f"{s['rho']:+.3f}"

faults, noise, nominal = load("faults"), load("laser_noise"), load("nominal")
print("| estimator | ρ all vitals | ρ without laser | laser: noise windows detected | delay med (s) | laser false alarms/h, nominal (n) | laser false alarms, fault runs |")
print("|---|---|---|---|---|---|---|")
for i, name in enumerate(names):
    fh, fv = profiles(faults)[i]
    nd = laser(profiles(noise)[i][1])["detection"]
    nn = laser(profiles(nominal)[i][1])["detection"]
    fl = laser(fv)["detection"]
    delay = "–" if nd["delay_median_s"] is None else f"{nd['delay_median_s']:.1f}"
    print(f"| {name} | {rho(fh['spearman'])} | {rho(laser(fv)['spearman_without'])} | "
          f"{nd['detected']}/{nd['windows']} | {delay} | {nn['false_alarms_per_hour']:.1f} ({nn['false_alarms']}) | "
          f"{fl['false_alarms']} |")
print()
print("| estimator | " + " | ".join(f"ρ {e} (all / without laser)" for e in ["stuck", "high_friction", "uneven_terrain", "laser_noise"]) + " |")
print("|---|---|---|---|---|")
for i, name in enumerate(names):
    cells = []
    for e in ["stuck", "high_friction", "uneven_terrain", "laser_noise"]:
        h, v = profiles(load(e))[i]
        cells.append(f"{rho(h['spearman'])} / {rho(laser(v)['spearman_without'])}")
    print(f"| {name} | " + " | ".join(cells) + " |")
print()
print(f"fault runs: {faults['runs']} ({faults['reached']} reached); nominal runs: {nominal['runs']}, "
      f"{laser(profiles(nominal)[0][1])['detection']['hours']:.2f} h")

# Separation: the laser event on every nominal tick against its median inside each noise window.
import csv, glob, os, statistics
events, eval_dir = sys.argv[2], sys.argv[3]

def ticks(path):
    with open(path) as f:
        return [(float(r["time_s"]), float(r["laser_noise.event"])) for r in csv.DictReader(f) if r["laser_noise.event"]]

def windows(csv_path, estimator):
    rel = os.path.relpath(csv_path, f"{events}/{estimator}")
    text = open(f"{eval_dir}/{rel[:-4]}.faults.yaml").read()
    body = "".join(l for l in text.splitlines() if not l.startswith("#"))
    return [tuple(map(float, w.strip("[] ").split(","))) for w in body.strip()[1:-1].split("],") if w.strip("[] ")]

def quantile(v, q):
    v = sorted(v)
    i = q * (len(v) - 1)
    lo = int(i)
    return v[lo] + (v[min(lo + 1, len(v) - 1)] - v[lo]) * (i - lo)

print()
print("| estimator | nominal ticks | nominal median | nominal q99 | nominal max | noise 0.075 | noise 0.150 | noise 0.225 | weakest noise level / nominal max |")
print("|---|---|---|---|---|---|---|---|---|")
for estimator, name in [("cartesian", "Cartesian σ"), ("range_image", "range image σ²")]:
    nominal_runs = [p for p in glob.glob(f"{events}/{estimator}/**/*.csv", recursive=True) if "laser_noise" not in p or "noise_0.000" in p]
    clean = [e for p in nominal_runs for _, e in ticks(p)]
    levels = {}
    for level in ["0.075", "0.150", "0.225"]:
        medians = []
        for p in glob.glob(f"{events}/{estimator}/faults/laser_noise/noise_{level}/*.csv"):
            for (a, b) in windows(p, estimator):
                inside = [e for t, e in ticks(p) if a <= t <= b]
                if inside:
                    medians.append(statistics.median(inside))
        levels[level] = medians
    cells = [f"{statistics.median(m):.3g} (min {min(m):.3g})" for m in levels.values()]
    weakest = min(statistics.median(m) for m in levels.values())
    print(f"| {name} | {len(clean)} | {statistics.median(clean):.3g} | {quantile(clean, 0.99):.3g} | {max(clean):.3g} | "
          + " | ".join(cells) + f" | {weakest / max(clean):.2f} |")
print("(noise columns: the median over the windows of each window's median event, and the least of those)")
EOF
