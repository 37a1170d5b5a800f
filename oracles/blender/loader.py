# crosslight's one fixed Blender loader (ARCHITECTURE.md principle 7: data, not code, crosses into
# oracles). It reads a JSON description written by oracles/blender/blender.cpp, builds the
# scene with bpy, and renders it. Nothing from a scene file is ever executed: every value is
# read from JSON and checked for its type before use; object names are generated here.
#
# Usage: blender -b --factory-startup --python loader.py -- description.json
import json
import math
import os
import sys
import time

import bpy


def fail(msg):
    print("crosslight-loader: error: " + msg, flush=True)
    sys.exit(3)


def number(v, what):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        fail(what + ": expected a finite number")
    return float(v)


def numbers(v, n, what):
    if not isinstance(v, list) or len(v) != n:
        fail(what + ": expected %d numbers" % n)
    return [number(x, what) for x in v]


def matrix(v, what):
    from mathutils import Matrix
    m = numbers(v, 16, what)
    return Matrix([m[0:4], m[4:8], m[8:12], m[12:16]])


def clear_scene():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)
    for coll in (bpy.data.meshes, bpy.data.materials, bpy.data.lights, bpy.data.cameras):
        for item in list(coll):
            coll.remove(item)


def image_texture(nt, t, folder, pack):
    """An image node reading our premultiplied linear EXR (no colour transform)."""
    if not isinstance(t, dict) or not isinstance(t.get("file"), str):
        fail("material texture: a file name is required")
    name = t["file"]
    if "/" in name or "\\" in name or name.startswith("."):
        fail("material texture: a bare file name in the output folder is required")
    img = bpy.data.images.load(os.path.join(folder, name), check_existing=False)
    img.colorspace_settings.name = "Non-Color"
    if pack:
        img.pack()
    node = nt.nodes.new("ShaderNodeTexImage")
    node.image = img
    if t.get("interpolation") not in ("Closest", "Linear"):
        fail("material texture: interpolation must be Closest or Linear")
    node.interpolation = t["interpolation"]
    if t.get("extension") not in ("REPEAT", "EXTEND"):
        fail("material texture: extension must be REPEAT or EXTEND")
    node.extension = t["extension"]
    node.projection = "FLAT"
    return node


def make_material(i, d, folder, pack):
    mat = bpy.data.materials.new("mat%d" % i)
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    kind = d.get("kind")
    color = numbers(d.get("color"), 3, "material color")
    if kind == "diffuse":
        bsdf = nt.nodes.new("ShaderNodeBsdfDiffuse")
        bsdf.inputs["Roughness"].default_value = 0.0  # Lambert only at roughness 0 (Cycles)
    elif kind == "mirror":
        bsdf = nt.nodes.new("ShaderNodeBsdfGlossy")
        bsdf.distribution = "SHARP"
    elif kind == "glass":
        bsdf = nt.nodes.new("ShaderNodeBsdfGlass")
        bsdf.distribution = "SHARP"
        bsdf.inputs["IOR"].default_value = number(d.get("ior"), "glass ior")
    else:
        fail("unknown material kind")
    bsdf.inputs["Color"].default_value = color + [1.0]
    if d.get("texture") is not None:
        tex = image_texture(nt, d["texture"], folder, pack)
        nt.links.new(tex.outputs["Color"], bsdf.inputs["Color"])
    shader = bsdf
    emission = numbers(d.get("emission"), 3, "material emission")
    if max(emission) > 0.0:
        em = nt.nodes.new("ShaderNodeEmission")
        em.inputs["Color"].default_value = emission + [1.0]
        em.inputs["Strength"].default_value = 1.0
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(bsdf.outputs[0], add.inputs[0])
        nt.links.new(em.outputs[0], add.inputs[1])
        shader = add
    nt.links.new(shader.outputs[0], out.inputs["Surface"])
    mat.diffuse_color = numbers(d.get("viewport_color"), 3, "viewport color") + [1.0]
    return mat


def make_ao_material(ao_d):
    """[ambient_occlusion]: white emission of strength = the AO node's unoccluded fraction."""
    mat = bpy.data.materials.new("ambient_occlusion")
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    ao = nt.nodes.new("ShaderNodeAmbientOcclusion")
    ao.samples = int(number(ao_d.get("node_samples"), "ao node samples"))
    ao.only_local = False
    ao.inside = False
    ao.inputs["Distance"].default_value = number(ao_d.get("distance"), "ao distance")
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = [1.0, 1.0, 1.0, 1.0]
    nt.links.new(ao.outputs["AO"], em.inputs["Strength"])
    nt.links.new(em.outputs[0], out.inputs["Surface"])
    return mat


