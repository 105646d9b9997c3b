# Runs inside Blender for tests/pipeline/test_blender.py: measures what the imported sequence
# shows at each frame and writes it as JSON; test_blender.py compares it with the files.
#
#   blender -b --factory-startup --python blender_check.py -- import RUN SCRIPT_DIR OUT.json
#       imports RUN's meshes with the add-on, steps the timeline, renders with and without
#       the velocity attribute (motion blur), saves RUN/check.blend
#   blender -b -y RUN/check.blend --python blender_check.py -- reopen OUT.json
#       the saved file, reopened without the add-on: does the sequence still follow the timeline?
#   blender -b --factory-startup --python blender_check.py -- formats SCRIPT_DIR OUT.json DIR...
#       each folder (glb, obj, stl frames) imported through the add-on's File > Import operator
#   blender -b --factory-startup --python blender_check.py -- image PNG OUT.json
#       how much of a rendered image is not background
import json
import os
import sys

import bpy
import numpy as np


def read_ply_oracle(path):
    """The test's own reader of tait's binary PLY (independent of the add-on's): vertex block."""
    with open(path, "rb") as f:
        names, count, in_vertex = [], 0, False
        assert f.readline().strip() == b"ply"
        while True:
            words = f.readline().split()
            if words[0] == b"element":
                in_vertex = words[1] == b"vertex"
                count = int(words[2]) if in_vertex else count
            elif words[0] == b"property" and in_vertex:
                assert words[1] == b"float", path
                names.append(words[2].decode())
            elif words[0] == b"end_header":
                break
        block = np.frombuffer(f.read(count * 4 * len(names)), "<f4").reshape(count, len(names))
    return {n: block[:, k] for k, n in enumerate(names)}


def shown(ob):
    me = ob.data
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    smooth = np.empty(len(me.polygons), bool)
    me.polygons.foreach_get("use_smooth", smooth)
    out = {"frame_shown": ob.get("tait_shown"), "vertices": len(me.vertices), "triangles": len(me.polygons),
           "bounds_min": co.min(0).tolist() if len(co) else None,
           "bounds_max": co.max(0).tolist() if len(co) else None,
           "custom_normals": bool(me.has_custom_normals), "all_smooth": bool(smooth.all()),
           "materials": [m.name for m in me.materials if m]}
    attr = me.attributes.get("velocity")
    out["velocity_attribute"] = attr is not None and attr.data_type == "FLOAT_VECTOR" and attr.domain == "POINT"
    return out, co, attr


def render_pixels(path, scene):
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    px = np.array(image.pixels[:], np.float32).reshape(image.size[1], image.size[0], 4)[..., :3]
    bpy.data.images.remove(image)
    return px


