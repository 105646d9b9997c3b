#!/usr/bin/env python3
# The Blender import end to end (ctest blender.sequence): simulates the preview scene's first 10
# frames, imports them with `tait blender` and with the add-on inside Blender, and checks that the
# one object follows the timeline (vertex counts and bounds of each frame's file, as `tait info`
# reads them), shades smooth with custom normals equal to the files', carries the files'
# velocities, blurs with them, renders a non-empty image, and still follows the timeline after
# the .blend is saved and reopened without the add-on. Exits 77 (ctest: skipped) with one line
# when Blender is not installed.
import argparse
import json
import os
import shutil
import subprocess
import sys

parser = argparse.ArgumentParser()
parser.add_argument("--tait", required=True)
parser.add_argument("--source-dir", required=True)
parser.add_argument("--work", required=True)
args = parser.parse_args()

blender = shutil.which("blender")
if not blender:
    print("SKIP: blender is not installed (scripts/install-deps installs Debian's blender)")
    sys.exit(77)

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL: " + message)


def run(cmd, expect=0, env=None):
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if done.returncode != expect:
        print("$ " + " ".join(cmd))
        print(done.stdout[-3000:], done.stderr[-3000:])
        raise SystemExit(f"FAIL: exit status {done.returncode}, expected {expect}: {cmd[1:3]}")
    return done


def blender_check(*extra, blend=None, trust=False):
    # --factory-startup: no add-on the user installed can stand in for the script the .blend carries
    cmd = [blender, "-b", "--factory-startup"] + (["-y"] if trust else []) + ([blend] if blend else [])
    cmd += ["--python-exit-code", "1", "--python", os.path.join(args.source_dir, "tests/pipeline/blender_check.py"), "--"]
    run(cmd + list(extra))


shutil.rmtree(args.work, ignore_errors=True)
os.makedirs(args.work)
out = os.path.join(args.work, "run")
scene = os.path.join(args.source_dir, "data/scenes/corner_dam_break_preview.json")
run([args.tait, "run", scene, "-o", out, "--frames", "10", "--quiet"])
frames = sorted(int(n[6:11]) for n in os.listdir(os.path.join(out, "mesh")) if n.endswith(".ply"))
check(frames == list(range(10)), f"the run wrote frames {frames}, expected 0..9")

# What tait's own reader (assimp) finds in each file: the oracle for what Blender shows.
files = {}
for f in frames:
    info = run([args.tait, "info", os.path.join(out, "mesh", "frame_%05d.ply" % f), "--json"]).stdout
    files[f] = json.loads(info[info.index("{"):info.rindex("}") + 1])

# 1. tait blender: import, save, render one frame headless.
png = os.path.join(args.work, "frame9.png")
done = run([args.tait, "blender", out, "--render", "9", "-o", png, "--samples", "8", "--resolution", "320x180", "--quiet"])
blend = os.path.join(out, "blender", "tait.blend")
check(done.stdout.split() == [blend, png], f"tait blender printed {done.stdout.split()}")
check(os.path.getsize(blend) > 10000, "the .blend is written")
report = json.load(open(os.path.join(out, "blender", "report.json")))
check(report["frames"] == frames and abs(report["fps"] - 30.0) < 1e-9, f"report frames/fps {report['frames']} {report['fps']}")
image = os.path.join(args.work, "image.json")
blender_check("image", png, image)
stats = json.load(open(image))
check((stats["width"], stats["height"]) == (320, 180), f"image size {stats['width']}x{stats['height']}")
# The fluid covers a good part of the frame: at least 5% of the pixels differ from the background.
check(stats["not_background"] > 0.05, f"rendered image is empty: {stats}")

