"""hair-toolkit's Blender add-on (issue 20): the strand files and run folders of `hairrecon run`
in Blender 3.4 and later.

File > Import > hair-toolkit strands (.hair, .data, .ply): a hair Curves object, with the strand
colours as the point attribute "strand_color" (linear RGB, a vector) where the file has them.
File > Import > hair-toolkit run folder: the output hair, the head it sits on (head.obj), and
optionally the run's cameras as Blender cameras with their frames as backgrounds.

The files are in the run's head frame (metres, y up, the face along +z); Blender's world is z up,
so everything is parented to an empty turned 90 degrees about x (the face looks along -y, toward
Blender's front view). Headless: tools/blender/import_run.py.
"""

bl_info = {
    "name": "hair-toolkit import",
    "author": "hair-toolkit",
    "version": (1, 0, 0),
    "blender": (3, 4, 0),
    "location": "File > Import",
    "description": "Strands (.hair, .data, .ply) as hair Curves, and hairrecon run folders with head and cameras",
    "category": "Import-Export",
}

import json
import math
import os
import time

if "bpy" in locals():
    import importlib
    importlib.reload(strand_files)  # noqa: F821 (re-registration inside Blender)
else:
    from . import strand_files

import bpy
import numpy as np
from bpy.props import BoolProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ImportHelper


def _link(obj, collection=None):
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj


