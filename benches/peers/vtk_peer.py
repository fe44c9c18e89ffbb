#!/usr/bin/env python3
"""Render one peer-benchmark case with VTK and time it; prints one JSON line.

  python3 vtk_peer.py --scene engine --volume WORK/volumes/engine.json \
      --mapper cpu|gpu --mode dvr|shaded|scatter [--size 512] [--frames 10] \
      [--step 0.5] --out engine_dvr_vtk_cpu.png

Mappers:
  cpu  vtkFixedPointVolumeRayCastMapper, VTK's multithreaded CPU ray caster
  gpu  vtkGPUVolumeRayCastMapper, VTK's GLSL ray caster (here on Mesa llvmpipe)
Modes:
  dvr      emission-absorption compositing, no shading
  shaded   plus gradient Phong shading with the scene's directional light
  scatter  shaded plus VTK's volumetric scattering (gpu mapper only)

It renders a first frame (written to --out), then --frames timed frames with the
camera orbiting orbit_deg_per_frame about the up axis between them, so that no
renderer can reuse a previous image. A frame's time is Render() until the GL
work has finished, plus reading the pixels back to memory. VTK renders offscreen
through EGL, so no X server is needed.
"""
import argparse
import json
import os
import statistics
import sys
import time

sys.dont_write_bytecode = True
# Choose EGL before VTK loads: there is no X server, and no OSMesa library.
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenes  # noqa: E402

from vtkmodules.vtkCommonCore import vtkVersion  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction  # noqa: E402
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy  # noqa: E402
from vtkmodules.vtkRenderingCore import (  # noqa: E402
    vtkColorTransferFunction, vtkLight, vtkRenderer, vtkRenderWindow, vtkVolume,
    vtkVolumeProperty, vtkWindowToImageFilter)
from vtkmodules.vtkRenderingVolume import (  # noqa: E402
    vtkFixedPointVolumeRayCastMapper, vtkGPUVolumeRayCastMapper)
import vtkmodules.vtkRenderingOpenGL2  # noqa: E402,F401  (OpenGL render window, EGL)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: E402,F401  (the GPU mapper's GL code)


def image_data(values, meta):
    """vtkImageData of the volume in the shared world frame (centred box, largest
    side 1, voxel centres at (i + 0.5) / N)."""
    dims, spacing = meta["dims"], meta["spacing"]
    img = vtkImageData()
    img.SetDimensions(*dims)
    img.SetSpacing(*scenes.world_spacing(dims, spacing))
    img.SetOrigin(*scenes.world_origin(dims, spacing))
    arr = numpy_to_vtk(np.ascontiguousarray(values).reshape(-1), deep=True)
    arr.SetName("values")
    img.GetPointData().SetScalars(arr)
    return img


def volume_property(scene, meta, mode, anisotropy):
    """Colour and opacity from the scene's TF (clamped at both ends, interpolated
    linearly) and, for lit modes, the scene's Phong constants."""
    tf = scene["transfer_function"]
    lo, hi = scenes.VALUE_RANGE[meta["dtype"]]
    colour, opacity = vtkColorTransferFunction(), vtkPiecewiseFunction()
    for v, r, g, b, a in sorted(tf["points"]):
        colour.AddRGBPoint(lo + v * (hi - lo), r, g, b)
        opacity.AddPoint(lo + v * (hi - lo), a)
    colour.ClampingOn()
    opacity.ClampingOn()
    prop = vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetInterpolationTypeToLinear()
    unit = tf.get("opacity_unit_voxels", 1.0) * scenes.voxel_length(meta["dims"], meta["spacing"])
    prop.SetScalarOpacityUnitDistance(unit)
    if mode == "dvr":
        prop.ShadeOff()
    else:
        k = scene["shading"]
        prop.ShadeOn()
        prop.SetAmbient(k["ambient"])
        prop.SetDiffuse(k["diffuse"])
        prop.SetSpecular(k["specular"])
        prop.SetSpecularPower(k["shininess"])
    if mode == "scatter":
        prop.SetScatteringAnisotropy(anisotropy)
    return prop


def make_mapper(kind, mode, step_world, args):
    """The mapper, fixed to one sample distance (no automatic coarsening while
    'interactive') and to one ray per pixel; no jitter."""
    if kind == "gpu":
        mapper = vtkGPUVolumeRayCastMapper()
        mapper.SetUseJittering(False)
        if mode == "scatter":
            mapper.SetVolumetricScatteringBlending(args.scatter_blend)
            mapper.SetGlobalIlluminationReach(args.gi_reach)
    else:
        mapper = vtkFixedPointVolumeRayCastMapper()
        mapper.SetImageSampleDistance(1.0)
        mapper.SetMinimumImageSampleDistance(1.0)
        mapper.SetMaximumImageSampleDistance(1.0)
        mapper.SetInteractiveSampleDistance(step_world)
    mapper.SetAutoAdjustSampleDistances(False)
    mapper.SetSampleDistance(step_world)
    mapper.SetBlendModeToComposite()
    return mapper