def check_import(run, script_dir, out_path):
    sys.path.insert(0, script_dir)
    import tait_blender
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    ob, _ = tait_blender.import_sequence(os.path.join(run, "mesh"))
    scene = bpy.context.scene
    result = {"frame_start": scene.frame_start, "frame_end": scene.frame_end,
              "fps": scene.render.fps / scene.render.fps_base, "frames": {}}
    order = list(range(scene.frame_start, scene.frame_end + 1))
    for f in order + order[::-1][1:4]:  # forwards, then a few steps back
        scene.frame_set(f)
        info, co, attr = shown(ob)
        path = os.path.join(run, "mesh", "frame_%05d.ply" % f)
        ply = read_ply_oracle(path)
        file_xyz = np.stack([ply["x"], ply["y"], ply["z"]], 1)
        info["positions_max_difference"] = float(np.abs(co - file_xyz).max()) if len(co) == len(file_xyz) else None
        if attr is not None and len(co) == len(file_xyz):
            vel = np.empty(len(co) * 3, np.float32)
            attr.data.foreach_get("vector", vel)
            file_v = np.stack([ply["vx"], ply["vy"], ply["vz"]], 1)
            info["velocity_max_difference"] = float(np.abs(vel.reshape(-1, 3) - file_v).max())
            info["velocity_max_magnitude"] = float(np.linalg.norm(file_v, axis=1).max())
        if ob.data.has_custom_normals and len(co) == len(file_xyz):
            # the split normals Blender shades with against the file's vertex normals
            me = ob.data
            me.calc_normals_split()
            loops = np.empty(len(me.loops) * 3, np.float32)
            me.loops.foreach_get("normal", loops)
            index = np.empty(len(me.loops), np.int32)
            me.loops.foreach_get("vertex_index", index)
            file_n = np.stack([ply["nx"], ply["ny"], ply["nz"]], 1)[index]
            file_n /= np.linalg.norm(file_n, axis=1, keepdims=True)
            cosine = np.clip((loops.reshape(-1, 3) * file_n).sum(1), -1, 1)
            degrees = np.degrees(np.arccos(cosine))
            info["normal_max_degrees"] = float(degrees.max())
            info["normal_p999_degrees"] = float(np.percentile(degrees, 99.9))
        result["frames"].setdefault(str(f), info)
        result.setdefault("visits", []).append([f, info["frame_shown"], info["vertices"]])
    result["handler_attached"] = any(getattr(h, "__name__", "") == "tait_frame_change"
                                     for h in bpy.app.handlers.frame_change_pre)

    # Motion blur: the same frame rendered with the file's velocities and with them zeroed
    # (the attribute kept, so the renders differ only by the motion the velocities give).
    tait_blender.setup_stage(ob, (200, 120), 4)
    scene.frame_set(scene.frame_end)
    blurred = render_pixels(os.path.join(run, "blur_on.png"), scene)
    attr = ob.data.attributes.get("velocity")
    if attr is not None:
        attr.data.foreach_set("vector", np.zeros(len(attr.data) * 3, np.float32))
        still = render_pixels(os.path.join(run, "blur_off.png"), scene)
        result["blur_changed_pixels"] = float((np.abs(blurred - still).sum(-1) > 0.1).mean())
    else:
        result["blur_changed_pixels"] = 0.0
    scene.frame_set(scene.frame_start)  # reload (the velocities back) before saving
    scene.frame_set(scene.frame_start + 2)
    tait_blender.embed_script()
    blend = os.path.join(run, "check.blend")
    tait_blender.remember_relative_paths(blend)  # as tait blender saves: the run can move
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1)


def check_reopen(out_path):
    """Per tait object of the opened file: what it shows at opening and at each frame."""
    scene = bpy.context.scene
    obs = sorted((o for o in scene.objects if "tait_dir" in o), key=lambda o: o.name)
    result = {"objects": [o.name for o in obs], "frame_at_open": scene.frame_current,
              "handler_attached": any(getattr(h, "__name__", "") == "tait_frame_change"
                                      for h in bpy.app.handlers.frame_change_pre),
              "shown_at_open": {o.name: shown(o)[0] for o in obs}, "frames": {o.name: {} for o in obs}}
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        for o in obs:
            result["frames"][o.name][str(f)] = shown(o)[0]
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1)


def check_formats(script_dir, out_path, *folders):
    """Each folder imported through the add-on's operator (File > Import > tait mesh sequence)."""
    sys.path.insert(0, script_dir)
    import tait_blender
    tait_blender.register()
    scene = bpy.context.scene
    result = {}
    for folder in folders:
        for ob in list(bpy.data.objects):
            bpy.data.objects.remove(ob)
        status = bpy.ops.import_scene.tait_sequence(directory=folder)
        obs = [o for o in scene.objects if "tait_dir" in o]
        frames = {}
        for f in range(scene.frame_start, scene.frame_end + 1):
            scene.frame_set(f)
            frames[str(f)] = shown(obs[0])[0] if obs else None
        result[folder] = {"status": sorted(status), "objects": len(obs), "frames": frames,
                          "format": obs[0]["tait_ext"] if obs else None}
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1)


def check_image(png, out_path):
    image = bpy.data.images.load(png)
    px = np.array(image.pixels[:], np.float32).reshape(image.size[1], image.size[0], 4)[..., :3]
    background = np.median(px.reshape(-1, 3), axis=0)
    result = {"width": image.size[0], "height": image.size[1],
              "not_background": float((np.abs(px - background).sum(-1) > 0.15).mean()),
              "std": float(px.std())}
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1)


args = sys.argv[sys.argv.index("--") + 1:]
if args[0] == "import":
    check_import(*args[1:])
elif args[0] == "reopen":
    check_reopen(*args[1:])
elif args[0] == "formats":
    check_formats(*args[1:])
elif args[0] == "image":
    check_image(*args[1:])
else:
    raise SystemExit("blender_check.py: unknown mode " + args[0])