def make_mesh(i, d, materials):
    pos = d.get("positions")
    idx = d.get("indices")
    if not isinstance(pos, list) or len(pos) % 3 or not isinstance(idx, list) or len(idx) % 3:
        fail("mesh %d: positions and indices must be flat lists of triples" % i)
    verts = [tuple(numbers(pos[k:k + 3], 3, "position")) for k in range(0, len(pos), 3)]
    faces = []
    for k in range(0, len(idx), 3):
        f = idx[k:k + 3]
        if not all(isinstance(x, int) and not isinstance(x, bool) and 0 <= x < len(verts) for x in f):
            fail("mesh %d: index out of range" % i)
        faces.append(tuple(f))
    me = bpy.data.meshes.new("mesh%d" % i)
    me.from_pydata(verts, [], faces)
    me.update()
    uvs = d.get("uvs")
    if uvs is not None:
        if not isinstance(uvs, list) or len(uvs) != 2 * len(verts):
            fail("mesh %d: uvs must be one pair per position" % i)
        layer = me.uv_layers.new(name="uv")
        for loop in me.loops:  # one uv per position: a loop takes its vertex's
            k = loop.vertex_index
            layer.data[loop.index].uv = (number(uvs[2 * k], "uv"), number(uvs[2 * k + 1], "uv"))
    smooth = bool(d.get("smooth"))
    for p in me.polygons:
        p.use_smooth = smooth
    m = d.get("material")
    if not isinstance(m, int) or isinstance(m, bool) or not 0 <= m < len(materials):
        fail("mesh %d: bad material index" % i)
    me.materials.append(materials[m])
    ob = bpy.data.objects.new("obj%d" % i, me)
    bpy.context.scene.collection.objects.link(ob)


