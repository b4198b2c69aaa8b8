#!/usr/bin/python3
"""vtk_render.py - VTK's vtkFixedPointVolumeRayCastMapper (software ray casting,
post-classification: the value is interpolated, then classified) on a raw volume
with dctvol's view and transfer function, for `make bench-peers`. Renders a
turntable of N frames (azimuth DEG apart) in one process, offscreen (run it under
xvfb-run), one thread, and prints "key: value" lines: import_ms, setup_ms, then
per frame `frame: K`, `azimuth: A`, `time_ms: X` (Render() and the read-back of
the picture; the first frame also computes VTK's gradients and tables).

  vtk_render.py IN.raw OUTPREFIX --dims XxYxZ --type u8|u16 [--bits N]
      [--spacing x,y,z] --tf RESOLVED.tf [--view az,el] [--frames N] [--orbit DEG]
      [--size WxH] [--zoom z] [--step s]

RESOLVED.tf is a dctvol transfer function in voxel values (`ref_render
--resolve-tf`): alpha/color points, `gradient on FULL|off`, shading, ambient,
diffuse, specular, shininess. How it maps onto VTK (facts from VTK 9.1's
vtkFixedPointVolumeRayCastMapper.cxx and vtkEncodedGradientShader.cxx):
- opacity per unit length of the smallest spacing: SetScalarOpacityUnitDistance,
  which VTK corrects to its SampleDistance (step x smallest spacing, dctvol's);
- gradient weighting min(1, |grad| / FULL): a gradient opacity function. VTK's
  gradient magnitude is |grad| per world unit times the mean spacing, coded in
  8 bits over a quarter of the data's range, so the ramp ends at FULL x mean
  spacing;
- Blinn-Phong with one headlight (ambient colour white), two-sided lighting off;
  VTK shades from the 8 corner normals' table entries and clamps like dctvol;
- the camera: parallel projection, parallel scale = half the image height in
  world units = H / (2 x pixels per unit), focal point the volume centre, view
  up dctvol's U; VTK casts rays through pixel centres, bottom row first.
"""
import math
import sys
import time

T_START = time.perf_counter()
# pylint: disable=wrong-import-position,unused-import
from vtkmodules.vtkCommonCore import vtkMultiThreader, vtkSMPTools
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkImageReader2, vtkPNGWriter
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkLight, vtkRenderer,
                                         vtkRenderWindow, vtkVolume, vtkVolumeProperty,
                                         vtkWindowToImageFilter)
from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  the render window
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  the ray-cast image display helper


def parse_args(argv):
    opt = {"bits": 0, "spacing": (1.0, 1.0, 1.0), "view": (0.0, 0.0), "frames": 1,
           "orbit": 45.0, "size": (512, 512), "zoom": 1.0, "step": 0.5}
    pos = []
    i = 1
    while i < len(argv):
        a = argv[i]
        if a.startswith("--"):
            v = argv[i + 1]
            i += 2
            if a == "--dims":
                opt["dims"] = tuple(int(x) for x in v.lower().split("x"))
            elif a == "--type":
                opt["type"] = v
            elif a == "--bits":
                opt["bits"] = int(v)
            elif a == "--spacing":
                opt["spacing"] = tuple(float(x) for x in v.split(","))
            elif a == "--tf":
                opt["tf"] = v
            elif a == "--view":
                opt["view"] = tuple(float(x) for x in v.split(","))[:2]
            elif a == "--frames":
                opt["frames"] = int(v)
            elif a == "--orbit":
                opt["orbit"] = float(v)
            elif a == "--size":
                opt["size"] = tuple(int(x) for x in v.lower().split("x"))
            elif a == "--zoom":
                opt["zoom"] = float(v)
            elif a == "--step":
                opt["step"] = float(v)
            else:
                sys.exit("vtk_render.py: unknown option " + a)
        else:
            pos.append(a)
            i += 1
    if len(pos) != 2 or "dims" not in opt or "type" not in opt or "tf" not in opt:
        sys.exit(__doc__.split("\n\n")[1])
    opt["in"], opt["prefix"] = pos
    return opt


def read_tf(path):
    tf = {"alpha": [], "color": [], "gradient": 0.0, "shading": True, "ambient": 0.3,
          "diffuse": 0.7, "specular": 0.2, "shininess": 16.0}
    with open(path) as f:
        for line in f:
            w = line.split("#")[0].split()
            if not w:
                continue
            if w[0] == "alpha":
                tf["alpha"].append((float(w[1]), float(w[2])))
            elif w[0] == "color":
                tf["color"].append(tuple(float(x) for x in w[1:5]))
            elif w[0] == "gradient":
                tf["gradient"] = float(w[2]) if w[1] == "on" else 0.0
            elif w[0] == "shading":
                tf["shading"] = w[1] == "on"
            elif w[0] in ("ambient", "diffuse", "specular", "shininess"):
                tf[w[0]] = float(w[1])
            elif w[0] == "light":
                sys.exit("vtk_render.py: only the default light (a headlight)")
            elif w[0] == "mode" and w[1] != "composite":
                sys.exit("vtk_render.py: composite transfer functions only")
            elif w[0] == "units" and w[1] != "value":
                sys.exit("vtk_render.py: a resolved transfer function (units value)")
    if not tf["color"]:
        tf["color"] = [(0.0, 1.0, 1.0, 1.0)]
    return tf


