"""Render one peer-benchmark case with lumivox: translate the scene into a
lumivox scene file, run `lumivox render` in its own process, and read back its
own timing lines and its linear EXR image.

lumivox times its frames itself (submit to GPU idle), and those figures are the
ones reported: `first frame: X ms` and `frame: median X ms over N frames [...]`.
Its camera does not move between frames; lumivox keeps no image between frames
(a cached shadow volume with a static light is the exception, and is what the
--scatter comparison measures).
"""
import json
import os
import re

import numpy as np

import machine
import scenes

# lumivox's lighting for each benchmark mode.
_LIGHTING = {
    "dvr": {"shading": "none", "shadows": "none"},
    "shaded": {"shading": "phong", "shadows": "none"},
    "shadows": {"shading": "phong", "shadows": "volume"},
}


def scene_file(scene, sidecar, mode, size, step, path):
    """Write the lumivox scene for (scene, mode) to path and return path.

    The TF goes in inline over the type's value range (`--range type`); the light's
    `direction` is the way the light travels, the opposite of towards_light; no
    jitter; empty-space skipping and early ray termination stay at lumivox's
    defaults (they are part of what is measured).

    Two settings make lumivox draw the scene VTK draws:
    - `crop` to the hull of the voxel centres. VTK's image data spans its points,
      from the first voxel centre to the last; lumivox's box spans the voxels'
      cells, half a voxel further out on every side, where material that touches
      the box would otherwise be drawn thicker.
    - `gradient_threshold` 0. VTK lights a sample by its gradient's direction however
      weak the gradient is; lumivox by default fades the directional terms of weak
      gradients to an unshaded sample, so its homogeneous regions were brighter."""
    tf = scene["transfer_function"]
    k = scene["shading"]
    light = {"kind": "directional",
             "direction": [-c for c in scenes.towards_light(scene)],
             "color": scene["light"].get("color", [1.0, 1.0, 1.0]),
             "intensity": float(scene["light"].get("intensity", 1.0))}
    cam = scene["camera"]
    with open(sidecar) as f:
        dims = json.load(f)["dims"]
    doc = {
        "volume": os.path.abspath(sidecar),
        "transfer_function": {"name": scene["name"], "points": tf["points"],
                              "opacity_unit_voxels": tf.get("opacity_unit_voxels", 1.0)},
        "camera": {"projection": {"kind": "perspective", "vfov_deg": cam["vfov_deg"]},
                   "eye": cam["eye"], "target": cam["target"], "up": cam["up"]},
        "settings": {
            "mode": "dvr",
            "step_len_voxels": step,
            "jitter": False,
            "background": list(cam.get("background", [0.0, 0.0, 0.0])) + [1.0],
            "crop": {"min": [0.5, 0.5, 0.5], "max": [n - 0.5 for n in dims]},
            # One-sided lighting, as VTK is set up (lumivox's own default is two-sided,
            # which lights surfaces seen from behind and brightens shaded images).
            "lighting": dict(_LIGHTING[mode], lights=[light], ambient=k["ambient"],
                             diffuse=k["diffuse"], specular=k["specular"],
                             shininess=k["shininess"], two_sided=False,
                             gradient_threshold=0.0),
        },
        "size": [size, size],
    }
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
    return path


def parse_output(text):
    """lumivox's adapter, first-frame and median-frame lines, in seconds."""
    out = {}
    m = re.search(r"^adapter:\s*(.+)$", text, re.M)
    if m:
        out["adapter"] = m.group(1).strip()
    m = re.search(r"^first frame:\s*([\d.]+)\s*ms", text, re.M)
    if m:
        out["first_frame_s"] = round(float(m.group(1)) / 1e3, 4)
    m = re.search(r"^frame: median\s*([\d.]+)\s*ms over (\d+) frames \[([^\]]*)\]", text, re.M)
    if m:
        out["median_frame_s"] = round(float(m.group(1)) / 1e3, 4)
        out["frames"] = int(m.group(2))
        out["frame_times_s"] = [round(float(t) / 1e3, 4) for t in m.group(3).split(",") if t.strip()]
    return out


def read_exr(path):
    """Linear float RGB (H, W, 3) of an EXR file (OpenEXR 3 Python API)."""
    import OpenEXR
    with OpenEXR.File(path) as f:
        channels = f.channels()
        for name in ("RGB", "RGBA"):
            if name in channels:
                return np.asarray(channels[name].pixels, np.float32)[..., :3]
        return np.stack([np.asarray(channels[c].pixels, np.float32) for c in "RGB"], -1)


def render(binary, scene, sidecar, mode, size, frames, step, work_dir, extra, idle):
    """Run lumivox on one case after the idle check. Returns (result dict, image as
    linear 8-bit RGB or None). idle = (max cores, timeout s) for the idle check."""
    tag = f"{scene['name']}_{mode}"
    scene_path = scene_file(scene, sidecar, mode, size, step,
                            os.path.join(work_dir, f"lumivox_{tag}.json"))
    exr = os.path.join(work_dir, f"lumivox_{tag}.exr")
    if os.path.exists(exr):
        os.remove(exr)
    cmd = [binary, "render", scene_path, "--frames", str(frames + 1), "--out", exr,
           "--range", "type"] + list(extra)
    run = machine.run_measured(cmd, *idle)
    text = run["stdout"] + run["stderr"]
    res = {"renderer": "lumivox", "scene": scene["name"], "mode": mode, "size": size,
           "step_voxels": step, "cmd": " ".join(cmd), "wall_s": run["wall_s"],
           "idle_before": run["idle_before"], "others_cores": run["others_cores"]}
    res.update(parse_output(text))
    if run["rc"] != 0 or "median_frame_s" not in res or not os.path.exists(exr):
        res["error"] = f"exit {run['rc']}: " + text.strip()[-1500:]
        return res, None
    rgb = read_exr(exr)
    return res, np.rint(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.uint8)
