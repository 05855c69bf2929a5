"""Headless import of a hairrecon run folder with hair-toolkit's add-on, and optionally a small
Cycles picture of the hair on the head.

  blender -b --factory-startup --python tools/blender/import_run.py -- RUN_DIR   (headless; without -b,
                                                                             Blender opens on the run)
          [--hair hair.hair] [--cameras] [--json OUT.json] [--render OUT.png --size 320 --samples 16]
          [--save OUT.blend]

Prints what was imported (curves, points, head, cameras, seconds) and writes it to --json. Exit
codes: 0, 2 usage, 3 a missing file, 4 a malformed strand file. The add-on is taken from beside
this script, so it needs no installing.
"""
import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402
import numpy as np  # noqa: E402
from mathutils import Vector  # noqa: E402

import hair_toolkit_import as addon  # noqa: E402


def render(path, size, samples, report):
    """One small Cycles frame of the hair on the head, from the front and a little to the side."""
    scene = bpy.context.scene
    hair = bpy.data.objects["hair"]
    bpy.context.view_layer.update()
    corners = [hair.matrix_world @ Vector(c) for c in hair.bound_box]
    centre = sum(corners, Vector()) / 8
    extent = max((c - centre).length for c in corners)
    data = bpy.data.cameras.new("picture")
    data.lens = 50
    camera = bpy.data.objects.new("picture", data)
    scene.collection.objects.link(camera)
    # Blender's front is -y (the run's empty turns the face there); 30 degrees to the right, a little above.
    azimuth, elevation, distance = math.radians(30), math.radians(10), extent * 2.9
    camera.location = centre + Vector((distance * math.sin(azimuth) * math.cos(elevation), -distance * math.cos(azimuth) * math.cos(elevation),
                                       distance * math.sin(elevation)))
    camera.rotation_euler = (centre - camera.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 4.0
    sun.rotation_euler = (math.radians(50), 0, math.radians(30))
    scene.collection.objects.link(sun)
    world = scene.world or bpy.data.worlds.new("world")
    scene.world = world
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.6
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = path
    started = time.time()
    bpy.ops.render.render(write_still=True)
    seconds = time.time() - started
    # How much of the picture is drawn: pixels that differ from the corner's (the background).
    image = bpy.data.images.load(path)
    pixels = np.array(image.pixels[:], dtype=np.float32).reshape(-1, 4)[:, :3]
    drawn = float(np.mean(np.abs(pixels - pixels[0]).sum(axis=1) > 0.1))
    report["render"] = {"file": path, "size": size, "samples": samples, "seconds": seconds, "drawn_fraction": drawn}


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="import_run.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir")
    parser.add_argument("--hair", default="hair.hair", help="the strand file in the run folder (.hair, .data or .ply)")
    parser.add_argument("--cameras", action="store_true", help="the run's cameras with their frames as backgrounds")
    parser.add_argument("--json", help="write what was imported here")
    parser.add_argument("--render", help="a small Cycles picture of the hair on the head (PNG)")
    parser.add_argument("--size", type=int, default=320)
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--save", help="save the scene as a .blend")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        sys.exit(2 if e.code else 0)
    if bpy.app.background:
        bpy.ops.wm.read_factory_settings(use_empty=True)  # An empty scene, not the startup cube.
    addon.register()
    try:
        report = addon.import_run(args.run_dir, hair_file=args.hair, cameras=args.cameras)
    except FileNotFoundError as e:
        print("import_run: %s" % e, file=sys.stderr)
        sys.exit(3)
    except addon.strand_files.StrandFileError as e:
        print("import_run: %s" % e, file=sys.stderr)
        sys.exit(4)
    if args.render:
        render(os.path.abspath(args.render), args.size, args.samples, report)
    if args.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))
    text = json.dumps(report, indent=1)
    print("import_run: " + text)
    if args.json:
        with open(args.json + ".tmp", "w") as f:
            f.write(text)
        os.replace(args.json + ".tmp", args.json)


# Headless, Blender ignores a script's exit status unless the process itself exits with it; with
# a window (blender --python import_run.py -- RUN), Blender stays open on the imported run.
try:
    main()
except SystemExit as e:
    sys.stdout.flush()
    if bpy.app.background or e.code:
        os._exit(e.code if isinstance(e.code, int) else 1)
if bpy.app.background:
    sys.stdout.flush()
    os._exit(0)
