#!/usr/bin/env bash
# Fits profiles/turtlebot.yaml from simulated TurtleBot3 Burger experiments, the way §III-F of
# the paper moves the framework to another robot (the event thresholds first, from nominal
# runs; then the P(suffering) curves, from runs degraded at known levels and times), and checks
# the result on experiments simulated with other seeds. Rerun it after a change to a vital, the
# health or the simulator: it rewrites profiles/turtlebot.yaml and the held-out tables in
# docs/vitals.md ("TurtleBot3 Burger").
#
#   scripts/fit_turtlebot.sh [WORK_DIR]          # default: target/fit_turtlebot
#
# ROBOT_VITALS=path/to/robot-vitals uses that binary instead of building one; TRIALS=n trials
# per level (default 5). Needs bash and python3 (the standard library only, for the tables).
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=${1:-$ROOT/target/fit_turtlebot}
TRIALS=${TRIALS:-5}
BASE=$ROOT/scripts/fit_turtlebot.base.yaml
OUT=$ROOT/profiles/turtlebot.yaml
DOC=$ROOT/docs/vitals.md

# Seeds. An experiment's trials take base + level × TRIALS + trial − 1 (sim::experiment), so
# bases 100 apart never share a seed while TRIALS ≤ 25. The fit sees the 1000s only; every
# figure written below is of the 2000s.
FIT_SEED=1000
HELD_SEED=2000
# Nominal patrols of PATROL_S each, PATROLS for the fit and as many held out: the turn at each
# goal is normal operation that a point-to-point run never shows (goal progress dips there), and
# the held-out ones give the false alarms per hour over a longer time.
PATROLS=3
PATROL_S=600

mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
if [[ -z "${ROBOT_VITALS:-}" ]]; then
  export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
  (cd "$ROOT" && nice -n 15 cargo build --release --no-default-features)
  # A copy: another build into a shared target directory must not swap it mid-run.
  cp "$CARGO_TARGET_DIR/release/robot-vitals" "$WORK/robot-vitals"
  ROBOT_VITALS=$WORK/robot-vitals
fi
rv() { nice -n 15 "$ROBOT_VITALS" "$@"; }
cd "$WORK"

# name, scenario, seed offset; the levels' directories as sim::experiment names them, the
# first of each without the fault (the nominal runs).
EXPERIMENTS=("noise laser-noise 0" "terrain uneven-terrain 100" "slip high-friction 200" "stuck stuck 300")
levels() {
  case $1 in
    noise) echo noise_0.000 noise_0.075 noise_0.150 noise_0.225 ;;
    terrain) echo terrain_0.00 terrain_0.15 terrain_0.30 terrain_0.45 ;;
    slip) echo slip_0.00 slip_0.25 slip_0.50 slip_0.75 ;;
    stuck) echo stuck_0s stuck_5s stuck_10s stuck_15s ;;
    mixed) echo terrain_0.00 terrain_0.15 terrain_0.30 terrain_0.45 ;;
  esac
}

simulate_all() { # DIR SEED
  rm -rf "$1"
  mkdir -p "$1/patrol"
  for e in "${EXPERIMENTS[@]}"; do
    read -r name scenario offset <<<"$e"
    rv simulate --robot turtlebot --scenario "$scenario" --experiment "$1/$name" \
      --trials "$TRIALS" --seed $(($2 + offset)) >"$1/$name.simulate.txt"
  done
  for k in $(seq 1 $PATROLS); do
    rv simulate --robot turtlebot --scenario patrol --duration $PATROL_S --seed $(($2 + 500 + k)) \
      "$1/patrol/patrol_$k.mcap" >>"$1/patrol.simulate.txt"
  done
}

echo "== simulating the fit's experiments (seeds from $FIT_SEED)"
simulate_all fit $FIT_SEED
nominal=(fit/patrol)
degraded=()
for e in noise terrain slip stuck; do
  read -r first rest <<<"$(levels $e)"
  nominal+=("fit/$e/$first")
  for l in $rest; do degraded+=("fit/$e/$l"); done
done

echo "== fitting from ${BASE#"$ROOT"/}"
# From a copy at the same relative path, so that the header names it as the repository does.
mkdir -p scripts
cp "$BASE" scripts/fit_turtlebot.base.yaml
rv fit "${nominal[@]}" --degraded "${degraded[@]}" --base scripts/fit_turtlebot.base.yaml \
  --name "TurtleBot3 Burger" --out turtlebot.yaml --report | tee fit.txt

echo "== simulating the held-out experiments (seeds from $HELD_SEED)"
simulate_all held $HELD_SEED
rv simulate --robot turtlebot --scenario laser-noise,uneven-terrain --experiment held/mixed \
  --trials "$TRIALS" --seed $((HELD_SEED + 400)) >held/mixed.simulate.txt

