# tait_blender.py: imports a tait mesh sequence into Blender as one object whose mesh follows
# the timeline, with smooth shading from the files' vertex normals, a water material and the
# per-vertex velocity as the "velocity" attribute Cycles reads for motion blur.
#
# Three ways to use it:
#   - as an add-on (Edit > Preferences > Add-ons > Install, then File > Import > tait mesh sequence);
#   - from the command line: blender -b --python tait_blender.py -- OUT [options] (see --help);
#   - through `tait blender OUT`, which runs the command line in a headless Blender.
#
# The object follows the timeline through a frame-change handler that swaps its mesh for the
# frame's file. A saved .blend carries this script as a registered text block, so the sequence
# still follows the timeline when the file is reopened (with Python auto-run allowed: trusted in
# the preferences, or `blender -y`) and when it is rendered from the command line
# (`blender -b -y FILE.blend -a`), with or without the add-on installed.
#
# Reads the formats tait writes (frame_%05d.ply|glb|obj|stl) with Python's standard library and
# numpy (Blender bundles it): Blender 3.4's PLY importer ignores vertex normals and its glTF importer
# drops tait's _VELOCITY attribute. Files are Y-up (tait's world, glTF's convention); the object
# carries the rotation to Blender's Z-up, so its mesh holds the files' numbers unchanged.