def view_axes(az, el):
    """dctvol's camera axes (docs/RENDER.md section 1), roll 0."""
    a, e = math.radians(az), math.radians(el)
    d = (-math.sin(a) * math.cos(e), math.cos(a) * math.cos(e), math.sin(e))
    r = (math.cos(a), math.sin(a), 0.0)
    u = (math.sin(a) * math.sin(e), -math.cos(a) * math.sin(e), math.cos(e))
    return r, u, d


def main():
    opt = parse_args(sys.argv)
    vtkMultiThreader.SetGlobalMaximumNumberOfThreads(1)
    vtkMultiThreader.SetGlobalDefaultNumberOfThreads(1)
    vtkSMPTools.Initialize(1)
    t_import = time.perf_counter()
    print("import_ms: %.3f" % (1e3 * (t_import - T_START)))

    dims, sp = opt["dims"], opt["spacing"]
    reader = vtkImageReader2()
    reader.SetFileName(opt["in"])
    reader.SetFileDimensionality(3)
    reader.SetDataExtent(0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1)
    reader.SetDataSpacing(*sp)
    reader.SetDataOrigin(0.0, 0.0, 0.0)
    reader.SetNumberOfScalarComponents(1)
    reader.SetDataByteOrderToLittleEndian()
    reader.FileLowerLeftOn()  # row y of the file is y (VTK readers flip y otherwise)
    if opt["type"] == "u8":
        reader.SetDataScalarTypeToUnsignedChar()
    else:
        reader.SetDataScalarTypeToUnsignedShort()
    reader.Update()

    tf = read_tf(opt["tf"])
    smin = min(sp)
    prop = vtkVolumeProperty()
    prop.SetInterpolationTypeToLinear()
    prop.SetScalarOpacityUnitDistance(smin)
    opacity = vtkPiecewiseFunction()
    for v, a in tf["alpha"]:
        opacity.AddPoint(v, a)
    prop.SetScalarOpacity(opacity)
    color = vtkColorTransferFunction()
    for v, r, g, b in tf["color"]:
        color.AddRGBPoint(v, r, g, b)
    prop.SetColor(color)
    if tf["gradient"] > 0:
        gopac = vtkPiecewiseFunction()
        gopac.AddPoint(0.0, 0.0)
        gopac.AddPoint(tf["gradient"] * (sp[0] + sp[1] + sp[2]) / 3.0, 1.0)
        prop.SetGradientOpacity(gopac)
    if tf["shading"]:
        prop.ShadeOn()
        prop.SetAmbient(tf["ambient"])
        prop.SetDiffuse(tf["diffuse"])
        prop.SetSpecular(tf["specular"])
        prop.SetSpecularPower(tf["shininess"])
    else:
        prop.ShadeOff()

    mapper = vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputConnection(reader.GetOutputPort())
    mapper.SetNumberOfThreads(1)
    mapper.AutoAdjustSampleDistancesOff()
    mapper.LockSampleDistanceToInputSpacingOff()
    mapper.SetImageSampleDistance(1.0)
    mapper.SetSampleDistance(opt["step"] * smin)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    ren = vtkRenderer()
    ren.SetBackground(0.0, 0.0, 0.0)
    ren.AddVolume(volume)
    ren.TwoSidedLightingOff()
    ren.AutomaticLightCreationOff()
    light = vtkLight()
    light.SetLightTypeToHeadlight()
    light.SetAmbientColor(1.0, 1.0, 1.0)
    light.SetDiffuseColor(1.0, 1.0, 1.0)
    light.SetSpecularColor(1.0, 1.0, 1.0)
    light.SetIntensity(1.0)
    ren.AddLight(light)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.AddRenderer(ren)
    w, h = opt["size"]
    win.SetSize(w, h)
    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    writer = vtkPNGWriter()
    writer.SetInputConnection(grab.GetOutputPort())

    ext = [(dims[k] - 1) * sp[k] for k in range(3)]
    centre = [e / 2.0 for e in ext]
    diam = math.sqrt(sum(e * e for e in ext)) or 1.0
    scale = opt["zoom"] * min(w, h) / diam  # pixels per world unit
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    cam.SetParallelScale(h / (2.0 * scale))
    print("setup_ms: %.3f" % (1e3 * (time.perf_counter() - t_import)))
    sys.stdout.flush()

    for f in range(opt["frames"]):
        az = opt["view"][0] + f * opt["orbit"]
        r, u, d = view_axes(az, opt["view"][1])
        cam.SetFocalPoint(*centre)
        cam.SetPosition(*[centre[k] - 2.0 * diam * d[k] for k in range(3)])
        cam.SetViewUp(*u)
        cam.SetClippingRange(diam, 3.0 * diam)
        t0 = time.perf_counter()
        win.Render()
        grab.Modified()
        grab.Update()
        t1 = time.perf_counter()
        print("frame: %d\nazimuth: %g\ntime_ms: %.3f" % (f, az, 1e3 * (t1 - t0)))
        sys.stdout.flush()
        writer.SetFileName("%s-%04d.png" % (opt["prefix"], f))
        writer.Write()


if __name__ == "__main__":
    main()
