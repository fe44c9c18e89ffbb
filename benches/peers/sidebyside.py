#!/usr/bin/env python3
"""lumivox against VTK on the same machine, the same scenes and the same settings.

  PY=/tmp/lumivox-peers-venv/bin/python
  $PY benches/peers/sidebyside.py [--scenes bonsai,engine,lidc] [--modes dvr,shaded]
      [--scatter] [--frames 10] [--size 512] [--img-dir DIR] [--json-out FILE]
      [--extra "--skip off"] [--lumivox target/release/lumivox] [--data DIR]

For every scene and mode, three renderers draw the same volume, transfer
function, camera, light, 0.5-voxel step and image size, each in its own process
and each only once the machine is idle:
  vtk_cpu  vtkFixedPointVolumeRayCastMapper (VTK's CPU ray caster)
  vtk_gpu  vtkGPUVolumeRayCastMapper (VTK's GLSL ray caster; on Mesa llvmpipe here)
  lumivox  `lumivox render` (wgpu; on Mesa lavapipe here)
Each renders a first frame, then --frames timed frames; the median is compared.
The images are compared too (lumivox and VTK GPU, each against VTK CPU), so that
a speed-up is only read at the same picture.

--scatter adds, per scene, lumivox's shaded mode with a cached shadow volume
against VTK GPU's volumetric scattering, both with a static light. VTK's
scattering renders --scatter-frames timed frames (each takes 8-30 s here),
lumivox --frames, as in the other cases.

Output: one JSON line per case, then a Markdown table (see README.md).
"""
import argparse
import json
import os
import shlex
import shutil
import sys
import tempfile

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

import compare  # noqa: E402
import lumivox_peer  # noqa: E402
import machine  # noqa: E402
import scenes  # noqa: E402

MODES = ("dvr", "shaded")


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default=",".join(scenes.ALL_SCENES),
                    help="comma-separated scene names or scene JSON paths")
    ap.add_argument("--modes", default=",".join(MODES),
                    help="comma-separated: dvr, shaded (empty: only --scatter)")
    ap.add_argument("--scatter", action="store_true",
                    help="also lumivox shadow volume vs VTK GPU volumetric scattering")
    ap.add_argument("--scatter-frames", type=int, default=3,
                    help="timed frames of VTK's scattering in the --scatter comparison "
                         "(lumivox's side renders --frames)")
    ap.add_argument("--frames", type=int, default=10, help="timed frames after the first")
    ap.add_argument("--size", type=int, default=512, help="square image side in pixels")
    ap.add_argument("--step", type=float, default=0.5, help="ray step in voxels")
    ap.add_argument("--lumivox", default=os.path.join(REPO, "target", "release", "lumivox"),
                    help="the lumivox binary (default: target/release/lumivox)")
    ap.add_argument("--extra", default="",
                    help="extra arguments for `lumivox render`, e.g. \"--skip off\"")
    ap.add_argument("--data", default=os.path.join(os.path.dirname(REPO), "shared", "data"),
                    help="folder with the datasets (default: ../shared/data next to the repo)")
    ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "lumivox-peers"),
                    help="folder for the raw volumes and lumivox scene files")
    ap.add_argument("--img-dir", help="keep every image here (PNG, linear 8-bit)")
    ap.add_argument("--json-out", help="also write the JSON lines to this file")
    ap.add_argument("--idle-cores", type=float, default=0.15,
                    help="the machine counts as idle below this many busy cores")
    ap.add_argument("--idle-timeout", type=float, default=120.0,
                    help="seconds to wait for an idle machine before going on anyway")
    ap.add_argument("--busy-cores", type=float, default=0.1,
                    help="flag a timing when other processes used more cores than this")
    args = ap.parse_args()
    args.modes = [m for m in args.modes.split(",") if m]
    args.scenes = [s for s in args.scenes.split(",") if s]
    bad = [m for m in args.modes if m not in MODES]
    if bad:
        ap.error(f"unknown mode(s) {bad}; choose from {MODES}")
    if not args.modes and not args.scatter:
        ap.error("nothing to run: give --modes or --scatter")
    if not os.access(args.lumivox, os.X_OK):
        ap.error(f"{args.lumivox}: no lumivox binary (cargo build --release -p lumivox-cli)")
    return args