def curves_from_strands(strands, name, radius=0.0002):
    """A hair Curves object with one curve per strand.

    Blender 3.4's Python cannot size a Curves data-block, so the strands go in as a legacy
    poly-curve and Blender's own operator converts it (3.4 has convert(target='CURVES'))."""
    legacy = bpy.data.curves.new(name, "CURVE")
    legacy.dimensions = "3D"
    points = np.empty((strands.num_points, 4), dtype=np.float32)
    points[:, :3] = strands.points
    points[:, 3] = 1.0
    start = 0
    for n in strands.counts.tolist():
        spline = legacy.splines.new("POLY")
        spline.points.add(n - 1)
        spline.points.foreach_set("co", points[start:start + n].ravel())
        start += n
    obj = _link(bpy.data.objects.new(name, legacy))
    for other in bpy.context.view_layer.objects.selected:
        other.select_set(False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.convert(target="CURVES")
    obj = bpy.context.view_layer.objects.active
    if legacy.users == 0:
        bpy.data.curves.remove(legacy)
    curves = obj.data
    curves.name = name
    radii = curves.attributes.get("radius") or curves.attributes.new("radius", "FLOAT", "POINT")
    radii.data.foreach_set("value", np.full(strands.num_points, radius, dtype=np.float32))
    if strands.colours is not None:
        # A vector named other than "color": Cycles 3.4 renders a Curves object's FLOAT_COLOR
        # attribute, and any attribute named "color", as black (measured); this one it reads.
        colour = curves.attributes.new("strand_color", "FLOAT_VECTOR", "POINT")
        colour.data.foreach_set("vector", strands.colours.ravel())
    obj.data.materials.append(hair_material(strands.colours is not None))
    return obj


def hair_material(coloured):
    """Principled Hair by its colour: the strands' "color" attribute where they have one."""
    name = "hair-toolkit hair" + (" (coloured)" if coloured else "")
    material = bpy.data.materials.get(name)
    if material:
        return material
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    output = nodes.new("ShaderNodeOutputMaterial")
    bsdf = nodes.new("ShaderNodeBsdfHairPrincipled")
    bsdf.parametrization = "COLOR"
    bsdf.inputs["Roughness"].default_value = 0.3
    bsdf.inputs["Radial Roughness"].default_value = 0.6
    bsdf.inputs["Color"].default_value = (0.12, 0.07, 0.04, 1.0)
    links.new(bsdf.outputs[0], output.inputs["Surface"])
    if coloured:
        attribute = nodes.new("ShaderNodeAttribute")
        attribute.attribute_name = "strand_color"
        attribute.attribute_type = "GEOMETRY"
        links.new(attribute.outputs["Color"], bsdf.inputs["Color"])
    return material


def import_head(path, name="head"):
    before = set(bpy.data.objects)
    if hasattr(bpy.ops.wm, "obj_import"):
        bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    else:
        bpy.ops.import_scene.obj(filepath=path, axis_forward="Y", axis_up="Z")
    new = [o for o in bpy.data.objects if o not in before]
    if not new:
        raise RuntimeError("%s: Blender's OBJ importer made no object" % path)
    head = new[0]
    head.name = name
    # Imported as written (no axis conversion, no rotation): the run's empty turns y up into z up.
    head.rotation_euler = (0.0, 0.0, 0.0)
    skin = bpy.data.materials.get("hair-toolkit skin") or bpy.data.materials.new("hair-toolkit skin")
    skin.use_nodes = True
    principled = skin.node_tree.nodes.get("Principled BSDF")
    if principled:
        principled.inputs["Base Color"].default_value = (0.78, 0.56, 0.45, 1.0)
        principled.inputs["Roughness"].default_value = 0.6
    if not head.data.materials:
        head.data.materials.append(skin)
    return head


def import_cameras(run_dir, parent, collection):
    """cameras.json's frames as Blender cameras (OpenCV's x right, y down, z forward turned into
    Blender's -z forward, y up), each with its frame as the background image."""
    with open(os.path.join(run_dir, "cameras.json")) as f:
        rig = json.load(f)
    made = []
    for i, frame in enumerate(rig["frames"]):
        width = frame.get("width", rig["width"])
        height = frame.get("height", rig["height"])
        fx = frame.get("fx", rig["fx"])
        world_to_camera = np.array(frame["world_to_camera"], dtype=np.float64).reshape(4, 4)
        camera_to_world = np.linalg.inv(world_to_camera) @ np.diag([1.0, -1.0, -1.0, 1.0])
        data = bpy.data.cameras.new("camera-%03d" % i)
        data.sensor_fit = "HORIZONTAL"
        data.sensor_width = 36.0
        data.lens = fx * 36.0 / width
        data.clip_start = 0.01
        image_path = os.path.join(run_dir, frame["file"])
        if os.path.exists(image_path):
            background = data.background_images.new()
            background.image = bpy.data.images.load(image_path, check_existing=True)
            data.show_background_images = True
        camera = _link(bpy.data.objects.new("camera-%03d" % i, data), collection)
        camera.parent = parent
        camera.matrix_parent_inverse.identity()
        camera.matrix_basis = [list(row) for row in camera_to_world]
        camera["frame_file"] = frame["file"]
        camera["width"], camera["height"] = width, height
        made.append(camera)
    return made


def import_run(run_dir, hair_file="hair.hair", cameras=False, radius=0.0002):
    """Imports a run folder; returns what was made and how long it took, for the headless check."""
    started = time.time()
    run_dir = os.path.abspath(run_dir)
    hair_path = os.path.join(run_dir, hair_file)
    if not os.path.exists(hair_path):
        raise FileNotFoundError("%s: missing: not a run folder with hair (hairrecon run --index writes %s)" % (hair_path, hair_file))
    collection = bpy.data.collections.new("hair-toolkit " + os.path.basename(run_dir.rstrip("/")))
    bpy.context.scene.collection.children.link(collection)
    root = _link(bpy.data.objects.new("run (head frame)", None), collection)
    root.rotation_euler = (math.pi / 2, 0.0, 0.0)
    report = {"run": run_dir}
    strands = strand_files.read_strands(hair_path)
    hair = curves_from_strands(strands, "hair", radius)
    for c in hair.users_collection:
        c.objects.unlink(hair)
    collection.objects.link(hair)
    hair.parent = root
    report["hair"] = {"file": hair_file, "curves": len(hair.data.curves), "points": len(hair.data.points), "coloured": strands.colours is not None}
    head_path = os.path.join(run_dir, "head.obj")
    if os.path.exists(head_path):
        head = import_head(head_path)
        for c in head.users_collection:
            c.objects.unlink(head)
        collection.objects.link(head)
        head.parent = root
        report["head"] = {"vertices": len(head.data.vertices), "faces": len(head.data.polygons)}
    if cameras and os.path.exists(os.path.join(run_dir, "cameras.json")):
        report["cameras"] = len(import_cameras(run_dir, root, collection))
    report["seconds"] = time.time() - started
    return report


class ImportHairStrands(bpy.types.Operator, ImportHelper):
    """Import hair strands as a hair Curves object"""
    bl_idname = "import_curves.hair_toolkit_strands"
    bl_label = "Import hair-toolkit strands"
    bl_options = {"REGISTER", "UNDO"}
    filter_glob: StringProperty(default="*.hair;*.data;*.ply", options={"HIDDEN"})
    radius: FloatProperty(name="Radius", description="Strand radius, metres", default=0.0002, min=0.0, soft_max=0.005)
    y_up: BoolProperty(name="Y up (head frame)", description="Turn the file's y-up head frame into Blender's z up", default=True)

    def execute(self, context):
        try:
            strands = strand_files.read_strands(self.filepath)
        except (strand_files.StrandFileError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        obj = curves_from_strands(strands, os.path.splitext(os.path.basename(self.filepath))[0], self.radius)
        if self.y_up:
            obj.rotation_euler = (math.pi / 2, 0.0, 0.0)
        self.report({"INFO"}, "%d strands, %d points" % (strands.num_strands, strands.num_points))
        return {"FINISHED"}


class ImportHairRun(bpy.types.Operator, ImportHelper):
    """Import a hairrecon run folder: the hair, the head and optionally the cameras"""
    bl_idname = "import_scene.hair_toolkit_run"
    bl_label = "Import hair-toolkit run folder"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ""
    use_filter_folder = True
    directory: StringProperty(subtype="DIR_PATH")
    cameras: BoolProperty(name="Cameras", description="The run's cameras with their frames as backgrounds", default=False)
    radius: FloatProperty(name="Radius", description="Strand radius, metres", default=0.0002, min=0.0, soft_max=0.005)

    def execute(self, context):
        try:
            report = import_run(self.directory or os.path.dirname(self.filepath), cameras=self.cameras, radius=self.radius)
        except (strand_files.StrandFileError, OSError, RuntimeError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "hair: %d curves in %.1f s" % (report["hair"]["curves"], report["seconds"]))
        return {"FINISHED"}


def _menu(self, context):
    self.layout.operator(ImportHairStrands.bl_idname, text="hair-toolkit strands (.hair, .data, .ply)")
    self.layout.operator(ImportHairRun.bl_idname, text="hair-toolkit run folder")


def register():
    bpy.utils.register_class(ImportHairStrands)
    bpy.utils.register_class(ImportHairRun)
    bpy.types.TOPBAR_MT_file_import.append(_menu)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu)
    bpy.utils.unregister_class(ImportHairRun)
    bpy.utils.unregister_class(ImportHairStrands)