bl_info = {
    "name": "tait mesh sequence",
    "author": "tait",
    "version": (1, 0, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > tait mesh sequence",
    "description": "Imports a tait run's meshes as one animated object with motion blur",
    "category": "Import-Export",
}

import json
import math
import os
import re
import struct
import sys
import time

import bpy
import numpy as np
from bpy.app.handlers import persistent

TEXT_NAME = "tait_blender.py"  # the text block a saved .blend carries (registered as a module)
FRAME_RE = re.compile(r"^frame_(\d{5,})\.(ply|glb|obj|stl)$")
EXTENSIONS = ("ply", "glb", "obj", "stl")  # preferred first when a folder holds several
Y_UP_TO_Z_UP = (math.pi / 2, 0.0, 0.0)  # object rotation (x, y, z) -> (x, -z, y)
ARRAY_CACHE_FRAMES = 4  # parsed frames kept in memory, so scrubbing back and forth is quick
CAMERA_DISTANCE = 2.4  # camera distance / the sequence's bounding-box diagonal: the whole splash in view
CAMERA_AIM_HEIGHT = 0.3  # where the camera aims, as a fraction of the sequence's height


class InputError(Exception):
    """A file or an argument that cannot be used: one line naming it."""


# ---------------------------------------------------------------------------------------------
# Readers: each returns a dict with "positions" (n, 3) float32, "triangles" (m, 3) int32 and,
# when the file has them, "normals" (n, 3) (per vertex), "loop_normals" (3m, 3) (per corner) and
# "velocities" (n, 3) in m/s.

PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


def _ply_header(path, f):
    if f.readline().strip() != b"ply":
        raise InputError(f"{path}: not a PLY file (no 'ply' magic)")
    fmt, elements = None, []
    while True:
        line = f.readline()
        if not line:
            raise InputError(f"{path}: PLY header has no end_header")
        words = line.decode("ascii", "replace").split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise InputError(f"{path}: PLY property before any element")
            types = words[2:4] if words[1] == "list" else words[1:2]
            unknown = [t for t in types if t not in PLY_TYPES]
            if unknown:
                raise InputError(f"{path}: PLY property type '{unknown[0]}' is not a PLY type")
            if words[1] == "list":
                elements[-1][2].append((words[4], ("list", PLY_TYPES[words[2]], PLY_TYPES[words[3]])))
            else:
                elements[-1][2].append((words[2], PLY_TYPES[words[1]]))
        elif words[0] == "end_header":
            break
    if fmt not in ("binary_little_endian", "binary_big_endian", "ascii"):
        raise InputError(f"{path}: PLY format '{fmt}' is not supported")
    return fmt, elements


def _ply_faces_binary(path, data, offset, count, props, endian):
    """Faces of a binary PLY; the fast path reads an all-triangle list in one go."""
    if len(props) != 1 or not isinstance(props[0][1], tuple):
        raise InputError(f"{path}: PLY faces must have exactly one list property")
    _, count_t, index_t = props[0][1]
    tri = np.dtype([("n", endian + count_t), ("i", endian + index_t, (3,))])
    if offset + count * tri.itemsize <= len(data):
        block = np.frombuffer(data, tri, count, offset)
        if np.all(block["n"] == 3):
            return block["i"].astype(np.int32), offset + count * tri.itemsize
    triangles, n_size, i_size = [], np.dtype(count_t).itemsize, np.dtype(index_t).itemsize
    for _ in range(count):  # polygons: fan-triangulate
        if offset + n_size > len(data):
            raise InputError(f"{path}: PLY faces are truncated")
        n = int(np.frombuffer(data, endian + count_t, 1, offset)[0])
        if offset + n_size + n * i_size > len(data):
            raise InputError(f"{path}: PLY faces are truncated")
        idx = np.frombuffer(data, endian + index_t, n, offset + n_size)
        offset += n_size + n * i_size
        triangles += [(idx[0], idx[k], idx[k + 1]) for k in range(1, n - 1)]
    return np.array(triangles, np.int32).reshape(-1, 3), offset


def read_ply(path):
    with open(path, "rb") as f:
        fmt, elements = _ply_header(path, f)
        data = f.read()
    columns, triangles = {}, np.zeros((0, 3), np.int32)
    if fmt == "ascii":
        lines = data.decode("ascii", "replace").splitlines()
        row = 0
        for name, count, props in elements:
            rows = [l.split() for l in lines[row:row + count]]
            row += count
            if name == "vertex":
                values = np.array([[float(w) for w in r[:len(props)]] for r in rows], np.float64)
                values = values.reshape(-1, len(props))
                columns = {p[0]: values[:, k] for k, p in enumerate(props)}
            elif name == "face":
                tris = []
                for r in rows:
                    idx = [int(w) for w in r[1:1 + int(r[0])]]
                    tris += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
                triangles = np.array(tris, np.int32).reshape(-1, 3)
    else:
        endian = "<" if fmt == "binary_little_endian" else ">"
        offset = 0
        for name, count, props in elements:
            if name == "face":
                triangles, offset = _ply_faces_binary(path, data, offset, count, props, endian)
                continue
            if any(isinstance(p[1], tuple) for p in props):
                raise InputError(f"{path}: PLY element '{name}' has a list property tait cannot skip")
            dtype = np.dtype([(p[0], endian + p[1]) for p in props])
            if offset + count * dtype.itemsize > len(data):
                raise InputError(f"{path}: PLY element '{name}' is truncated")
            block = np.frombuffer(data, dtype, count, offset)
            offset += count * dtype.itemsize
            if name == "vertex":
                columns = {p[0]: block[p[0]] for p in props}
    if not all(k in columns for k in "xyz"):
        raise InputError(f"{path}: PLY vertices have no x, y, z")

    def stack(names):
        if all(n in columns for n in names):
            return np.stack([columns[n] for n in names], axis=1).astype(np.float32)
        return None

    return {"positions": stack("xyz"), "triangles": triangles, "normals": stack(("nx", "ny", "nz")),
            "velocities": stack(("vx", "vy", "vz"))}


GLB_COMPONENTS = {5120: "i1", 5121: "u1", 5122: "i2", 5123: "u2", 5125: "u4", 5126: "f4"}
GLB_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def read_glb(path):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 20 or data[:4] != b"glTF":
        raise InputError(f"{path}: not a binary glTF file (no 'glTF' magic)")
    offset, doc, binary = 12, None, b""
    while offset + 8 <= len(data):
        length, kind = struct.unpack_from("<II", data, offset)
        chunk = data[offset + 8:offset + 8 + length]
        if kind == 0x4E4F534A:
            doc = json.loads(chunk.decode("utf-8"))
        elif kind == 0x004E4942:
            binary = chunk
        offset += 8 + length
    if doc is None:
        raise InputError(f"{path}: glTF file has no JSON chunk")

    def accessor(index):
        acc = doc["accessors"][index]
        if "bufferView" not in acc or "sparse" in acc:
            raise InputError(f"{path}: glTF accessor {index} is sparse or has no bufferView")
        view = doc["bufferViews"][acc["bufferView"]]
        comp = np.dtype("<" + GLB_COMPONENTS[acc["componentType"]])
        width = GLB_WIDTH[acc["type"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        stride = view.get("byteStride", comp.itemsize * width)
        row_bytes = comp.itemsize * width
        if stride == row_bytes:
            return np.frombuffer(binary, comp, acc["count"] * width, start).reshape(-1, width)
        raw = np.frombuffer(binary, np.uint8, (acc["count"] - 1) * stride + row_bytes, start)
        rows = np.lib.stride_tricks.as_strided(raw, (acc["count"], row_bytes), (stride, 1))
        return np.ascontiguousarray(rows).view(comp).reshape(-1, width)

    parts = {"positions": [], "triangles": [], "normals": [], "velocities": []}
    base = 0
    for mesh in doc.get("meshes", []):
        for prim in mesh.get("primitives", []):
            if prim.get("mode", 4) != 4:
                raise InputError(f"{path}: glTF primitive mode {prim.get('mode')} is not triangles")
            attrs = prim["attributes"]
            pos = accessor(attrs["POSITION"]).astype(np.float32)
            idx = accessor(prim["indices"]).reshape(-1) if "indices" in prim else np.arange(len(pos))
            parts["positions"].append(pos)
            parts["triangles"].append(idx.astype(np.int64).reshape(-1, 3) + base)
            for key, name in (("normals", "NORMAL"), ("velocities", "_VELOCITY")):
                parts[key].append(accessor(attrs[name]).astype(np.float32) if name in attrs else None)
            base += len(pos)
    if not parts["positions"]:  # tait writes an empty surface as a glTF with no mesh
        return empty_mesh()
    out = {"positions": np.concatenate(parts["positions"]),
           "triangles": np.concatenate(parts["triangles"]).astype(np.int32)}
    for key in ("normals", "velocities"):
        out[key] = np.concatenate(parts[key]) if all(p is not None for p in parts[key]) else None
    return out


def read_obj(path):
    positions, normals, triangles, corner_normals = [], [], [], []
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            words = line.split()
            if not words:
                continue
            try:
                if words[0] == "v":
                    positions.append([float(w) for w in words[1:4]])
                elif words[0] == "vn":
                    normals.append([float(w) for w in words[1:4]])
                elif words[0] == "f":
                    # OBJ counts from 1; a negative index counts back from the last one read
                    corners = [c.split("/") for c in words[1:]]
                    v = [int(c[0]) for c in corners]
                    v = [i - 1 if i > 0 else len(positions) + i for i in v]
                    n = [int(c[2]) if len(c) > 2 and c[2] else 0 for c in corners]
                    n = [i - 1 if i > 0 else (len(normals) + i if i < 0 else -1) for i in n]
                    for k in range(1, len(v) - 1):
                        triangles.append((v[0], v[k], v[k + 1]))
                        corner_normals.append((n[0], n[k], n[k + 1]))
            except (ValueError, IndexError):
                raise InputError(f"{path}:{number}: cannot read '{line.strip()}'")
    pos = np.array(positions, np.float32).reshape(-1, 3)
    tris = np.array(triangles, np.int64).reshape(-1, 3)
    out = {"positions": pos, "triangles": tris.astype(np.int32), "normals": None, "velocities": None}
    cn = np.array(corner_normals, np.int64).reshape(-1)
    if normals and len(cn) and np.all(cn >= 0) and cn.max() < len(normals):
        out["loop_normals"] = np.array(normals, np.float32).reshape(-1, 3)[cn]
    return out


def read_stl(path):
    with open(path, "rb") as f:
        data = f.read()
    count = struct.unpack_from("<I", data, 80)[0] if len(data) >= 84 else -1
    if count >= 0 and len(data) == 84 + 50 * count:
        rec = np.frombuffer(data, np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count, 84)
        soup = rec["v"].reshape(-1, 3)
    else:
        text = data.decode("ascii", "replace")
        soup = np.array([[float(w) for w in l.split()[1:4]] for l in text.splitlines()
                         if l.strip().startswith("vertex")], np.float32).reshape(-1, 3)
        if len(soup) == 0:
            raise InputError(f"{path}: not an STL file (neither binary nor ASCII facets)")
    # STL is a triangle soup: weld equal positions so the surface shades smooth across triangles.
    positions, inverse = np.unique(soup, axis=0, return_inverse=True)
    return {"positions": positions.astype(np.float32), "triangles": inverse.reshape(-1, 3).astype(np.int32),
            "normals": None, "velocities": None}


def empty_mesh():
    return {"positions": np.zeros((0, 3), np.float32), "triangles": np.zeros((0, 3), np.int32),
            "normals": None, "velocities": None}


READERS = {"ply": read_ply, "glb": read_glb, "obj": read_obj, "stl": read_stl}


def read_mesh_file(path):
    ext = os.path.splitext(path)[1][1:].lower()
    if ext not in READERS:
        raise InputError(f"{path}: unknown mesh format '.{ext}' (ply, glb, obj or stl)")
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    try:
        data = READERS[ext](path)
    except InputError:
        raise
    except (KeyError, ValueError, IndexError, TypeError, struct.error, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot read it as {ext.upper()} ({type(error).__name__}: {error})")
    tris = data["triangles"]
    if len(tris) and (tris.min() < 0 or tris.max() >= len(data["positions"])):
        raise InputError(f"{path}: a triangle refers to a vertex the file does not have")
    # Blender's mesh validation removes triangles that repeat a vertex or another triangle; drop
    # them here so the mesh is valid as built (tait's own meshes have none).
    if len(tris):
        keep = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
        _, first = np.unique(np.sort(tris, axis=1), axis=0, return_index=True)
        unique = np.zeros(len(tris), bool)
        unique[first] = True
        if not np.all(keep & unique):
            keep &= unique
            data["triangles"] = tris[keep]
            if data.get("loop_normals") is not None:
                data["loop_normals"] = data["loop_normals"].reshape(-1, 3, 3)[keep].reshape(-1, 3)
    return data


# ---------------------------------------------------------------------------------------------
# Sequences: which frames a folder holds and when they are.

def find_frames(folder, ext=None):
    """{frame: path} of the folder's frame_%05d files (one format: `ext`, else the most common)."""
    if not os.path.isdir(folder):
        raise InputError(f"{folder}: no such folder")
    by_ext = {}
    for name in os.listdir(folder):
        m = FRAME_RE.match(name)
        if m:
            by_ext.setdefault(m.group(2), {})[int(m.group(1))] = os.path.join(folder, name)
    if ext is None and by_ext:
        ext = max(by_ext, key=lambda e: (len(by_ext[e]), -EXTENSIONS.index(e)))
    frames = by_ext.get(ext, {})
    if not frames:
        wanted = f"frame_*.{ext}" if ext else "frame_%05d.ply|glb|obj|stl"
        raise InputError(f"{folder}: no mesh frames ({wanted})")
    return ext, frames


def resolve_run(path):
    """(mesh folder, run folder or None) for a run's OUT, its mesh folder, or any frame folder."""
    path = os.path.abspath(path)
    if os.path.isdir(os.path.join(path, "mesh")):
        return os.path.join(path, "mesh"), path
    return path, None


def _load_json(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            return json.load(f)
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as error:
        raise InputError(f"{path}: cannot read ({error})")


def sequence_timing(mesh_folder):
    """(fps, {frame: time in s}, source) from report.json and the cache's run.json."""
    report = _load_json(os.path.join(mesh_folder, "report.json")) or {}
    candidates = [os.path.join(mesh_folder, "run.json"), os.path.join(mesh_folder, "..", "cache", "run.json")]
    for frame in report.get("frames", [])[:1]:
        if frame.get("input"):
            candidates.insert(0, os.path.join(os.path.dirname(frame["input"]), "run.json"))
    for candidate in candidates:
        run = _load_json(candidate)
        if not run or not run.get("frames"):
            continue
        times = {int(f["frame"]): float(f["time"]) for f in run["frames"] if "time" in f}
        fps = run.get("fps")
        if not fps and len(times) > 1:
            (f0, t0), (f1, t1) = min(times.items()), max(times.items())
            fps = (f1 - f0) / (t1 - t0) if t1 > t0 else None
        if fps:
            return float(fps), times, os.path.normpath(candidate)
    return 24.0, {}, None


# ---------------------------------------------------------------------------------------------
# Building meshes and following the timeline.

_array_cache = {}  # (path, mtime) -> parsed arrays, at most ARRAY_CACHE_FRAMES entries


def _cached_read(path):
    key = (path, os.path.getmtime(path))
    if key not in _array_cache:
        while len(_array_cache) >= ARRAY_CACHE_FRAMES:
            _array_cache.pop(next(iter(_array_cache)))
        _array_cache[key] = read_mesh_file(path)
    return _array_cache[key]


def build_mesh(name, data, points_only=False):
    """A Blender mesh holding the file's numbers: positions, triangles, custom split normals
    from the file's normals (smooth shading as the reconstruction computed it) and the
    per-vertex "velocity" attribute (m/s), which Cycles reads for motion blur."""
    pos, tris = data["positions"], data["triangles"]
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(pos))
    me.vertices.foreach_set("co", pos.ravel())
    if not points_only and len(tris):
        me.loops.add(tris.size)
        me.loops.foreach_set("vertex_index", tris.ravel())
        me.polygons.add(len(tris))
        me.polygons.foreach_set("loop_start", np.arange(0, tris.size, 3, dtype=np.int32))
        me.polygons.foreach_set("loop_total", np.full(len(tris), 3, np.int32))
        me.polygons.foreach_set("use_smooth", np.ones(len(tris), bool))
    me.update(calc_edges=True)
    if not points_only and len(tris):
        if data.get("normals") is not None:
            me.use_auto_smooth = True  # Blender 3.x uses custom normals only with auto smooth
            me.auto_smooth_angle = math.pi
            me.normals_split_custom_set_from_vertices(data["normals"].astype(np.float64).tolist())
        elif data.get("loop_normals") is not None:
            me.use_auto_smooth = True
            me.auto_smooth_angle = math.pi
            me.normals_split_custom_set(data["loop_normals"].astype(np.float64).tolist())
    if data.get("velocities") is not None:
        attr = me.attributes.new("velocity", "FLOAT_VECTOR", "POINT")
        attr.data.foreach_set("vector", data["velocities"].ravel())
    return me


def frame_for_time(ob, frame):
    """The file frame shown at a timeline frame: that frame's file; where it is missing, the
    latest earlier one; before the first file, the first."""
    frames = list(ob["tait_frames"])
    earlier = [f for f in frames if f <= frame] or frames[:1]
    for f in reversed(earlier):  # files deleted since the import count as missing too
        if os.path.exists(frame_path(ob, f)):
            return f
    return earlier[-1]


def sequence_folder(ob):
    """The folder of the object's files: relative to the .blend when it is there (the run moved
    with its .blend), else the absolute path it was imported from."""
    for key in ("tait_dir_relative", "tait_dir"):
        path = ob.get(key)
        usable = path and (bpy.data.filepath or not path.startswith("//"))  # "//" needs a .blend
        if usable:
            folder = bpy.path.abspath(path)
            if os.path.isdir(folder):
                return folder
    return bpy.path.abspath(ob["tait_dir"])


def frame_path(ob, frame):
    return os.path.join(sequence_folder(ob), "frame_%05d.%s" % (frame, ob["tait_ext"]))


def remember_relative_paths(filepath):
    """Stores each sequence's folder relative to `filepath` (the .blend being written)."""
    for ob in bpy.data.objects:
        if "tait_dir" in ob:
            ob["tait_dir_relative"] = bpy.path.relpath(sequence_folder(ob), start=os.path.dirname(filepath))


def show_frame(ob, frame):
    """Swaps the object's mesh for the frame's; the old mesh is freed when nothing else uses it."""
    if ob.get("tait_shown") == frame and ob.data and ob.data.get("tait_frame") == frame:
        return
    failure = None
    try:
        data = _cached_read(frame_path(ob, frame))
    except (InputError, OSError) as error:
        data, failure = empty_mesh(), error  # show nothing rather than a stale frame
    me = build_mesh("%s_frame_%05d" % (ob.name, frame), data,
                    ob.get("tait_kind") == "particles")
    me["tait_frame"] = frame
    material = bpy.data.materials.get(ob.get("tait_material", ""))
    if material:
        me.materials.append(material)
    old = ob.data
    ob.data = me
    ob["tait_shown"] = frame
    if old is not None and old.users == 0:
        bpy.data.meshes.remove(old)
    if failure is not None:
        raise failure  # the caller reports it, with the file named


@persistent
def tait_frame_change(scene, depsgraph=None):
    # The whole frame's file, also at the subframes Cycles visits for motion blur: the blur
    # comes from the velocity attribute, not from the neighbouring frames' meshes.
    for ob in scene.objects:
        if "tait_dir" in ob and ob.type == "MESH":
            try:
                show_frame(ob, frame_for_time(ob, scene.frame_current))
            except (InputError, OSError) as error:
                print(f"tait: {ob.name}: {error}", file=sys.stderr)


@persistent
def tait_save_post(*_):
    # Blender 3.4 does not tell save_pre where the file goes; after a save the relative paths
    # are updated, and the next save keeps them (the absolute ones still work meanwhile).
    if bpy.data.filepath:
        remember_relative_paths(bpy.data.filepath)


HANDLERS = (("frame_change_pre", tait_frame_change), ("save_post", tait_save_post))


def attach_handlers():
    """Adds the handlers once (idempotent across reloads and copies of this module)."""
    detach_handlers()
    for kind, function in HANDLERS:
        getattr(bpy.app.handlers, kind).append(function)


def detach_handlers():
    for kind, function in HANDLERS:
        handlers = getattr(bpy.app.handlers, kind)
        for h in [h for h in handlers if getattr(h, "__name__", "") == function.__name__]:
            handlers.remove(h)


def embed_script():
    """Stores this script in the .blend as a registered text block: reopening the file (with
    Python auto-run allowed) re-attaches the handler without the add-on installed."""
    script = globals().get("__file__", "")
    if not os.path.isfile(script):  # running from the text block itself: it is already there
        return
    with open(script, "r", encoding="utf-8") as f:
        source = f.read()
    text = bpy.data.texts.get(TEXT_NAME) or bpy.data.texts.new(TEXT_NAME)
    text.clear()
    text.write(source)
    text.use_module = True


def water_material(name="tait water"):
    """Clear water: Principled BSDF, full transmission, IOR 1.333 (water at 20 C)."""
    material = bpy.data.materials.get(name)
    if material:
        return material
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    bsdf = material.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (0.80, 0.92, 1.0, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.03
    bsdf.inputs["IOR"].default_value = 1.333
    bsdf.inputs["Transmission"].default_value = 1.0
    material.diffuse_color = (0.35, 0.6, 0.9, 1.0)  # what Workbench and the viewport show
    return material


def particle_points(ob, radius):
    """Renders the particle object's vertices as spheres (geometry nodes: Mesh to Points)."""
    group = bpy.data.node_groups.new("tait particles as points", "GeometryNodeTree")
    group.inputs.new("NodeSocketGeometry", "Geometry")
    group.outputs.new("NodeSocketGeometry", "Geometry")
    nodes, links = group.nodes, group.links
    given, result = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    to_points = nodes.new("GeometryNodeMeshToPoints")
    to_points.inputs["Radius"].default_value = radius
    links.new(given.outputs[0], to_points.inputs["Mesh"])
    links.new(to_points.outputs["Points"], result.inputs[0])
    ob.modifiers.new("tait points", "NODES").node_group = group


def import_sequence(folder, name="tait fluid", ext=None, first=None, last=None, kind="surface",
                    set_scene=True, material=True, particle_radius=None):
    """Imports the folder's frame_%05d files as one object that follows the timeline. Blender's
    frame numbers are tait's (frame 0 at t = 0); the scene's range and fps come from the run."""
    folder = os.path.abspath(folder)
    ext, frames = find_frames(folder, ext)
    selected = sorted(f for f in frames if (first is None or f >= first) and (last is None or f <= last))
    if not selected:
        raise InputError(f"{folder}: no frames in {first}:{last}")
    fps, _, timing_source = sequence_timing(folder)
    ob = bpy.data.objects.new(name, bpy.data.meshes.new(name + " (empty)"))
    bpy.context.scene.collection.objects.link(ob)
    ob.rotation_euler = Y_UP_TO_Z_UP
    ob["tait_dir"] = folder
    ob["tait_ext"] = ext
    ob["tait_frames"] = selected
    ob["tait_kind"] = kind
    ob["tait_fps"] = fps
    if material and kind == "surface":
        ob["tait_material"] = water_material().name
    if kind == "particles" and particle_radius:
        particle_points(ob, particle_radius)
    scene = bpy.context.scene
    if set_scene:
        scene.frame_start, scene.frame_end = selected[0], selected[-1]
        scene.render.fps = max(1, int(round(fps)))
        scene.render.fps_base = scene.render.fps / fps
        scene.render.use_motion_blur = True
        # Blender's handler docs: changing data from a frame-change handler while the interface
        # renders can crash; locking the interface during renders avoids it.
        scene.render.use_lock_interface = True
    show_frame(ob, frame_for_time(ob, scene.frame_current))
    attach_handlers()
    return ob, timing_source


def particle_radius_from_ply(path):
    """Half the particle spacing from a tait particle PLY's comment, else None."""
    with open(path, "rb") as f:
        head = f.read(4096).decode("ascii", "replace")
    m = re.search(r"particle_spacing ([0-9.eE+-]+)", head)
    return 0.5 * float(m.group(1)) if m else None


# ---------------------------------------------------------------------------------------------
# A camera, a light and a floor, for a quick look at the whole sequence.

def sequence_bounds(ob, samples=5):
    frames = list(ob["tait_frames"])
    picks = sorted({frames[round(k * (len(frames) - 1) / max(1, samples - 1))] for k in range(samples)})
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for f in picks:
        pos = _cached_read(frame_path(ob, f))["positions"]
        if len(pos):
            lo, hi = np.minimum(lo, pos.min(0)), np.maximum(hi, pos.max(0))
    if not np.all(np.isfinite(lo)):  # every sampled frame is empty: a unit box at the origin
        lo, hi = np.zeros(3), np.ones(3)
    # Y-up file coordinates -> Blender's Z-up world (the object's rotation)
    return np.array([lo[0], -hi[2], lo[1]]), np.array([hi[0], -lo[2], hi[1]])


def setup_stage(ob, resolution=(960, 540), samples=32):
    scene = bpy.context.scene
    lo, hi = sequence_bounds(ob)
    size = float(np.linalg.norm(hi - lo))
    # aim low: most frames of a splash lie near the floor, the tall first frame is brief
    centre = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2] + CAMERA_AIM_HEIGHT * (hi[2] - lo[2])])
    cam = bpy.data.objects.new("tait camera", bpy.data.cameras.new("tait camera"))
    scene.collection.objects.link(cam)
    direction = np.array([1.0, -1.6, 0.9])
    cam.location = tuple(centre + direction / np.linalg.norm(direction) * CAMERA_DISTANCE * size)
    look = centre - np.array(cam.location)
    cam.rotation_euler = (math.atan2(math.hypot(look[0], look[1]), -look[2]), 0.0,
                          math.atan2(look[1], look[0]) - math.pi / 2)
    scene.camera = cam
    sun = bpy.data.objects.new("tait sun", bpy.data.lights.new("tait sun", "SUN"))
    sun.data.energy = 3.0
    sun.rotation_euler = (0.7, 0.2, 0.6)
    scene.collection.objects.link(sun)
    bpy.ops.mesh.primitive_plane_add(size=4 * size, location=(centre[0], centre[1], lo[2]))
    floor = bpy.context.active_object
    floor.name = "tait floor"
    ground = bpy.data.materials.new("tait floor")
    ground.use_nodes = True
    ground.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.18, 0.18, 0.2, 1.0)
    floor.data.materials.append(ground)
    world = scene.world or bpy.data.worlds.new("tait world")
    scene.world = world
    world.color = (0.45, 0.5, 0.58)
    world.use_nodes = True
    background = world.node_tree.nodes.get("Background")
    if background:
        background.inputs["Color"].default_value = (0.45, 0.5, 0.58, 1.0)
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False  # Debian's Blender is built without OpenImageDenoise
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100


# ---------------------------------------------------------------------------------------------
# The add-on: File > Import > tait mesh sequence.

class IMPORT_OT_tait_sequence(bpy.types.Operator):
    """Import a tait run's meshes as one object that follows the timeline"""
    bl_idname = "import_scene.tait_sequence"
    bl_label = "Import tait mesh sequence"
    bl_options = {"REGISTER", "UNDO"}

    directory: bpy.props.StringProperty(subtype="DIR_PATH")
    set_scene: bpy.props.BoolProperty(name="Scene range and fps from the run", default=True)

    def execute(self, context):
        try:
            mesh_folder, _ = resolve_run(self.directory)
            import_sequence(mesh_folder, set_scene=self.set_scene)
            embed_script()
        except InputError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}