def scene_light(scene):
    """The scene's directional light, fixed in the world. Its ambient colour is
    white, so that the ambient term is ka times the sample colour (VTK's default
    ambient light colour is black, which would drop the term)."""
    light = vtkLight()
    light.SetLightTypeToSceneLight()
    light.SetPositional(False)
    target = np.asarray(scene["camera"]["target"], float)
    light.SetFocalPoint(*target)
    light.SetPosition(*(target + np.asarray(scenes.towards_light(scene))))
    colour = scene["light"].get("color", [1.0, 1.0, 1.0])
    light.SetDiffuseColor(*colour)
    light.SetSpecularColor(*colour)
    light.SetAmbientColor(1.0, 1.0, 1.0)
    light.SetIntensity(float(scene["light"].get("intensity", 1.0)))
    return light


def place_camera(renderer, scene, frame):
    cam = scene["camera"]
    c = renderer.GetActiveCamera()
    c.SetPosition(*scenes.eye_at_frame(scene, frame))
    c.SetFocalPoint(*cam["target"])
    c.SetViewUp(*cam["up"])
    c.SetViewAngle(cam["vfov_deg"])  # VTK's view angle is the vertical field of view
    renderer.ResetCameraClippingRange()


def read_pixels(window):
    """The rendered image as uint8 RGB, row 0 at the top (what the last Render()
    drew; nothing is rendered again)."""
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.ShouldRerenderOff()
    grab.Update()
    out = grab.GetOutput()
    w, h, _ = out.GetDimensions()
    return vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 3)[::-1]


def gl_renderer_name(window):
    caps = window.ReportCapabilities() or ""
    return next((ln.split(":", 1)[1].strip() for ln in caps.splitlines()
                 if "OpenGL renderer string" in ln), None)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", required=True, help="scene name (scenes/NAME.json) or path")
    ap.add_argument("--volume", required=True, help="sidecar JSON written by scenes.prepare_volume")
    ap.add_argument("--mapper", choices=["cpu", "gpu"], required=True)
    ap.add_argument("--mode", choices=["dvr", "shaded", "scatter"], default="dvr")
    ap.add_argument("--size", type=int, default=512, help="square image side in pixels")
    ap.add_argument("--frames", type=int, default=10, help="timed frames after the first")
    ap.add_argument("--step", type=float, default=0.5, help="ray step in voxels")
    ap.add_argument("--out", required=True, help="PNG of the first frame (linear 8-bit)")
    ap.add_argument("--scatter-blend", type=float, default=2.0,
                    help="scatter: SetVolumetricScatteringBlending, 0..2")
    ap.add_argument("--gi-reach", type=float, default=1.0,
                    help="scatter: SetGlobalIlluminationReach, 0..1")
    ap.add_argument("--anisotropy", type=float, default=0.0,
                    help="scatter: Henyey-Greenstein g of the volume property")
    args = ap.parse_args()
    if args.mode == "scatter" and args.mapper != "gpu":
        raise SystemExit("--mode scatter needs --mapper gpu")

    # Scene setup (not timed as a frame).
    t_setup = time.perf_counter()
    scene = scenes.load_scene(args.scene)
    values, meta = scenes.load_volume(args.volume)
    step_world = args.step * scenes.voxel_length(meta["dims"], meta["spacing"])
    mapper = make_mapper(args.mapper, args.mode, step_world, args)
    mapper.SetInputData(image_data(values, meta))
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(volume_property(scene, meta, args.mode, args.anisotropy))

    window = vtkRenderWindow()
    window.SetOffScreenRendering(True)
    window.SetMultiSamples(0)
    window.SetSize(args.size, args.size)
    renderer = vtkRenderer()
    renderer.SetBackground(*scene["camera"].get("background", [0.0, 0.0, 0.0]))
    renderer.AutomaticLightCreationOff()
    renderer.SetTwoSidedLighting(False)
    renderer.AddLight(scene_light(scene))
    renderer.AddVolume(volume)
    window.AddRenderer(renderer)
    t_setup = time.perf_counter() - t_setup

    def frame(k):
        """Frame k: (pixels, render seconds, render + readback seconds)."""
        place_camera(renderer, scene, k)
        t0 = time.perf_counter()
        window.Render()
        window.WaitForCompletion()
        t1 = time.perf_counter()
        pixels = read_pixels(window)
        return pixels, t1 - t0, time.perf_counter() - t0

    first_pixels, _, first_s = frame(0)
    Image.fromarray(np.ascontiguousarray(first_pixels)).save(args.out)
    render_s, frame_s = [], []
    for k in range(1, args.frames + 1):
        _, r, f = frame(k)
        render_s.append(r)
        frame_s.append(f)

    print(json.dumps({
        "renderer": f"vtk_{args.mapper}",
        "vtk": vtkVersion.GetVTKVersion(),
        "mapper": mapper.GetClassName(),
        "gl_renderer": gl_renderer_name(window),
        "scene": scene["name"],
        "mode": args.mode,
        "size": args.size,
        "step_voxels": args.step,
        "setup_s": round(t_setup, 4),
        "first_frame_s": round(first_s, 4),
        "frames": len(frame_s),
        "median_frame_s": round(statistics.median(frame_s), 4) if frame_s else None,
        "median_render_s": round(statistics.median(render_s), 4) if render_s else None,
        "frame_times_s": [round(t, 4) for t in frame_s],
        "image": args.out,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