echo "== evaluating on them, fitted and base profile"
rm -rf eval
for tag in fitted base; do
  profile=turtlebot.yaml
  [[ $tag == base ]] && profile=scripts/fit_turtlebot.base.yaml
  mkdir -p eval/$tag
  held_nominal=()
  for e in noise terrain slip stuck mixed; do
    rv evaluate held/$e --profile "$profile" --out eval/$tag/$e.json >eval/$tag/$e.txt
    read -r first rest <<<"$(levels $e)"
    [[ $e != mixed ]] && held_nominal+=("held/$e/$first")
  done
  for l in $(levels noise); do
    rv evaluate held/noise/$l --profile "$profile" --out eval/$tag/noise_level_$l.json >eval/$tag/noise_level_$l.txt
  done
  rv evaluate "${held_nominal[@]}" held/patrol --profile "$profile" --out eval/$tag/nominal.json >eval/$tag/nominal.txt
  rv evaluate held/noise held/terrain held/slip held/stuck --profile "$profile" --out eval/$tag/all.json >eval/$tag/all.txt
done
# Every tick of the noise runs, for the speed through the noise window (the velocity signal).
for f in held/noise/*/trial_*.mcap; do
  rv analyze "$f" --profile turtlebot.yaml --out "${f%.mcap}.csv" >/dev/null
done

echo "== writing ${OUT#"$ROOT"/} and the tables in ${DOC#"$ROOT"/}"
python3 - "$WORK" "$OUT" "$DOC" "$TRIALS" "$FIT_SEED" "$HELD_SEED" "$PATROLS" "$PATROL_S" <<'PY'
import csv, json, statistics, sys, textwrap
from pathlib import Path

work, out, doc = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
trials, fit_seed, held_seed, patrols, patrol_s = (int(a) for a in sys.argv[4:9])
vital_of = {"noise": "laser_noise", "terrain": "jerk", "slip": "localisation", "stuck": "velocity", "mixed": "jerk"}
names = {"noise": "laser noise", "terrain": "uneven terrain", "slip": "high friction", "stuck": "stuck", "mixed": "laser noise + uneven terrain"}

def load(tag, name):
    return json.loads((work / "eval" / tag / f"{name}.json").read_text())

def det(d):
    return f"{d['detected']}/{d['windows']}" if d["windows"] else "–"

def vital(report, vid):
    return next(v for v in report["vitals"] if v["vital"] == vid)["detection"]

def rho(report):
    s = report["health"]["spearman"]
    return "–" if s is None else f"{s['rho']:+.2f} (p {s['p_value']:.1g})"

def per_h(d):
    r = d["false_alarms_per_hour"]
    return "–" if r is None else f"{r:.1f}"

lines = []
lines.append("| held-out experiment | windows | health: fitted (base) | its vital | its vital: fitted (base) | laser_noise: fitted (base) | ρ(avg health, T_comp): fitted (base) |")
lines.append("| --- | --- | --- | --- | --- | --- | --- |")
for e in ["noise", "terrain", "slip", "stuck", "mixed"]:
    f, b = load("fitted", e), load("base", e)
    v = vital_of[e]
    lines.append(
        f"| {names[e]} | {f['health']['detection']['windows']} | {det(f['health']['detection'])} ({det(b['health']['detection'])}) "
        f"| {v} | {det(vital(f, v))} ({det(vital(b, v))}) | {det(vital(f, 'laser_noise'))} ({det(vital(b, 'laser_noise'))}) "
        f"| {rho(f)} ({rho(b)}) |"
    )
f, b = load("fitted", "all"), load("base", "all")
lines.append(f"| all four single faults | {f['health']['detection']['windows']} | {det(f['health']['detection'])} ({det(b['health']['detection'])}) | – | – | {det(vital(f, 'laser_noise'))} ({det(vital(b, 'laser_noise'))}) | {rho(f)} ({rho(b)}) |")
table_faults = "\n".join(lines)

# The noise levels: what each does to the robot (T_comp, from the simulation's own schedule)
# and whether the laser vital sees it.
t_comp, speed = {}, {}
with open(work / "held" / "noise" / "experiment.csv") as fh:
    for row in csv.DictReader(fh):
        if row["goal_reached_s"]:
            t_comp.setdefault(row["level"], []).append(float(row["goal_reached_s"]))
        # The speed over the ticks in the noise window (7–14 s) once the planner has reacted.
        with open(work / "held" / "noise" / row["file"].replace(".mcap", ".csv")) as ticks:
            v = [float(r["velocity.signal"]) for r in csv.DictReader(ticks)
                 if r["velocity.signal"] and 8 <= float(r["time_s"]) <= 14]
        speed.setdefault(row["level"], []).extend(v)
base_t, base_v = statistics.median(t_comp["noise_0.000"]), statistics.mean(speed["noise_0.000"])
lines = ["| noise σ per metre of range | speed 8–14 s (m/s) | of nominal | T_comp median (s) | later than nominal | laser_noise detected: fitted (base) | health detected: fitted (base) |",
         "| --- | --- | --- | --- | --- | --- | --- |"]
for level in ["noise_0.000", "noise_0.075", "noise_0.150", "noise_0.225"]:
    f, b = load("fitted", f"noise_level_{level}"), load("base", f"noise_level_{level}")
    t, v = statistics.median(t_comp[level]), statistics.mean(speed[level])
    lines.append(f"| {level[6:]} | {v:.3f} | {v / base_v:.0%} | {t:.1f} | {t - base_t:+.1f} s | {det(vital(f, 'laser_noise'))} ({det(vital(b, 'laser_noise'))}) | {det(f['health']['detection'])} ({det(b['health']['detection'])}) |")
table_noise = "\n".join(lines)

f, b = load("fitted", "nominal"), load("base", "nominal")
hours = f["health"]["detection"]["hours"]
lines = [f"| false alarms per hour on {f['runs']} nominal runs ({hours:.2f} h) | fitted | base |", "| --- | --- | --- |"]
lines.append(f"| health | {per_h(f['health']['detection'])} | {per_h(b['health']['detection'])} |")
for v in ["goal_progress", "jerk", "localisation", "velocity", "laser_noise"]:
    lines.append(f"| {v} P > 0.5 | {per_h(vital(f, v))} | {per_h(vital(b, v))} |")
table_nominal = "\n".join(lines)

setup = (
    f"Fitted on seeds {fit_seed}–{fit_seed + 300 + 4 * trials - 1} (four experiments: laser noise, uneven terrain, "
    f"high friction, stuck; four levels × {trials} trials, the first level nominal) and {patrols} nominal patrols of "
    f"{patrol_s} s (seeds {fit_seed + 501}–{fit_seed + 500 + patrols}); held out: the same on seeds "
    f"{held_seed}–{held_seed + 300 + 4 * trials - 1} and {held_seed + 501}–{held_seed + 500 + patrols}, and a mixed "
    f"experiment (laser noise on 0–45 % rough floor, seeds {held_seed + 400}–{held_seed + 400 + 4 * trials - 1})."
)
tables = (
    f"{setup}\n\nDetection of the fault windows (an event starting in a window or ≤ 5 s after it):\n\n{table_faults}\n\n"
    f"The noise levels, each alone:\n\n{table_noise}\n\n{table_nominal}\n"
)
(work / "tables.md").write_text(tables)

begin, end = "<!-- scripts/fit_turtlebot.sh: tables -->", "<!-- end of scripts/fit_turtlebot.sh's tables -->"
text = doc.read_text()
if begin in text and end in text:
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    doc.write_text(f"{head}{begin}\n{tables}{end}{tail}")
else:
    print(f"{doc}: no '{begin}' … '{end}' block; the tables are in {work / 'tables.md'}", file=sys.stderr)

# The profile: how it was made and what it did on runs it never saw, then the fit's own file.
fitted = load("fitted", "all")
noise_levels = ", ".join(
    f"{lv[6:]}: {det(vital(load('fitted', f'noise_level_{lv}'), 'laser_noise'))}"
    for lv in ["noise_0.075", "noise_0.150", "noise_0.225"]
)
header = [
    "ROBOTIS TurtleBot3 Burger on ROS 2 nav2 (robot_localization fusing wheel odometry and IMU),",
    "fitted to the simulated Burger (`robot-vitals simulate --robot turtlebot`) by",
    "scripts/fit_turtlebot.sh, which reruns every step, as §III-F of the paper moves the framework",
    "to another robot: the event thresholds first, then the P(suffering) constants:",
    "  robot-vitals fit fit/patrol <level-0 dirs> --degraded <the other levels' dirs>",
    "    --base scripts/fit_turtlebot.base.yaml --name \"TurtleBot3 Burger\"",
    *textwrap.wrap(setup, 96, initial_indent="  ", subsequent_indent="  "),
    "Held-out figures under this profile (docs/vitals.md, \"TurtleBot3 Burger\", has them beside",
    "the base profile's):",
    f"  health detects {det(fitted['health']['detection'])} fault windows; ρ(average health, T_comp) {rho(fitted)};",
]
for e in ["noise", "terrain", "slip", "stuck"]:
    r = load("fitted", e)
    header.append(f"  {names[e]}: health {det(r['health']['detection'])}, {vital_of[e]} {det(vital(r, vital_of[e]))}, ρ {rho(r)};")
header.append(f"  laser_noise per noise level (σ = scale·r): {noise_levels};")
nom = load("fitted", "nominal")
header.append(f"  false alarms per hour on {hours:.2f} h of nominal runs: health {per_h(nom['health']['detection'])};")
header.append("    P > 0.5 of " + ", ".join(f"{v} {per_h(vital(nom, v))}" for v in ["goal_progress", "jerk", "localisation", "velocity", "laser_noise"]) + ".")
body = (work / "turtlebot.yaml").read_text()
out.write_text("".join(f"# {h}\n" for h in header) + "#\n" + body)
print(tables)
PY
echo "wrote ${OUT#"$ROOT"/}; the runs, reports and tables are in $WORK"