# 2. The add-on inside Blender: step the timeline.
result_path = os.path.join(args.work, "import.json")
blender_check("import", out, os.path.join(args.source_dir, "scripts/blender"), result_path)
result = json.load(open(result_path))
check((result["frame_start"], result["frame_end"]) == (0, 9), f"scene range {result['frame_start']}..{result['frame_end']}")
check(abs(result["fps"] - 30.0) < 1e-9, f"scene fps {result['fps']} (the preview scene's 30)")
check(result["handler_attached"], "the frame-change handler is attached")
for f in frames:
    got, want = result["frames"][str(f)], files[f]
    check(got["frame_shown"] == f, f"frame {f}: shows file frame {got['frame_shown']}")
    check(got["vertices"] == want["vertices"] and got["triangles"] == want["triangles"],
          f"frame {f}: {got['vertices']} vertices, {got['triangles']} triangles; the file has {want['vertices']}, {want['triangles']}")
    for k in range(3):  # float32 files: the same numbers, so the bounds agree to float rounding
        check(abs(got["bounds_min"][k] - want["bounds_min"][k]) < 1e-6 and abs(got["bounds_max"][k] - want["bounds_max"][k]) < 1e-6,
              f"frame {f}: bounds {got['bounds_min']}..{got['bounds_max']} vs {want['bounds_min']}..{want['bounds_max']}")
    check(got["positions_max_difference"] == 0.0, f"frame {f}: positions differ from the file by {got['positions_max_difference']}")
    check(got["custom_normals"] and got["all_smooth"], f"frame {f}: custom normals {got['custom_normals']}, smooth {got['all_smooth']}")
    # Blender stores a custom normal as two 16-bit angles in each corner fan's own frame, so it
    # comes back slightly rounded. Measured on these frames: 99.9% of corners within 0.04 degrees,
    # the worst corner 0.45 degrees (a few fans in 150k corners, where the fan's frame is narrow).
    check(got.get("normal_p999_degrees", 99) < 0.1 and got.get("normal_max_degrees", 99) < 1.0,
          f"frame {f}: shading normals off the file's by {got.get('normal_p999_degrees')} (99.9%), {got.get('normal_max_degrees')} deg (max)")
    check(got["velocity_attribute"] and got.get("velocity_max_difference") == 0.0,
          f"frame {f}: velocity attribute {got['velocity_attribute']}, differs by {got.get('velocity_max_difference')}")
    check(got["materials"] == ["tait water"], f"frame {f}: materials {got['materials']}")
check(result["frames"]["9"]["velocity_max_magnitude"] > 1.0, "the collapsing column moves faster than 1 m/s by frame 9")
back = result["visits"][len(frames):]
check(all(v[0] == v[1] and v[2] == files[v[0]]["vertices"] for v in back), f"stepping back: {back}")
# Motion blur uses the velocities: zeroing them changes a visible share of the pixels.
check(result["blur_changed_pixels"] > 0.01, f"motion blur changed only {result['blur_changed_pixels']:.4f} of the pixels")

# 3. Saved and reopened without the add-on (Python auto-run allowed, as a trusted file).
reopen_path = os.path.join(args.work, "reopen.json")
blender_check("reopen", reopen_path, blend=os.path.join(out, "check.blend"), trust=True)
reopened = json.load(open(reopen_path))
check(len(reopened["objects"]) == 1 and reopened["handler_attached"], f"reopened: objects {reopened['objects']}, handler {reopened['handler_attached']}")
name = reopened["objects"][0] if reopened["objects"] else ""
check(reopened["shown_at_open"].get(name, {}).get("frame_shown") == 2, "reopened at the saved frame 2")
for f in frames:
    got = reopened["frames"].get(name, {}).get(str(f), {})
    check(got.get("frame_shown") == f and got.get("vertices") == files[f]["vertices"] and got.get("velocity_attribute"),
          f"reopened, frame {f}: shows {got.get('frame_shown')} with {got.get('vertices')} vertices")

# 3b. The run moved elsewhere with its .blend, with frame 5 deleted and frame 6 empty: the
# object reads the moved files (relative paths), holds frame 4 over the gap and shows nothing at 6.
moved = os.path.join(args.work, "moved")
shutil.copytree(out, moved)
os.remove(os.path.join(moved, "mesh", "frame_00005.ply"))
with open(os.path.join(moved, "mesh", "frame_00006.ply"), "wb") as f:
    f.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
            b"property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n")
blender_check("reopen", reopen_path, blend=os.path.join(moved, "check.blend"), trust=True)
reopened = json.load(open(reopen_path))
shown_moved = reopened["frames"].get(name, {})
for f in frames:
    want = 0 if f == 6 else files[4 if f == 5 else f]["vertices"]
    got = shown_moved.get(str(f), {})
    check(got.get("vertices") == want, f"moved run, frame {f}: {got.get('vertices')} vertices, expected {want}")

# 4. Rendered from the command line out of the saved file: frames 1 and 9 show different meshes.
renders = os.path.join(args.work, "cli_")
run([blender, "-b", "--factory-startup", "-y", blend, "-o", renders + "####", "-F", "PNG", "-f", "1", "-f", "9"])
for f in (1, 9):
    blender_check("image", renders + "%04d.png" % f, image)
    check(json.load(open(image))["not_background"] > 0.05, f"command-line render of frame {f} is empty")
