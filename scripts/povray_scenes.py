#!/usr/bin/env python3
"""Stereo scenes of a ball marker from an independent ray tracer (POV-Ray), for tests and benchmarks on images
this package did not render.

    scripts/povray_scenes.py OUT_DIR [--model config/model_4ball.yaml] [--poses static|drift|random]
                             [--count N] [--seed S] [--antialias]
                             [--background room|photo_wall|photo_card|photo_same_hue|photo_dim]
                             [--photos FILE ...] [--no-marker]

Writes OUT_DIR/left_NNNN.png, right_NNNN.png (640x480, the rectified rig of `render`: f = 600 px, principal
point (319.5, 239.5), 0.1 m baseline), left.yaml and right.yaml (camera_calibration_parsers' format) and
ground_truth.json (the marker in the left optical frame: t_m, q_xyzw), the layout `render` writes, so `estimate`,
`accuracy`-style checks and the tests read either. The scene is POV-Ray's own: Phong-shaded plastic balls with
highlights under two lights, a textured room (a wall of granite-like greys, a wooden floor, a side wall), the
balls' hues taken from the model's colour windows. No noise, no JPEG: a consumer adds its own per frame.

--poses static: one pose (0.7 m ahead, turned 10 degrees), `count` times the same; drift: a slow drift from
there (about 0.3 mm and 0.03 degrees per frame); random: poses 0.55-1.0 m ahead tilted up to 40 degrees.
POV-Ray runs once per image (about 0.5 s each at 640x480, no antialiasing). Needs Debian's `povray`.

--background: `room` (the default) is the textured room above. The others put real photographs behind the
marker, each pair its own photos drawn from --photos (default: the twelve photographs of Debian's
plasma-workspace-wallpapers: water, a jetty in fog, cups, dusk, leaves, a kite, plants, a forest, a beach):
  photo_wall      a photo as the back wall, 1.2-3.0 m away, turned up to 15 degrees, the wooden floor below;
  photo_card      a photo wall and, 100-250 mm behind the marker, a photo card (0.5 m wide, tilted up to 20
                  degrees) that every ball's background ring reads;
  photo_same_hue  photo_card with, on the card behind each ball, a patch of photo texture in that ball's own hue
                  (the photo's brightness through the hue, saturation 0.55-0.9), wide enough that the ball's ring
                  lies on it in both views: only shading and outline tell the ball from what is behind it;
  photo_dim       photo_wall at 55 % light.
--no-marker leaves the balls out (the same backgrounds; ground truth still names where the marker would be).
mate-backgrounds is never used: it is kept apart as an independent check.
"""
import argparse
import concurrent.futures
import glob
import json
import math
import os
import random
import subprocess
import sys
import tempfile

W, H, F, CX, CY, BASELINE = 640, 480, 600.0, 319.5, 239.5, 0.1

# The photographs among plasma-workspace-wallpapers (the rest are drawings).
PLASMA_PHOTOS = ["BytheWater", "ColdRipple", "ColorfulCups", "DarkestHour", "EveningGlow", "FallenLeaf", "Grey",
                 "Kite", "OneStandsOut", "Path", "summer_1am", "Volna"]
BACKGROUNDS = ["room", "photo_wall", "photo_card", "photo_same_hue", "photo_dim"]


def image_size(path):
    """(width, height) of a PNG (its IHDR) or of a wallpaper named WxH.jpg."""
    if path.lower().endswith(".png"):
        with open(path, "rb") as f:
            head = f.read(24)
        return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    w, h = os.path.splitext(os.path.basename(path))[0].split("x")
    return int(w), int(h)


def default_photos():
    out = []
    for name in PLASMA_PHOTOS:
        sizes = glob.glob(f"/usr/share/wallpapers/{name}/contents/images/*x*.jpg")
        for want in ("1920x1080.jpg", "2560x1600.jpg"):
            pick = [p for p in sizes if p.endswith("/" + want)]
            if pick:
                out.append(pick[0])
                break
        else:
            if sizes:
                out.append(max(sizes, key=lambda p: image_size(p)[0]))
    return out


