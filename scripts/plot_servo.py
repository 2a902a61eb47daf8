#!/usr/bin/env python3
"""Plots a servo run from a bag: translation and rotation error and the twist against time, and prints a
convergence summary.

    scripts/plot_servo.py BAG OUT.png [--state /pbvs_servo/state] [--truth /ground_truth/pose]
                          [--desired "x y z qx qy qz qw"]

The errors come from the servo's ~state (the estimated pose against ~desired_pose). When the bag also holds a
ground truth (the simulator's /ground_truth/pose), the summary and a dashed line give the true error against
--desired (default: config/servo.yaml's, 0 0 0.6 0 0 0 1). Needs python3-rosbag and python3-matplotlib.
"""
import argparse
import math
import sys

import rosbag


def quat_angle(a, b):
    d = abs(sum(x * y for x, y in zip(a, b)))
    return 2.0 * math.acos(min(1.0, d))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("out", nargs="?", help="PNG to write (none: the summary only)")
    ap.add_argument("--state", default="/pbvs_servo/state")
    ap.add_argument("--truth", default="/ground_truth/pose")
    ap.add_argument("--desired", default="0 0 0.6 0 0 0 1")
    ap.add_argument("--tolerance", default="0.001 0.2", help="translation (m) and rotation (deg) counted as converged")
    a = ap.parse_args()
    desired = [float(x) for x in a.desired.split()]
    tol_t, tol_r = (float(x) for x in a.tolerance.split())
    if len(desired) != 7:
        sys.exit("plot_servo.py: --desired needs 7 numbers \"x y z qx qy qz qw\"")

    states, truths = [], []
    try:
        bag = rosbag.Bag(a.bag)
    except Exception as e:  # rosbag raises several types for a missing or broken file
        sys.exit(f"plot_servo.py: cannot read {a.bag}: {e}")
    with bag:
        for topic, m, _ in bag.read_messages(topics=[a.state, a.truth]):
            t = m.header.stamp.to_sec()
            if topic == a.state:
                c = m.command
                states.append((t, m.state, m.enabled, m.translation_error, m.rotation_error,
                               (c.linear.x, c.linear.y, c.linear.z), (c.angular.x, c.angular.y, c.angular.z)))
            else:
                p, q = m.pose.position, m.pose.orientation
                truths.append((t, math.dist((p.x, p.y, p.z), desired[:3]),
                               quat_angle((q.x, q.y, q.z, q.w), desired[3:])))
    if not states:
        sys.exit(f"plot_servo.py: no {a.state} messages in {a.bag}")
    enabled = [s for s in states if s[2]]
    t0 = enabled[0][0] if enabled else states[0][0]

    print(f"servo run: {a.bag}, {len(states)} states from {states[0][0] - t0:.2f} to {states[-1][0] - t0:.2f} s "
          f"(t = 0: enabled)")
    words = {}
    for s in states:
        words[s[1]] = words.get(s[1], 0) + 1
    print("states: " + ", ".join(f"{k} {v}" for k, v in sorted(words.items())))
    if truths:
        after = [x for x in truths if x[0] >= t0]
        conv = next((x[0] for x in after if x[1] <= tol_t and math.degrees(x[2]) <= tol_r), None)
        last = after[-1] if after else truths[-1]
        print(f"true error at the end: {last[1] * 1000:.3f} mm, {math.degrees(last[2]):.3f} deg; converged "
              f"(within {tol_t * 1000:g} mm and {tol_r:g} deg) "
              + (f"after {conv - t0:.2f} s" if conv is not None else "never"))
    tail = [s for s in states if s[0] >= states[-1][0] - 1.0]
    v = sum(math.hypot(*s[5]) for s in tail) / max(1, len(tail))
    w = sum(math.hypot(*s[6]) for s in tail) / max(1, len(tail))
    print(f"last second: mean |v| {v * 1000:.3f} mm/s, mean |w| {math.degrees(w):.3f} deg/s")

    if not a.out:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = [s[0] - t0 for s in states]
    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    ax[0].plot(t, [s[3] * 1000 for s in states], label="|t - t*| (estimated)")
    ax[1].plot(t, [math.degrees(s[4]) for s in states], label="rotation error (estimated)")
    if truths:
        ax[0].plot([x[0] - t0 for x in truths], [x[1] * 1000 for x in truths], "--", label="true")
        ax[1].plot([x[0] - t0 for x in truths], [math.degrees(x[2]) for x in truths], "--", label="true")
    ax[0].set_ylabel("translation error (mm)")
    ax[1].set_ylabel("rotation error (deg)")
    for i, n in enumerate("xyz"):
        ax[2].plot(t, [s[5][i] * 1000 for s in states], label=f"v{n} (mm/s)")
    for i, n in enumerate("xyz"):
        ax[2].plot(t, [math.degrees(s[6][i]) for s in states], ":", label=f"w{n} (deg/s)")
    ax[2].set_ylabel("twist (camera frame)")
    ax[2].set_xlabel("time since enabled (s)")
    for x in ax:
        x.grid(True, alpha=0.3)
        x.legend(fontsize=8, loc="upper right")
    ax[0].set_yscale("symlog", linthresh=0.1)
    ax[1].set_yscale("symlog", linthresh=0.01)
    fig.suptitle("stereo_ga_pose PBVS servo")
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