blender_check("image", renders + "0001.png", image)
spread1 = json.load(open(image))["not_background"]
blender_check("image", renders + "0009.png", image)
spread9 = json.load(open(image))["not_background"]
# The column spreads over the floor between frames 1 and 9: it covers more of the image.
check(spread9 > 1.2 * spread1, f"frames 1 and 9 rendered from the saved file cover {spread1:.3f} and {spread9:.3f} of the image")

# 5. The particles as points beside the surface, and the other formats through the add-on's menu.
pblend = os.path.join(args.work, "particles.blend")
run([args.tait, "blender", out, "--particles", "--frames", "0:3", "--save", pblend, "--quiet"])
blender_check("reopen", reopen_path, blend=pblend, trust=True)
reopened = json.load(open(reopen_path))
check(reopened["objects"] == ["tait fluid", "tait particles"], f"particles: objects {reopened['objects']}")
for f in range(4):
    got = reopened["frames"].get("tait particles", {}).get(str(f), {})
    check(got.get("frame_shown") == f and got.get("vertices") == 16000 and got.get("velocity_attribute"),
          f"particles, frame {f}: shows {got.get('frame_shown')} with {got.get('vertices')} points (16,000 particles)")
folders = []
for fmt in ("glb", "obj", "stl"):
    folder = os.path.join(args.work, fmt)
    run([args.tait, "reconstruct", os.path.join(out, "cache"), "-o", folder, "--frames", "0:2", "--format", fmt, "--quiet"])
    folders.append(folder)
formats_path = os.path.join(args.work, "formats.json")
blender_check("formats", os.path.join(args.source_dir, "scripts/blender"), formats_path, *folders)
formats = json.load(open(formats_path))
for folder, fmt in zip(folders, ("glb", "obj", "stl")):
    got = formats[folder]
    check(got["status"] == ["FINISHED"] and got["objects"] == 1 and got["format"] == fmt, f"{fmt}: {got['status']}, {got['objects']} objects")
    for f in range(3):
        want = json.loads(run([args.tait, "info", os.path.join(folder, "frame_%05d.%s" % (f, fmt)), "--json"]).stdout)
        g = got["frames"].get(str(f)) or {}
        check(g.get("frame_shown") == f and g.get("vertices") == want["vertices"] and g.get("triangles") == want["triangles"],
              f"{fmt} frame {f}: {g.get('vertices')} vertices, {g.get('triangles')} triangles; the file has {want['vertices']}, {want['triangles']}")
        # glb and obj carry vertex normals (custom normals); glb also the velocity (tait's _VELOCITY)
        check(g.get("custom_normals") == (fmt != "stl") and g.get("all_smooth"), f"{fmt} frame {f}: custom normals {g.get('custom_normals')}")
        check(g.get("velocity_attribute") == (fmt == "glb"), f"{fmt} frame {f}: velocity attribute {g.get('velocity_attribute')}")

# 6. Errors: a missing Blender names the program (exit 1); a folder without meshes names it (exit 2).
env = dict(os.environ, PATH="/nonexistent")
env.pop("TAIT_BLENDER", None)
done = run([args.tait, "blender", out], expect=1, env=env)
check("'blender'" in done.stderr and len(done.stderr.strip().splitlines()) == 1, f"missing blender: {done.stderr!r}")
done = run([args.tait, "blender", out, "--blender", "/nonexistent/blender"], expect=2)
check("--blender" in done.stderr and len(done.stderr.strip().splitlines()) == 1, f"bad --blender: {done.stderr!r}")
done = run([args.tait, "blender", out], expect=2, env=dict(os.environ, TAIT_BLENDER="no-such-blender"))
check("TAIT_BLENDER" in done.stderr, f"bad TAIT_BLENDER: {done.stderr!r}")
done = run([args.tait, "blender", os.path.join(out, "cache")], expect=2)
check("no mesh frames" in done.stderr and "cache" in done.stderr, f"no meshes: {done.stderr!r}")
check(not os.path.exists(os.path.join(out, "cache", "blender")), "a refused OUT gets no blender folder")
done = run([args.tait, "blender", out, "--frames", "0:2", "--render", "8", "-o", os.path.join(args.work, "x.png")], expect=2)
check("--render 8" in done.stderr, f"render outside --frames: {done.stderr!r}")

if failures:
    raise SystemExit(f"{len(failures)} checks failed")
print("blender.sequence: all checks passed")
