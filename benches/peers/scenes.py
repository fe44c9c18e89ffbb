"""Scene definitions shared by every renderer of the peer benchmark.

A scene (scenes/NAME.json) holds the dataset, the transfer function, the camera,
the light and the Phong constants. This module loads it, prepares the dataset as
a headerless raw file with a lumivox sidecar, and derives the geometry that all
renderers must agree on:

- Data axes are world axes (no orientation matrix is applied).
- The volume's box is centred at the origin and its largest physical side is 1.
- Voxel centres sit at (i + 0.5) / N of the box along each axis. VTK draws the
  hull of the centres (its image data spans its points); lumivox is cropped to
  the same hull (lumivox_peer.scene_file).
- A "voxel" (step length, opacity unit) is the smallest voxel side in world units.

Only the standard library and numpy are used, so the orchestrator can import it
without VTK.
"""
import gzip
import json
import math
import os
import struct

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE_DIR = os.path.join(HERE, "scenes")
ALL_SCENES = ("bonsai", "engine", "lidc")

# NIfTI-1 datatype codes for the types a scene may declare.
_NIFTI_TYPES = {2: "uint8", 4: "int16", 512: "uint16", 16: "float32"}
# Data values mapped to 0 and 1 before the transfer function ("type" range).
VALUE_RANGE = {"uint8": (0.0, 255.0), "uint16": (0.0, 65535.0), "int16": (-32768.0, 32767.0)}


def load_scene(name_or_path):
    """A scene by name (scenes/NAME.json) or by path to a JSON file."""
    path = name_or_path
    if not path.endswith(".json"):
        path = os.path.join(SCENE_DIR, f"{name_or_path}.json")
    with open(path) as f:
        scene = json.load(f)
    for key in ("dataset", "transfer_function", "camera", "light", "shading"):
        if key not in scene:
            raise SystemExit(f"{path}: no {key!r} entry")
    scene.setdefault("name", os.path.splitext(os.path.basename(path))[0])
    scene["path"] = os.path.abspath(path)
    scene.setdefault("orbit_deg_per_frame", 1.0)
    return scene


# ------------------------------------------------------------------ datasets
def _read_dataset(path, fmt, dims, dtype):
    """The voxel values of a dataset file as a flat array, x fastest."""
    with gzip.open(path, "rb") as f:
        data = f.read()
    if fmt == "nifti":
        if struct.unpack_from("<i", data, 0)[0] != 348:
            raise SystemExit(f"{path}: not a little-endian NIfTI-1 file")
        shape = list(struct.unpack_from("<3h", data, 42))  # dim[1..3]
        code = struct.unpack_from("<h", data, 70)[0]
        if shape[:3] != list(dims) or _NIFTI_TYPES.get(code) != dtype:
            raise SystemExit(f"{path}: header says {shape} {_NIFTI_TYPES.get(code, code)}, "
                             f"the scene expects {dims} {dtype}")
        data = data[int(struct.unpack_from("<f", data, 108)[0]):]
    elif fmt != "raw.gz":
        raise SystemExit(f"{path}: unknown dataset format {fmt!r}")
    count = int(np.prod(dims))
    values = np.frombuffer(data, dtype=np.dtype(dtype).newbyteorder("<"), count=count)
    if values.size != count:
        raise SystemExit(f"{path}: {values.size} voxels, {dims} needs {count}")
    return values


def prepare_volume(scene, data_dir, work_dir):
    """Write the scene's dataset as WORK/volumes/NAME.raw plus the sidecar NAME.json
    (lumivox's raw format: file, dims, dtype, spacing) and return the sidecar's path.
    The voxel bytes are copied unchanged; an existing, complete copy is reused."""
    ds = scene["dataset"]
    out_dir = os.path.join(work_dir, "volumes")
    os.makedirs(out_dir, exist_ok=True)
    raw = os.path.join(out_dir, f"{scene['name']}.raw")
    sidecar = os.path.join(out_dir, f"{scene['name']}.json")
    nbytes = int(np.prod(ds["dims"])) * np.dtype(ds["dtype"]).itemsize
    if not (os.path.exists(raw) and os.path.getsize(raw) == nbytes):
        src = os.path.join(data_dir, ds["file"])
        if not os.path.exists(src):
            raise SystemExit(f"{src}: dataset missing (pass the data folder with --data)")
        _read_dataset(src, ds["format"], ds["dims"], ds["dtype"]).tofile(raw)
    with open(sidecar, "w") as f:
        # lumivox refuses unknown sidecar keys, so only these four.
        json.dump({"file": os.path.basename(raw), "dims": ds["dims"], "dtype": ds["dtype"],
                   "spacing": ds["spacing"]}, f)
    return sidecar


def load_volume(sidecar):
    """(values[z][y][x], sidecar dict) of a volume written by prepare_volume."""
    with open(sidecar) as f:
        meta = json.load(f)
    raw = os.path.join(os.path.dirname(sidecar), meta["file"])
    x_n, y_n, z_n = meta["dims"]
    values = np.fromfile(raw, dtype=np.dtype(meta["dtype"]).newbyteorder("<"))
    return values.reshape(z_n, y_n, x_n), meta


# ------------------------------------------------------------------ geometry
def world_spacing(dims, spacing):
    """Voxel size per axis in world units: the box's largest physical side is 1."""
    largest = max(d * s for d, s in zip(dims, spacing))
    return [s / largest for s in spacing]


def world_origin(dims, spacing):
    """World position of voxel (0, 0, 0)'s centre for the box centred at the origin."""
    return [-(d - 1) * h / 2.0 for d, h in zip(dims, world_spacing(dims, spacing))]


def voxel_length(dims, spacing):
    """The world length that step and opacity-unit "voxels" count."""
    return min(world_spacing(dims, spacing))


def _rotate(v, axis, degrees):
    """v rotated about the unit vector along axis by degrees (right-handed)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    v = np.asarray(v, float)
    t = math.radians(degrees)
    return v * math.cos(t) + np.cross(k, v) * math.sin(t) + k * np.dot(k, v) * (1 - math.cos(t))


def eye_at_frame(scene, frame):
    """The eye of frame k: the scene's eye orbited about the up axis through the
    target by k * orbit_deg_per_frame degrees. Frame 0 is the scene's own view."""
    cam = scene["camera"]
    target = np.asarray(cam["target"], float)
    rel = np.asarray(cam["eye"], float) - target
    return (target + _rotate(rel, cam["up"], frame * scene["orbit_deg_per_frame"])).tolist()


def towards_light(scene):
    """Unit vector from the scene towards its directional light (fixed in world)."""
    d = np.asarray(scene["light"]["towards_light"], float)
    return (d / np.linalg.norm(d)).tolist()
