#!/usr/bin/env bash
# The demo from a fresh clone: installs what is missing, builds, replays the bundled sample bag through the
# nodelet (headless) and prints a summary against ground truth. `--rviz` also opens rviz (installs it when
# missing; needs a display). `--offline` runs the ROS-free CLI on rendered pairs instead. `--servo` closes the
# loop in simulation (simulated camera, estimator, PBVS servo; 10 s simulated from 150 mm / 25 degrees off) and
# prints its convergence summary, with a plot in ../stereo_ga_pose_ws/servo_demo.png.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mode=bag
for a in "$@"; do
  case "$a" in
    --rviz) mode=rviz ;;
    --offline) mode=offline ;;
    --servo) mode=servo ;;
    *) echo "usage: $0 [--rviz|--offline|--servo]" >&2; exit 2 ;;
  esac
done
[ "$mode" = rviz ] && PACKAGES+=(rviz)
[ "$mode" = servo ] && PACKAGES+=(python3-matplotlib)
install_deps
build
ensure_ros_hostname

if [ "$mode" = offline ]; then
  OUT="$WS/demo"
  rm -rf "$OUT"
  "$BIN/render" --model "$REPO/config/model_4ball.yaml" --out "$OUT" --count "${COUNT:-8}" --seed "${SEED:-1}"
  pairs=()
  for i in $(seq 0 $(( ${COUNT:-8} - 1 ))); do
    pairs+=("$(printf '%s/left_%04d.png' "$OUT" "$i")" "$(printf '%s/right_%04d.png' "$OUT" "$i")")
  done
  "$BIN/estimate" --left-info "$OUT/left.yaml" --right-info "$OUT/right.yaml" --model "$REPO/config/model_4ball.yaml" \
    --params "$REPO/config/stereo_ga_pose.yaml" "${pairs[@]}" >"$OUT/estimates.jsonl"
  /usr/bin/python3 - "$OUT" <<'PY'
import json, math, sys
out = sys.argv[1]
gt = json.load(open(out + "/ground_truth.json"))["frames"]
est = [json.loads(l) for l in open(out + "/estimates.jsonl")]
def angle(a, b):
    d = abs(sum(x * y for x, y in zip(a, b)))
    return math.degrees(2 * math.acos(min(1.0, d)))
print("frame  ok   error_mm  error_deg  fitness   ms")
errs = []
for e, g in zip(est, gt):
    t = math.dist(e["t_m"], g["t_m"]) * 1000
    r = angle(e["q_xyzw"], g["q_xyzw"])
    errs.append((t, r, e["ok"], e["ms"]))
    print(f"{e['frame']:5d}  {'yes' if e['ok'] else 'no ':3s}  {t:8.2f}  {r:9.2f}  {e['fitness']:7.3f}  {e['ms']:5.1f}")
ok = sum(1 for t, r, v, _ in errs if v and t <= 10 and r <= 5)
ms = sorted(x[3] for x in errs)
print(f"{ok}/{len(errs)} pairs within 10 mm and 5 deg; median {ms[len(ms)//2]:.1f} ms per pair")
PY
  exit 0
fi

if [ "$mode" = servo ]; then
  bag="$WS/servo_demo.bag"
  echo ">> the simulated closed loop: sim_stereo_camera -> stereo_ga_pose -> pbvs_servo (log: $WS/servo_demo.log)" >&2
  rc=0
  roslaunch stereo_ga_pose servo_demo.launch bag:="$bag" >"$WS/servo_demo.log" 2>&1 || rc=$?
  if [ ! -s "$bag" ]; then
    echo "!! the servo demo recorded nothing (roslaunch exit status $rc)" >&2
    show_tail "$WS/servo_demo.log" 60
    exit 1
  fi
  exec /usr/bin/python3 "$REPO/scripts/plot_servo.py" "$bag" "$WS/servo_demo.png"
fi

if [ "$mode" = rviz ]; then
  echo ">> replaying the sample bag in a loop with rviz (Ctrl-C to stop)" >&2
  exec roslaunch stereo_ga_pose replay.launch rviz:=true loop:=true
fi
echo ">> replaying $REPO/rosbag/sample.bag through the stereo_ga_pose nodelet (log: $WS/demo.log)" >&2
# Not a pipeline: under pipefail a failing roslaunch would end the script before its cause is printed.
rc=0
roslaunch stereo_ga_pose demo.launch >"$WS/demo.log" 2>&1 || rc=$?
sed -n '/=== stereo_ga_pose replay summary ===/,/^covariance (NEES/p' "$WS/demo.log"
if ! grep -q "=== stereo_ga_pose replay summary ===" "$WS/demo.log"; then
  echo "!! the demo printed no summary (roslaunch exit status $rc)" >&2
  show_tail "$WS/demo.log" 60
  exit 1
fi
# The launch ends by itself once the bag is over: no process may die on the way (a red "has died!").
if [ "$rc" -ne 0 ] || grep -q "has died" "$WS/demo.log"; then
  echo "!! the demo launch did not end cleanly (roslaunch exit status $rc):" >&2
  grep -n "has died\|ERROR" "$WS/demo.log" >&2 || true
  exit 1
fi