def check_photos(photos):
    for p in photos:
        if "mate-backgrounds" in p or "/backgrounds/mate/" in p:
            sys.exit(f"povray_scenes.py: {p} is from mate-backgrounds, which is kept apart as an independent check")
        if not os.path.exists(p):
            sys.exit(f"povray_scenes.py: --photos: no such file {p}")
        if not p.lower().endswith((".jpg", ".jpeg", ".png")):
            sys.exit(f"povray_scenes.py: --photos: {p}: POV-Ray reads JPEG or PNG only")
    return photos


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


def image_kind(path):
    """POV-Ray's name for the image's file type."""
    return "png" if path.lower().endswith(".png") else "jpeg"


def photo_box(path, w, h):
    """A photo mapped once onto a thin w x h box centred on the origin (POV-Ray's x right, y up); the caller
    closes it after its transforms."""
    return (f"box {{ <{-w / 2:.6f}, {-h / 2:.6f}, 0>, <{w / 2:.6f}, {h / 2:.6f}, 0.002>\n"
            f"  texture {{ pigment {{ image_map {{ {image_kind(path)} \"{path}\" interpolate 2 }} "
            f"translate <-0.5, -0.5, 0> scale <{w:.6f}, {h:.6f}, 1> }} finish {{ ambient 0.3 diffuse 0.65 }} }}")


def background_plan(kind, photos, t, spheres_world, rng):
    """The random choices of one pair's background (shared by its two images)."""
    if kind == "room":
        return {"kind": kind}
    plan = {"kind": kind, "light": 0.55 if kind == "photo_dim" else 1.0}
    wall = rng.choice(photos)
    plan["wall"] = {"photo": wall, "depth": rng.uniform(1.2, 3.0), "yaw": rng.uniform(-15, 15),
                    "shift": (rng.uniform(-0.15, 0.15), rng.uniform(-0.1, 0.1))}
    if kind in ("photo_card", "photo_same_hue"):
        others = [p for p in photos if p != wall] or photos
        same = kind == "photo_same_hue"
        plan["card"] = {"photo": rng.choice(others), "behind": rng.uniform(0.10, 0.25),
                        "pitch": 0.0 if same else rng.uniform(-20, 20), "yaw": 0.0 if same else rng.uniform(-20, 20),
                        "shift": (rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03))}
        if same:
            plan["patches"] = [{"photo": rng.choice(photos), "dhue": rng.uniform(-6, 6), "sat": rng.uniform(0.55, 0.9),
                                "offset": (rng.uniform(0, 0.6), rng.uniform(0, 0.6))} for _ in spheres_world]
    return plan