def make_light(i, d):
    kind = d.get("type")
    if kind not in ("POINT", "SUN", "SPOT", "AREA"):
        fail("light %d: bad type" % i)
    li = bpy.data.lights.new("light%d" % i, kind)
    li.color = numbers(d.get("color"), 3, "light color")
    li.energy = number(d.get("energy"), "light energy")
    li.use_shadow = bool(d.get("shadows"))
    if kind in ("POINT", "SPOT"):
        li.shadow_soft_size = 0.0
    if kind == "SUN":
        li.angle = 0.0
    if kind == "SPOT":
        li.spot_size = number(d.get("spot_size"), "spot size")
        li.spot_blend = number(d.get("spot_blend"), "spot blend")
    if kind == "AREA":
        li.shape = "RECTANGLE"
        li.size = number(d.get("size_x"), "area size x")
        li.size_y = number(d.get("size_y"), "area size y")
    if hasattr(li, "cycles"):
        li.cycles.max_bounces = 1024
        li.cycles.use_multiple_importance_sampling = True
    if hasattr(li, "use_custom_distance"):
        li.use_custom_distance = False
    ob = bpy.data.objects.new("lightobj%d" % i, li)
    ob.matrix_world = matrix(d.get("matrix"), "light matrix")
    # Our lights are not objects: camera, mirror and glass rays do not see them.
    for attr in ("visible_camera", "visible_glossy", "visible_transmission"):
        if hasattr(ob, attr):
            setattr(ob, attr, False)
    bpy.context.scene.collection.objects.link(ob)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 1:
        fail("usage: ... --python loader.py -- description.json")
    with open(argv[0], "r", encoding="utf-8") as f:
        d = json.load(f)
    if d.get("format") != 1:
        fail("unknown description format")
    clear_scene()
    scene = bpy.context.scene
    r = scene.render
    engine = d.get("engine")
    if engine not in ("CYCLES", "BLENDER_EEVEE", "BLENDER_WORKBENCH"):
        fail("bad engine")
    r.engine = engine
    r.resolution_x = int(number(d.get("width"), "width"))
    r.resolution_y = int(number(d.get("height"), "height"))
    r.resolution_percentage = 100
    r.pixel_aspect_x = r.pixel_aspect_y = 1.0
    r.film_transparent = False
    r.threads_mode = "FIXED"
    r.threads = int(number(d.get("threads"), "threads"))
    im = r.image_settings
    im.file_format = "OPEN_EXR"
    im.color_depth = "32"
    im.color_mode = "RGB"
    im.exr_codec = "ZIP"
    vs = scene.view_settings
    vs.view_transform = "Standard"
    vs.look = "None"
    vs.exposure = 0.0
    vs.gamma = 1.0
    r.dither_intensity = 0.0

    world = bpy.data.worlds.new("world")
    scene.world = world
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    wc = numbers(d.get("world"), 3, "world colour")
    bg.inputs["Color"].default_value = wc + [1.0]
    bg.inputs["Strength"].default_value = 1.0
    world.color = wc

    cam_d = d.get("camera")
    cam = bpy.data.cameras.new("camera")
    cam.sensor_fit = "VERTICAL"
    cam.shift_x = cam.shift_y = 0.0
    if cam_d.get("type") == "ORTHO":
        cam.type = "ORTHO"
        cam.ortho_scale = number(cam_d.get("ortho_scale"), "ortho scale")
    else:
        cam.type = "PERSP"
        cam.angle = number(cam_d.get("fov"), "fov")
    cam.clip_start = number(cam_d.get("clip_start"), "clip start")
    cam.clip_end = number(cam_d.get("clip_end"), "clip end")
    cam_ob = bpy.data.objects.new("camera", cam)
    cam_ob.matrix_world = matrix(cam_d.get("matrix"), "camera matrix")
    scene.collection.objects.link(cam_ob)
    scene.camera = cam_ob

    folder = d.get("output_dir")
    if not isinstance(folder, str):
        fail("output_dir is required")
    pack = isinstance(d.get("save_blend"), str)
    materials = [make_material(i, m, folder, pack) for i, m in enumerate(d.get("materials", []))]
    ao_d = d.get("ambient_occlusion")
    if ao_d is not None:
        if not isinstance(ao_d, dict):
            fail("ambient_occlusion must be an object")
        ao_mat = make_ao_material(ao_d)
        materials = [ao_mat for _ in materials]
    # With diffuse bounces asked for, emissive meshes are reached by BSDF rays only (as in
    # pathtrace): no NEE to them, so a bounce count means the same for both (blender.h).
    if not bool((d.get("cycles") or {}).get("emitters_as_lights", True)):
        for mat in materials:
            mat.cycles.sample_as_light = False
    for i, m in enumerate(d.get("meshes", [])):
        make_mesh(i, m, materials)
    for i, l in enumerate(d.get("lights", [])):
        make_light(i, l)

    if engine == "CYCLES":
        c = scene.cycles
        cs = d.get("cycles")
        c.device = "CPU"
        c.samples = int(number(cs.get("samples"), "samples"))
        c.use_adaptive_sampling = False
        c.use_denoising = False
        c.use_animated_seed = False
        c.pixel_filter_type = "GAUSSIAN"
        c.filter_width = 0.01  # the hard minimum: samples within +-0.015 px of the centre
        c.max_bounces = int(number(cs.get("max_bounces"), "max bounces"))
        c.diffuse_bounces = int(number(cs.get("diffuse_bounces"), "diffuse bounces"))
        c.glossy_bounces = int(number(cs.get("glossy_bounces"), "glossy bounces"))
        c.transmission_bounces = int(number(cs.get("transmission_bounces"), "transmission bounces"))
        c.transparent_max_bounces = 8
        c.volume_bounces = 0
        c.caustics_reflective = bool(cs.get("caustics"))
        c.caustics_refractive = bool(cs.get("caustics"))
        c.blur_glossy = 0.0
        c.sample_clamp_direct = 0.0
        c.sample_clamp_indirect = 0.0
        c.light_sampling_threshold = 0.0
        c.film_exposure = 1.0
    elif engine == "BLENDER_EEVEE":
        e = scene.eevee
        es = d.get("eevee")
        e.taa_render_samples = int(number(es.get("samples"), "samples"))
        e.use_gtao = ao_d is not None  # the AO node reads GTAO in EEVEE
        if ao_d is not None:
            e.gtao_distance = number(ao_d.get("distance"), "ao distance")
        e.use_ssr = False
        e.use_bloom = False
        e.use_soft_shadows = bool(es.get("soft_shadows"))
        e.light_threshold = 1e-7  # else a distance window dims every light (oracles/CONVENTIONS.md "EEVEE lights")
        e.shadow_cube_size = str(int(number(es.get("shadow_map"), "shadow map")))
        e.shadow_cascade_size = str(int(number(es.get("shadow_map"), "shadow map")))
        e.use_shadow_high_bitdepth = True
        r.filter_size = number(es.get("filter_size"), "filter size")
    else:
        sh = scene.display.shading
        sh.light = "FLAT"
        sh.color_type = "MATERIAL"
        scene.display.render_aa = "OFF"

    save = d.get("save_blend")
    if isinstance(save, str) and save:
        if not os.path.isabs(save):
            fail("save_blend must be an absolute path")
        bpy.ops.wm.save_as_mainfile(filepath=save, check_existing=False)
    if d.get("render") is False:
        return
    out_dir = d.get("output_dir")
    if not isinstance(out_dir, str) or not os.path.isabs(out_dir):
        fail("output_dir must be an absolute path")
    seeds = d.get("seeds")
    if not isinstance(seeds, list) or not seeds:
        fail("seeds must be a non-empty list")
    for s in seeds:
        seed = int(number(s, "seed"))
        if engine == "CYCLES":
            scene.cycles.seed = seed
        r.filepath = os.path.join(out_dir, "render_%d.exr" % seed)
        # The render's own clock, without Blender's start-up and the scene build: what a study
        # plots as this oracle's time.
        started = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        print("crosslight-loader: rendered seed %d in %.6f s" % (seed, time.perf_counter() - started), flush=True)


main()
