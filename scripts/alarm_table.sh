#!/usr/bin/env bash
# The alarm rules on simulated ground truth (issue: an alarm that catches what the robot
# suffers). For each scenario the simulator has, two experiments of four levels × 5 trials:
# one set of seeds to fit the alarm on (`fit --alarm`), another to score it on (`evaluate`),
# so every figure in the table is held out. Usage:
#   scripts/alarm_table.sh [ROBOT-VITALS-BINARY] [WORKDIR] [ROBOT]
# ROBOT is husky (default) or turtlebot. Prints one evaluate report per scenario, scored with
# the alarm chosen on the fit seeds, and writes that profile to WORKDIR/fitted_<robot>.yaml.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN="${1:-target/release/robot-vitals}"
WORK="${2:-alarm_work}"
ROBOT="${3:-husky}"
ROBOT_FLAG=()
if [ "$ROBOT" != husky ]; then ROBOT_FLAG=(--robot "$ROBOT"); fi
SCENARIOS=(stuck uneven-terrain laser-noise high-friction away-from-goal "laser-noise,uneven-terrain")
mkdir -p "$WORK"
i=0
for s in "${SCENARIOS[@]}"; do
  name="${s//,/+}"
  for set in fit test; do
    if [ "$set" = fit ]; then seed=$((1000 + 100 * i)); else seed=$((5000 + 100 * i)); fi
    dir="$WORK/$ROBOT/$set/$name"
    [ -f "$dir/experiment.csv" ] || "$BIN" simulate "${ROBOT_FLAG[@]}" --experiment "$dir" --scenario "$s" --trials 5 --seed "$seed" >/dev/null
  done
  i=$((i + 1))
done
# Nominal: every level-0 run of the fit set but the mixed one's (whose noise is on at every
# level); degraded: every other run, with its fault windows.
mapfile -t NOMINAL < <(find "$WORK/$ROBOT/fit" -path '*_0.00/*' -o -path '*_0s/*' -o -path '*noise_0.000/*' | grep -v '+' | grep '\.mcap$' | sort)
mapfile -t DEGRADED < <(find "$WORK/$ROBOT/fit" -name '*.mcap' | sort | grep -v -F -x -f <(printf '%s\n' "${NOMINAL[@]}"))
# The robot's vital constants stay as its shipped profile has them (the Husky's are the paper's,
# the TurtleBot's are fitted by scripts/fit_turtlebot.sh); only the alarm is chosen here.
# The profile file of this checkout (not the one built into the binary, which may be older).
"$BIN" fit "${NOMINAL[@]}" --degraded "${DEGRADED[@]}" --base "$ROOT/profiles/$ROBOT.yaml" --alarm --alarm-only --out "$WORK/fitted_$ROBOT.yaml"
for s in "${SCENARIOS[@]}"; do
  name="${s//,/+}"
  echo "== $ROBOT, $name (held out: the test seeds)"
  "$BIN" evaluate "$WORK/$ROBOT/test/$name" --profile "$WORK/fitted_$ROBOT.yaml" --out "$WORK/eval_${ROBOT}_$name.json"
done