def background(plan, colors, spheres_world, t):
    """POV-Ray objects of the background (optical-frame positions, y flipped)."""
    if plan["kind"] == "room":
        return """// the back wall: granite-like greys, a little warm
plane { z, 2.2 texture { pigment { granite color_map { [0 color rgb <0.42, 0.40, 0.37>]
  [0.6 color rgb <0.55, 0.53, 0.50>] [1 color rgb <0.30, 0.30, 0.31>] } scale 0.4 }
  finish { ambient 0.25 diffuse 0.6 } } }
// a pale side wall on the left
plane { x, -0.9 texture { pigment { bozo color_map { [0 color rgb <0.60, 0.60, 0.62>]
  [1 color rgb <0.50, 0.51, 0.55>] } scale 0.2 } finish { ambient 0.25 diffuse 0.6 } } }
"""
    out = []
    wall = plan["wall"]
    d = wall["depth"]
    pw, ph = image_size(wall["photo"])
    w = max(1.5 * d, 1.0 * d * pw / ph)  # covers both views at any turn
    h = w * ph / pw
    out.append("// a photo as the back wall\n" + photo_box(wall["photo"], w, h) +
               f" rotate <0, {wall['yaw']:.3f}, 0> translate <{wall['shift'][0] * d + BASELINE / 2:.6f}, "
               f"{-wall['shift'][1] * d:.6f}, {d:.6f}> }}")
    if "card" in plan:
        c = plan["card"]
        zc = t[2] + c["behind"]
        # 0.5 m wide at 0.7 m (scaled with its depth), at least 0.3 m high, the photo's aspect kept.
        cpw, cph = image_size(c["photo"])
        cw = 0.5 * zc / 0.7
        chh = cw * cph / cpw
        if chh < 0.3 * zc / 0.7:
            chh = 0.3 * zc / 0.7
            cw = chh * cpw / cph
        cx, cy = t[0] + c["shift"][0] + BASELINE / 2 * c["behind"] / zc, t[1] + c["shift"][1]
        out.append("// a photo card behind the marker\n" + photo_box(c["photo"], cw, chh) +
                   f" rotate <{c['pitch']:.3f}, {c['yaw']:.3f}, 0> translate <{cx:.6f}, {-cy:.6f}, {zc:.6f}> }}")
        for (color, p, r), patch in zip(spheres_world, plan.get("patches", [])):
            # Where the rays from both cameras through the ball's centre meet the card: the patch covers the
            # ball's background ring (up to 2.5 radii) in both views.
            k = zc / p[2]
            hl = [p[0] * k, p[1] * k]
            hr = [BASELINE + (p[0] - BASELINE) * k, p[1] * k]
            ry = 2.6 * r * k
            rx = ry + abs(hl[0] - hr[0]) / 2
            mx, my = (hl[0] + hr[0]) / 2, hl[1]
            lo, hi = colors[color]
            hue = hue_mid(lo, hi) + patch["dhue"]
            dark, light = hsv_rgb(hue, patch["sat"], 0.3), hsv_rgb(hue, patch["sat"] * 0.9, 0.95)
            ox, oy = patch["offset"]
            out.append(
                f"cylinder {{ <0, 0, 0>, <0, 0, 0.001>, 1 scale <{rx:.6f}, {ry:.6f}, 1>\n"
                f"  texture {{ pigment {{ image_pattern {{ {image_kind(patch['photo'])} \"{patch['photo']}\" interpolate 2 }}\n"
                f"    color_map {{ [0 color rgb <{dark[0]:.4f}, {dark[1]:.4f}, {dark[2]:.4f}>]\n"
                f"                [1 color rgb <{light[0]:.4f}, {light[1]:.4f}, {light[2]:.4f}>] }}\n"
                f"    translate <{-ox:.3f}, {-oy:.3f}, 0> scale <{2.5 * rx:.6f}, {2.5 * ry:.6f}, 1> }}\n"
                f"    finish {{ ambient 0.3 diffuse 0.65 }} }}\n"
                f"  translate <{mx:.6f}, {-my:.6f}, {zc - 0.003:.6f}> }}")
    return "\n".join(out) + "\n"


def place(spheres, t, q):
    """The model's spheres at pose (t, q): (colour, centre in the left optical frame, radius)."""
    out = []
    for color, c, r in spheres:
        p = rotate(q, c)
        out.append((color, [p[i] + t[i] for i in range(3)], r))
    return out


