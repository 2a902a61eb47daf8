#!/usr/bin/env python3
"""Stereo scenes of a ball marker from an independent ray tracer (POV-Ray), for tests and benchmarks on images
this package did not render.

    scripts/povray_scenes.py OUT_DIR [--model config/model_4ball.yaml] [--poses static|drift|random]
                             [--count N] [--seed S] [--antialias]

Writes OUT_DIR/left_NNNN.png, right_NNNN.png (640x480, the rectified rig of `render`: f = 600 px, principal
point (319.5, 239.5), 0.1 m baseline), left.yaml and right.yaml (camera_calibration_parsers' format) and
ground_truth.json (the marker in the left optical frame: t_m, q_xyzw), the layout `render` writes, so `estimate`,
`accuracy`-style checks and the tests read either. The scene is POV-Ray's own: Phong-shaded plastic balls with
highlights under two lights, a textured room (a wall of granite-like greys, a wooden floor, a side wall), the
balls' hues taken from the model's colour windows. No noise, no JPEG: a consumer adds its own per frame.

--poses static: one pose (0.7 m ahead, turned 10 degrees), `count` times the same; drift: a slow drift from
there (about 0.3 mm and 0.03 degrees per frame); random: poses 0.55-1.0 m ahead tilted up to 40 degrees.
POV-Ray runs once per image (about 0.5 s each at 640x480, no antialiasing). Needs Debian's `povray`.
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

W, H, F, CX, CY, BASELINE = 640, 480, 600.0, 319.5, 239.5, 0.1


def load_model(path):
    """The spheres (name, colour, centre, radius) and colour windows of a model YAML, read without a YAML
    library: the package's models keep one sphere or colour per line (flow maps)."""
    colors, spheres = {}, []
    section = None
    for raw in open(path):
        line = raw.split("#", 1)[0].rstrip()
        if not line.strip():
            continue
        if not line.startswith(" "):
            section = line.split(":", 1)[0].strip()
            continue
        body = line.strip()
        if section == "colors" and ":" in body:
            name, rest = body.split(":", 1)
            hue = rest.split("hue_deg:", 1)[1].split("[", 1)[1].split("]", 1)[0]
            lo, hi = (float(x) for x in hue.split(","))
            colors[name.strip()] = (lo, hi)
        elif section == "spheres" and body.startswith("-"):
            def field(key):
                return body.split(key + ":", 1)[1]
            color = field("color").split(",", 1)[0].strip()
            center = [float(x) for x in field("center").split("[", 1)[1].split("]", 1)[0].split(",")]
            radius = float(field("radius").split("}", 1)[0].split(",", 1)[0])
            spheres.append((color, center, radius))
    if not spheres:
        sys.exit(f"povray_scenes.py: no spheres in {path}")
    return colors, spheres


def hue_mid(lo, hi):
    span = (hi - lo) % 360.0
    return (lo + span / 2.0) % 360.0


def hsv_rgb(h, s, v):
    h = (h % 360.0) / 60.0
    i = int(h)
    f = h - i
    p, q, t = v * (1 - s), v * (1 - s * f), v * (1 - s * (1 - f))
    return [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i % 6]


def quat_axis_angle(axis, deg):
    n = math.sqrt(sum(a * a for a in axis))
    s = math.sin(math.radians(deg) / 2.0)
    return [axis[0] / n * s, axis[1] / n * s, axis[2] / n * s, math.cos(math.radians(deg) / 2.0)]


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


def rotate(q, p):
    x, y, z, w = q
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return [sum(r[i][j] * p[j] for j in range(3)) for i in range(3)]


def poses(kind, count, seed):
    base_t = [0.02, -0.015, 0.7]
    base_q = quat_axis_angle([0.3, 1.0, 0.1], 10.0)
    rng = random.Random(seed)
    out = []
    for i in range(count):
        if kind == "static":
            out.append((list(base_t), list(base_q)))
        elif kind == "drift":
            t = [base_t[0] + 0.0003 * i, base_t[1] - 0.0001 * i, base_t[2] + 0.0002 * i]
            out.append((t, quat_mul(quat_axis_angle([0.2, 0.1, 1.0], 0.03 * i), base_q)))
        else:
            for _ in range(1000):
                z = rng.uniform(0.55, 1.0)
                t = [rng.uniform(-0.18, 0.18) * z, rng.uniform(-0.12, 0.12) * z, z]
                q = quat_axis_angle([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3)],
                                    rng.uniform(0.0, 40.0))
                u = F * t[0] / z + CX, F * t[1] / z + CY
                if 60 < u[0] < W - 60 - F * BASELINE / z and 60 < u[1] < H - 60:
                    break
            out.append((t, q))
    return out


