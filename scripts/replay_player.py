#!/usr/bin/env python3
"""Plays a bag for a replay launch, then ends the launch cleanly.

    replay_player.py [--stop NODE ...] [--wait NODE ...] [--end-launch] [--linger S] -- ROSBAG_PLAY_ARGS...

Runs `rosbag play ROSBAG_PLAY_ARGS`. When it ends: waits --linger seconds (default 1: the last frames are
processed), asks each --stop node to shut down (`rosnode kill`), waits until each --wait node has ended by itself
(at most 60 s; e.g. an evaluator printing its summary), and with --end-launch interrupts the roslaunch that
started it, as Ctrl-C would. The launch then ends with its usual "shutting down" lines instead of a red
"REQUIRED process [player] has died!" (roslaunch's only other way to end when a process exits). Exits with
rosbag's status.
"""
import os
import signal
import subprocess
import sys
import time


def running_nodes():
    out = subprocess.run(["rosnode", "list"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                         universal_newlines=True).stdout
    return set(out.split())


def parent_is_roslaunch():
    try:
        with open("/proc/%d/cmdline" % os.getppid(), "rb") as f:
            return b"roslaunch" in f.read()
    except OSError:
        return False


def main(argv):
    # roslaunch appends __name:=... and __log:=...; remappings are not for this wrapper either.
    argv = [a for a in argv if ":=" not in a]
    stop, wait, end_launch, linger = [], [], False, 1.0
    if "--" not in argv:
        sys.stderr.write("replay_player.py: usage: replay_player.py [--stop NODE ...] [--wait NODE ...] [--end-launch] "
                         "[--linger S] -- ARGS...\n")
        return 2
    split = argv.index("--")
    own, play = argv[:split], argv[split + 1:]
    i = 0
    while i < len(own):
        if own[i] == "--stop" and i + 1 < len(own):
            stop.append(own[i + 1])
            i += 2
        elif own[i] == "--wait" and i + 1 < len(own):
            wait.append(own[i + 1])
            i += 2
        elif own[i] == "--end-launch":
            end_launch = True
            i += 1
        elif own[i] == "--linger" and i + 1 < len(own):
            linger = float(own[i + 1])
            i += 2
        else:
            sys.stderr.write("replay_player.py: unknown argument '%s'\n" % own[i])
            return 2
    rc = subprocess.call(["rosbag", "play"] + play)
    time.sleep(linger)
    for node in stop:
        subprocess.call(["rosnode", "kill", node], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60.0
    while wait and time.time() < deadline and running_nodes() & set(wait):
        time.sleep(0.5)
    if end_launch and parent_is_roslaunch():
        os.kill(os.getppid(), signal.SIGINT)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