def scene(colors, world, t, cam_x, plan, marker=True):
    """One camera's view of the spheres `world` (place()) with the marker origin at t in front of `plan`'s
    background. POV-Ray is left-handed with y up: a point (x, y, z) of the optical frame (y down) is <x, -y, z>."""
    obj = []
    for color, p, r in world if marker else []:
        lo, hi = colors[color]
        rgb = hsv_rgb(hue_mid(lo, hi), 0.85, 0.9)
        obj.append(f"sphere {{ <{p[0]:.9f}, {-p[1]:.9f}, {p[2]:.9f}>, {r:.6f}\n"
                   f"  texture {{ pigment {{ color rgb <{rgb[0]:.4f}, {rgb[1]:.4f}, {rgb[2]:.4f}> }}\n"
                   f"    finish {{ ambient 0.12 diffuse 0.75 phong 0.6 phong_size 60 }} }} }}")
    k = plan.get("light", 1.0)
    return f"""#version 3.7;
global_settings {{ assumed_gamma 1.0 max_trace_level 5 ambient_light rgb <{k}, {k}, {k}> }}
camera {{ perspective location <{cam_x:.6f}, 0, 0> direction <0, 0, 1> right <{W / F:.9f}, 0, 0>
         up <0, {H / F:.9f}, 0> sky <0, 1, 0> look_at <{cam_x:.6f}, 0, 1> }}
light_source {{ <-0.8, 1.2, -0.4> color rgb <{1.0 * k:.4f}, {0.97 * k:.4f}, {0.92 * k:.4f}> }}
light_source {{ <1.5, 0.6, 0.2> color rgb <{0.35 * k:.4f}, {0.38 * k:.4f}, {0.42 * k:.4f}> shadowless }}
// a wooden floor 0.45 m below the cameras
plane {{ y, -0.45 texture {{ pigment {{ wood color_map {{ [0 color rgb <0.48, 0.40, 0.33>]
  [1 color rgb <0.36, 0.31, 0.27>] }} turbulence 0.3 scale 0.15 rotate <90, 0, 10> }}
  finish {{ ambient 0.2 diffuse 0.6 specular 0.1 }} }} }}
{background(plan, colors, world, t)}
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
    ap.add_argument("--background", choices=BACKGROUNDS, default="room")
    ap.add_argument("--photos", nargs="+", help="JPEG or PNG photographs for the photo backgrounds")
    ap.add_argument("--no-marker", action="store_true", help="leave the balls out")
    a = ap.parse_args()
    if a.count < 1:
        sys.exit("povray_scenes.py: --count must be at least 1")
    colors, spheres = load_model(a.model)
    photos = []
    if a.background != "room":
        photos = check_photos(a.photos or default_photos())
        if not photos:
            sys.exit("povray_scenes.py: no photographs for --background " + a.background +
                     ": install plasma-workspace-wallpapers (Debian), or give --photos")
    bg_rng = random.Random(a.seed * 7919 + BACKGROUNDS.index(a.background))
    os.makedirs(a.out, exist_ok=True)
    frames = []
    jobs = []  # (output, scene text), one POV-Ray run each, as many at once as there are cores
    for i, (t, q) in enumerate(poses(a.poses, a.count, a.seed)):
        entry = {"frame": i, "left": f"left_{i:04d}.png", "right": f"right_{i:04d}.png", "t_m": t, "q_xyzw": q}
        world = place(spheres, t, q)
        plan = background_plan(a.background, photos, t, world, bg_rng)
        if a.background != "room":
            entry["background"] = {k: v for k, v in plan.items() if k != "kind"}
        frames.append(entry)
        for side, cam_x in (("left", 0.0), ("right", BASELINE)):
            jobs.append((os.path.join(a.out, entry[side]), scene(colors, world, t, cam_x, plan, not a.no_marker)))
    rendered = {}  # scene text -> first output: a static scene renders once per camera

    def render(job, tmp):
        out, text = job
        pov = os.path.join(tmp, os.path.basename(out) + ".pov")
        with open(pov, "w") as f:
            f.write(text)
        cmd = ["povray", f"+I{pov}", f"+O{out}", f"+W{W}", f"+H{H}", "+FN", "-D", "-V", "+Q9",
               "+A0.1 +AM2 +R3" if a.antialias else "-A"]
        cmd = [c for part in cmd for c in part.split(" ")]
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0 or not os.path.exists(out):
            return f"povray failed on {out}:\n{r.stderr[-2000:]}"
        return None

    unique = []
    for out, text in jobs:
        if text not in rendered:
            rendered[text] = out
            unique.append((out, text))
    with tempfile.TemporaryDirectory() as tmp:
        with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            for err in pool.map(lambda j: render(j, tmp), unique):
                if err:
                    sys.exit("povray_scenes.py: " + err)
    for out, text in jobs:
        if rendered[text] != out:
            with open(rendered[text], "rb") as src, open(out, "wb") as dst:
                dst.write(src.read())
    with open(os.path.join(a.out, "left.yaml"), "w") as f:
        f.write(camera_yaml("left", 0.0))
    with open(os.path.join(a.out, "right.yaml"), "w") as f:
        f.write(camera_yaml("right", -F * BASELINE))
    with open(os.path.join(a.out, "ground_truth.json"), "w") as f:
        json.dump({"fps": 30.0, "frame_id": "marker", "renderer": "povray", "poses": a.poses,
                   "background": a.background, "marker": not a.no_marker, "frames": frames}, f, indent=2)
    print(f"povray_scenes.py: {len(frames)} pairs ({a.poses}, {a.background}"
          f"{', no marker' if a.no_marker else ''}) in {a.out}")


if __name__ == "__main__":
    main()