class Bench:
    """Runs the renderers for one invocation and keeps what the table needs."""

    def __init__(self, args, img_dir):
        self.args = args
        self.img_dir = img_dir
        self.idle = (args.idle_cores, args.idle_timeout)
        self.extra = shlex.split(args.extra)
        self.info = {}  # GL renderer, VTK version, lumivox adapter, as seen

    def vtk(self, scene, sidecar, mapper, mode, frames):
        """One VTK run in its own Python process; (result, image or None)."""
        png = os.path.join(self.img_dir, f"{scene['name']}_{mode}_vtk_{mapper}.png")
        cmd = [sys.executable, "-B", os.path.join(HERE, "vtk_peer.py"),
               "--scene", scene["path"], "--volume", sidecar, "--mapper", mapper,
               "--mode", mode, "--size", str(self.args.size), "--frames", str(frames),
               "--step", str(self.args.step), "--out", png]
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        run = machine.run_measured(cmd, *self.idle, env=env)
        lines = [ln for ln in run["stdout"].splitlines() if ln.startswith("{")]
        if run["rc"] != 0 or not lines:
            err = (run["stdout"] + run["stderr"]).strip()[-1500:]
            return {"renderer": f"vtk_{mapper}", "error": f"exit {run['rc']}: {err}"}, None
        res = json.loads(lines[-1])
        res.update(wall_s=run["wall_s"], idle_before=run["idle_before"],
                   others_cores=run["others_cores"])
        self.info.setdefault("vtk", res.get("vtk"))
        if mapper == "gpu":
            self.info.setdefault("gl_renderer", res.get("gl_renderer"))
        return res, compare.load_png(png)

    def lumivox(self, scene, sidecar, mode, frames):
        """One lumivox run; its linear image is also saved as PNG for viewing."""
        res, img = lumivox_peer.render(self.args.lumivox, scene, sidecar, mode,
                                       self.args.size, frames, self.args.step,
                                       self.args.work, self.extra, self.idle)
        if img is not None:
            png = os.path.join(self.img_dir, f"{scene['name']}_{mode}_lumivox.png")
            compare.save_png(img, png)
            res["image"] = png
        if res.get("adapter"):
            self.info.setdefault("adapter", res["adapter"])
        return res, img

    def busy(self, *results):
        """True if any run started on a busy machine or shared it while timing."""
        return any(not r.get("idle_before", {}).get("idle", True)
                   or (r.get("others_cores") or 0.0) > self.args.busy_cores
                   for r in results)


def diff_or_none(a, b):
    return compare.difference(a, b) if a is not None and b is not None else None


def run_case(bench, scene, sidecar, mode):
    """VTK CPU, VTK GPU and lumivox on one (scene, mode); the case's JSON record."""
    frames = bench.args.frames
    cpu, cpu_img = bench.vtk(scene, sidecar, "cpu", mode, frames)
    gpu, gpu_img = bench.vtk(scene, sidecar, "gpu", mode, frames)
    lv, lv_img = bench.lumivox(scene, sidecar, mode, frames)
    case = {"case": f"{scene['name']} {mode}", "scene": scene["name"], "mode": mode,
            "size": bench.args.size, "frames": frames, "step_voxels": bench.args.step,
            "extra": bench.args.extra, "vtk_cpu": cpu, "vtk_gpu": gpu, "lumivox": lv,
            "lumivox_vs_vtk_cpu": diff_or_none(lv_img, cpu_img),
            "vtk_gpu_vs_vtk_cpu": diff_or_none(gpu_img, cpu_img),
            "busy": bench.busy(cpu, gpu, lv)}
    vtk_times = [r["median_frame_s"] for r in (cpu, gpu) if r.get("median_frame_s")]
    if vtk_times and lv.get("median_frame_s"):
        case["fastest_vtk_s"] = min(vtk_times)
        case["speedup_vs_fastest_vtk"] = round(min(vtk_times) / lv["median_frame_s"], 2)
    case["picture_mismatch"] = mismatch(case)
    return case


def run_scatter(bench, scene, sidecar):
    """lumivox shaded + cached shadow volume against VTK GPU volumetric scattering."""
    frames = bench.args.scatter_frames
    vtk, vtk_img = bench.vtk(scene, sidecar, "gpu", "scatter", frames)
    lv, lv_img = bench.lumivox(scene, sidecar, "shadows", bench.args.frames)
    case = {"case": f"{scene['name']} scatter", "scene": scene["name"],
            "mode": "shadow-volume-vs-scatter", "size": bench.args.size, "frames": frames,
            "lumivox_frames": bench.args.frames,
            "step_voxels": bench.args.step, "extra": bench.args.extra,
            "vtk_gpu_scatter": vtk, "lumivox_shadow_volume": lv,
            "lumivox_vs_vtk_gpu_scatter": diff_or_none(lv_img, vtk_img),
            "busy": bench.busy(vtk, lv)}
    if vtk.get("median_frame_s") and lv.get("median_frame_s"):
        case["speedup"] = round(vtk["median_frame_s"] / lv["median_frame_s"], 2)
    return case


# ------------------------------------------------------------------ table
def seconds(r):
    t = (r or {}).get("median_frame_s")
    return "error" if (r or {}).get("error") else ("–" if t is None else f"{t:.3f}")


def rmse(d):
    if not d:
        return "–"
    if d.get("error"):
        return d["error"]
    psnr = f" ({d['psnr_db']} dB)" if d.get("psnr_db") is not None else ""
    return f"{d['rmse']:.4f}{psnr}"


def speedup(x):
    return "–" if x is None else f"{x:.2f}×"