def _menu(self, context):
    self.layout.operator(IMPORT_OT_tait_sequence.bl_idname, text="tait mesh sequence")


def register():
    bpy.utils.register_class(IMPORT_OT_tait_sequence)
    bpy.types.TOPBAR_MT_file_import.append(_menu)
    attach_handlers()


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu)
    bpy.utils.unregister_class(IMPORT_OT_tait_sequence)
    detach_handlers()


# ---------------------------------------------------------------------------------------------
# Command line: blender -b --python tait_blender.py -- OUT [options]

def _parse_frames(text):
    m = re.fullmatch(r"(\d+)(?::(\d+))?", text or "")
    if not m:
        raise InputError(f"--frames: '{text}' is not A or A:B")
    first = int(m.group(1))
    last = int(m.group(2)) if m.group(2) else first
    if last < first:
        raise InputError(f"--frames: '{text}' is an inverted range")
    return first, last


def _write_json_atomic(path, value):
    tmp = os.path.join(os.path.dirname(path) or ".", ".%s.tmp.%d" % (os.path.basename(path), os.getpid()))
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(value, f, indent=2, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


def main(argv):
    import argparse
    parser = argparse.ArgumentParser(prog="tait_blender.py", description="Import a tait mesh sequence into Blender.")
    parser.add_argument("out", help="a run's OUT folder, its mesh folder, or any folder of frame_%%05d files")
    parser.add_argument("--frames", help="A:B, inclusive (default: every frame)")
    parser.add_argument("--particles", help="folder of particle PLYs (tait export-particles) to show as points")
    parser.add_argument("--save", help="write the scene to this .blend")
    parser.add_argument("--render", type=int, metavar="FRAME", help="render this frame to --output")
    parser.add_argument("-o", "--output", help="PNG file for --render")
    parser.add_argument("--samples", type=int, default=32, help="Cycles samples per pixel (default 32)")
    parser.add_argument("--resolution", default="960x540", help="WIDTHxHEIGHT of the render (default 960x540)")
    parser.add_argument("--report", help="write a JSON report of what was done here")
    args = parser.parse_args(argv)
    started = time.monotonic()
    if args.render is not None and not args.output:
        raise InputError("--render needs -o FILE.png")
    m = re.fullmatch(r"(\d+)x(\d+)", args.resolution)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise InputError(f"--resolution: '{args.resolution}' is not WIDTHxHEIGHT")
    first, last = _parse_frames(args.frames) if args.frames else (None, None)

    for ob in list(bpy.data.objects):  # start from an empty scene, not the startup cube
        bpy.data.objects.remove(ob)
    mesh_folder, _ = resolve_run(args.out)
    ob, timing_source = import_sequence(mesh_folder, first=first, last=last)
    if args.render is not None and not ob["tait_frames"][0] <= args.render <= ob["tait_frames"][-1]:
        raise InputError(f"--render {args.render}: the sequence holds frames "
                         f"{ob['tait_frames'][0]}..{ob['tait_frames'][-1]}")
    report = {"mesh_folder": mesh_folder, "format": ob["tait_ext"], "frames": list(ob["tait_frames"]),
              "fps": ob["tait_fps"], "timing_from": timing_source, "blender": bpy.app.version_string}
    if args.particles:
        _, pframes = find_frames(os.path.abspath(args.particles), "ply")
        radius = particle_radius_from_ply(next(iter(pframes.values())))
        points, _ = import_sequence(args.particles, name="tait particles", ext="ply", first=first, last=last,
                                    kind="particles", set_scene=False, particle_radius=radius)
        report["particle_frames"] = list(points["tait_frames"])
    setup_stage(ob, (int(m.group(1)), int(m.group(2))), args.samples)
    embed_script()
    report["import_seconds"] = time.monotonic() - started
    if args.render is not None:
        started_render = time.monotonic()
        scene = bpy.context.scene
        scene.frame_set(args.render)
        out = os.path.abspath(args.output)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        tmp = os.path.join(os.path.dirname(out), ".%s.tmp.%d.png" % (os.path.basename(out), os.getpid()))
        scene.render.image_settings.file_format = "PNG"
        scene.render.filepath = tmp
        bpy.ops.render.render(write_still=True)
        os.replace(tmp, out)
        report.update(render_frame=args.render, render_output=out, render_seconds=time.monotonic() - started_render,
                      render_samples=args.samples, render_resolution=[scene.render.resolution_x, scene.render.resolution_y])
    if args.save:
        save = os.path.abspath(args.save)
        os.makedirs(os.path.dirname(save), exist_ok=True)
        remember_relative_paths(save)  # the run can move with its .blend
        bpy.ops.wm.save_as_mainfile(filepath=save)  # Blender writes FILE.blend@ and renames it
        report["saved"] = save
    report["wall_seconds"] = time.monotonic() - started
    if args.report:
        _write_json_atomic(os.path.abspath(args.report), report)
    for key in ("saved", "render_output"):
        if key in report:
            print(report[key])


def _loaded_from_text_block():
    """True when Blender runs the copy a .blend carries (it runs registered text blocks as
    __main__ too, but their __file__ is not a file on disk)."""
    return not os.path.isfile(globals().get("__file__", ""))


if __name__ == "__main__" and not _loaded_from_text_block():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        main(argv)
    except InputError as error:
        print(f"tait_blender: {error}", file=sys.stderr)
        sys.stdout.flush()
        os._exit(2)  # Blender turns sys.exit into its own exit code only with --python-exit-code
else:
    # Imported by Blender: as an add-on (it calls register()) or as the text block a saved .blend
    # carries (nothing calls register()). Either way the sequence must follow the timeline.
    try:
        attach_handlers()
    except AttributeError:  # imported outside Blender's running session
        pass