def scene(colors, spheres, t, q, cam_x):
    """POV-Ray is left-handed with y up: a point (x, y, z) of the optical frame (y down) is <x, -y, z>."""
    obj = []
    for color, c, r in spheres:
        lo, hi = colors[color]
        rgb = hsv_rgb(hue_mid(lo, hi), 0.85, 0.9)
        p = rotate(q, c)
        p = [p[i] + t[i] for i in range(3)]
        obj.append(f"sphere {{ <{p[0]:.9f}, {-p[1]:.9f}, {p[2]:.9f}>, {r:.6f}\n"
                   f"  texture {{ pigment {{ color rgb <{rgb[0]:.4f}, {rgb[1]:.4f}, {rgb[2]:.4f}> }}\n"
                   f"    finish {{ ambient 0.12 diffuse 0.75 phong 0.6 phong_size 60 }} }} }}")
    return f"""#version 3.7;
global_settings {{ assumed_gamma 1.0 max_trace_level 5 }}
camera {{ perspective location <{cam_x:.6f}, 0, 0> direction <0, 0, 1> right <{W / F:.9f}, 0, 0>
         up <0, {H / F:.9f}, 0> sky <0, 1, 0> look_at <{cam_x:.6f}, 0, 1> }}
light_source {{ <-0.8, 1.2, -0.4> color rgb <1.0, 0.97, 0.92> }}
light_source {{ <1.5, 0.6, 0.2> color rgb <0.35, 0.38, 0.42> shadowless }}
// the back wall: granite-like greys, a little warm
plane {{ z, 2.2 texture {{ pigment {{ granite color_map {{ [0 color rgb <0.42, 0.40, 0.37>]
  [0.6 color rgb <0.55, 0.53, 0.50>] [1 color rgb <0.30, 0.30, 0.31>] }} scale 0.4 }}
  finish {{ ambient 0.25 diffuse 0.6 }} }} }}
// a wooden floor 0.45 m below the cameras, and a pale side wall on the left
plane {{ y, -0.45 texture {{ pigment {{ wood color_map {{ [0 color rgb <0.48, 0.40, 0.33>]
  [1 color rgb <0.36, 0.31, 0.27>] }} turbulence 0.3 scale 0.15 rotate <90, 0, 10> }}
  finish {{ ambient 0.2 diffuse 0.6 specular 0.1 }} }} }}
plane {{ x, -0.9 texture {{ pigment {{ bozo color_map {{ [0 color rgb <0.60, 0.60, 0.62>]
  [1 color rgb <0.50, 0.51, 0.55>] }} scale 0.2 }} finish {{ ambient 0.25 diffuse 0.6 }} }} }}
{chr(10).join(obj)}
"""


def camera_yaml(name, tx):
    return f"""image_width: {W}
image_height: {H}
camera_name: {name}
camera_matrix:
  rows: 3
  cols: 3
  data: [{F:g}, 0, {CX}, 0, {F:g}, {CY}, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [{F:g}, 0, {CX}, {tx:g}, 0, {F:g}, {CY}, 0, 0, 0, 1, 0]
"""


def main():
    here = os.path.dirname(os.path.realpath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--model", default=os.path.join(here, "..", "config", "model_4ball.yaml"))
    ap.add_argument("--poses", choices=["static", "drift", "random"], default="random")
    ap.add_argument("--count", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--antialias", action="store_true", help="POV-Ray's adaptive antialiasing (about 3x slower)")
    a = ap.parse_args()
    if a.count < 1:
        sys.exit("povray_scenes.py: --count must be at least 1")
    colors, spheres = load_model(a.model)
    os.makedirs(a.out, exist_ok=True)
    frames = []
    rendered = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, (t, q) in enumerate(poses(a.poses, a.count, a.seed)):
            entry = {"frame": i, "left": f"left_{i:04d}.png", "right": f"right_{i:04d}.png", "t_m": t, "q_xyzw": q}
            frames.append(entry)
            for side, cam_x in (("left", 0.0), ("right", BASELINE)):
                out = os.path.join(a.out, entry[side])
                key = (side, tuple(t), tuple(q))
                if key in rendered:  # a static scene: one render per camera, copied
                    with open(rendered[key], "rb") as src, open(out, "wb") as dst:
                        dst.write(src.read())
                    continue
                pov = os.path.join(tmp, "scene.pov")
                with open(pov, "w") as f:
                    f.write(scene(colors, spheres, t, q, cam_x))
                cmd = ["povray", f"+I{pov}", f"+O{out}", f"+W{W}", f"+H{H}", "+FN", "-D", "-V", "+Q9",
                       "+A0.1 +AM2 +R3" if a.antialias else "-A"]
                cmd = [c for part in cmd for c in part.split(" ")]
                r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                if r.returncode != 0 or not os.path.exists(out):
                    sys.exit(f"povray_scenes.py: povray failed on frame {i} ({side}):\n{r.stderr[-2000:]}")
                rendered[key] = out
    with open(os.path.join(a.out, "left.yaml"), "w") as f:
        f.write(camera_yaml("left", 0.0))
    with open(os.path.join(a.out, "right.yaml"), "w") as f:
        f.write(camera_yaml("right", -F * BASELINE))
    with open(os.path.join(a.out, "ground_truth.json"), "w") as f:
        json.dump({"fps": 30.0, "frame_id": "marker", "renderer": "povray", "poses": a.poses, "frames": frames},
                  f, indent=2)
    print(f"povray_scenes.py: {len(frames)} pairs ({a.poses}) in {a.out}")


if __name__ == "__main__":
    main()