def mismatch(case):
    """True when lumivox's RMSE against VTK CPU is over twice that of VTK GPU (and
    over 0.05): the pictures differ by more than VTK's own mappers do."""
    lv, gpu = case.get("lumivox_vs_vtk_cpu") or {}, case.get("vtk_gpu_vs_vtk_cpu") or {}
    if "rmse" not in lv or "rmse" not in gpu:
        return False
    return lv["rmse"] > max(2.0 * gpu["rmse"], 0.05)


def print_table(bench, cases):
    a = bench.args
    cpu, cores = machine.cpu_model()
    print()
    print(f"Machine: {cpu}, {cores} cores. VTK {bench.info.get('vtk', '?')}, GPU mapper on "
          f"{bench.info.get('gl_renderer') or '?'}. lumivox adapter: "
          f"{bench.info.get('adapter') or 'unknown'}.")
    print(f"{a.size}x{a.size} pixels, step {a.step} voxel, no jitter"
          + (f"; lumivox render {a.extra}" if a.extra else "") + ".")
    plain = [c for c in cases if "lumivox" in c]
    if plain:
        print()
        print(f"Median of {a.frames} frames after a first one:")
        print()
        print("| case | VTK CPU s | VTK GPU s | lumivox s | lumivox speed-up over the fastest VTK "
              "| RMSE lumivox vs VTK CPU | RMSE VTK GPU vs VTK CPU |")
        print("|---|---|---|---|---|---|---|")
    for c in plain:
        mark = (" *" if c["busy"] else "") + (" !" if mismatch(c) else "")
        print(f"| {c['case']}{mark} | {seconds(c['vtk_cpu'])} | {seconds(c['vtk_gpu'])} | "
              f"{seconds(c['lumivox'])} | {speedup(c.get('speedup_vs_fastest_vtk'))} | "
              f"{rmse(c['lumivox_vs_vtk_cpu'])} | {rmse(c['vtk_gpu_vs_vtk_cpu'])} |")
    scatter = [c for c in cases if "lumivox_shadow_volume" in c]
    if scatter:
        print()
        print(f"Shadows, static light, median of {a.scatter_frames} (VTK) and {a.frames} "
              "(lumivox) frames after a first one:")
        print()
        print("| case | VTK GPU volumetric scattering s | lumivox shadow volume s "
              "(first frame, builds it) | speed-up | RMSE lumivox vs VTK GPU scattering |")
        print("|---|---|---|---|---|")
        for c in scatter:
            lv = c["lumivox_shadow_volume"]
            first = lv.get("first_frame_s")
            first = f" ({first:.3f})" if first is not None else ""
            mark = " *" if c["busy"] else ""
            print(f"| {c['scene']}{mark} | {seconds(c['vtk_gpu_scatter'])} | "
                  f"{seconds(lv)}{first} | {speedup(c.get('speedup'))} | "
                  f"{rmse(c['lumivox_vs_vtk_gpu_scatter'])} |")
    if any(mismatch(c) for c in plain):
        print()
        print("! lumivox's image is much further from VTK CPU's than VTK GPU's is: look at the "
              "images (--img-dir) before reading that speed-up.")
    if any(c["busy"] for c in cases):
        print()
        print(f"* another process was busy (over {a.busy_cores} cores, or the machine was not "
              f"idle within {a.idle_timeout:.0f} s): rerun that case for a clean figure.")
    ups = [(c["speedup_vs_fastest_vtk"], c["case"]) for c in cases
           if c.get("speedup_vs_fastest_vtk") is not None]
    if ups:
        worst = min(ups)
        print()
        print(f"Lowest lumivox speed-up over the fastest VTK mapper: {worst[0]:.2f}× ({worst[1]}).")


def report(case, cases, json_out):
    """Keep a finished case and print (and optionally save) its JSON line."""
    cases.append(case)
    line = json.dumps(case)
    print(line, flush=True)
    if json_out:
        json_out.write(line + "\n")
        json_out.flush()


def main():
    args = parse_args()
    os.makedirs(args.work, exist_ok=True)
    img_dir = args.img_dir or tempfile.mkdtemp(prefix="images-", dir=args.work)
    os.makedirs(img_dir, exist_ok=True)
    bench = Bench(args, img_dir)
    cpu, cores = machine.cpu_model()
    print(f"# peers: {cpu}, {cores} cores; lumivox {args.lumivox}; data {args.data}", flush=True)

    cases = []
    json_out = open(args.json_out, "w") if args.json_out else None
    try:
        for name in args.scenes:
            scene = scenes.load_scene(name)
            sidecar = scenes.prepare_volume(scene, args.data, args.work)
            for mode in args.modes:
                report(run_case(bench, scene, sidecar, mode), cases, json_out)
            if args.scatter:
                report(run_scatter(bench, scene, sidecar), cases, json_out)
    finally:
        if json_out:
            json_out.close()
        if not args.img_dir:
            shutil.rmtree(img_dir, ignore_errors=True)
    print_table(bench, cases)
    failed = any(r.get("error") for c in cases for r in c.values() if isinstance(r, dict))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
