"""Run by tests/test_blender_judge.py in its own process (Blender as a Python module, bpy):
load a MatCap, render an orthographic sphere with Workbench, print what Blender reports.

    python blender_child.py MATCAP OUT.png R,G,B SIZE   (R,G,B: the object colour, linear)

Prints one JSON line: {"specular_pass": bool, "name": str}. The sphere (radius 1, smooth) is
seen from -y along +y with an orthographic scale of 2.1 (litsphere's fit: 2 x 1.05 r), the
view transform 'Standard' (plain sRGB), 8 AA samples, transparent film, 8-bit PNG.
"""

import json
import math
import sys

import bpy

matcap, out, colour, size = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
bpy.ops.wm.read_factory_settings(use_empty=True)
light = bpy.context.preferences.studio_lights.load(matcap, "MATCAP")
scene = bpy.context.scene
scene.render.engine = "BLENDER_WORKBENCH"
scene.render.resolution_x = scene.render.resolution_y = size
scene.render.resolution_percentage = 100
scene.display.render_aa = "8"
shading = scene.display.shading
shading.light = "MATCAP"
shading.studio_light = light.name
shading.color_type = "SINGLE"
shading.single_color = [float(c) for c in colour.split(",")]
shading.show_specular_highlight = True
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.world = bpy.data.worlds.new("world")
bpy.ops.mesh.primitive_uv_sphere_add(segments=256, ring_count=128, radius=1.0)
bpy.ops.object.shade_smooth()
cam = bpy.data.cameras.new("cam")
cam.type = "ORTHO"
cam.ortho_scale = 2.1
obj = bpy.data.objects.new("cam", cam)
obj.location = (0.0, -10.0, 0.0)
obj.rotation_euler = (math.pi / 2, 0.0, 0.0)
scene.collection.objects.link(obj)
scene.camera = obj
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_depth = "8"
scene.render.film_transparent = True
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
# (Blender reads a MatCap's pixels, and learns of its passes, when it first draws with it)
print(json.dumps({"specular_pass": bool(light.has_specular_highlight_pass), "name": light.name}))
