"""Scene building blocks for real Blender (bpy 4.5), shared by make_fixtures.py and
make_cube_cracked.py: Voronoi-fractured cubes, thin slivers, a Cornell box, materials, export
and the facts a test can check (piece count, volume, bounding box).

Everything random is seeded (Python's random.Random), so the same arguments build the same
geometry. Import this from a script run as `python3 tools/SCRIPT.py ...` (needs `import bpy`).
"""
import math
import random

import bpy  # first: it makes bmesh and mathutils importable
import bmesh  # noqa: E402
from mathutils import Euler, Matrix, Vector

# Colours of the classic Cornell box (linear RGB), as in Blender scenes people make of it.
WHITE = (0.73, 0.73, 0.73)
RED = (0.63, 0.065, 0.05)
GREEN = (0.14, 0.45, 0.091)
ICE_IOR = 1.31


def reset():
    """An empty scene (no default cube, camera or light)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)


def material(name, color, transmission=0.0, ior=1.5, roughness=0.5):
    """A Principled BSDF material. Blender's COLLADA exporter keeps only the base colour and the
    IOR (as a <lambert> with <index_of_refraction>): glass is lost, hence the override files."""
    m = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Transmission Weight"].default_value = transmission
    bsdf.inputs["IOR"].default_value = ior
    bsdf.inputs["Roughness"].default_value = roughness
    m.diffuse_color = (*color, 1.0)
    return m


def ice_material():
    return material("ice", (1.0, 1.0, 1.0), transmission=1.0, ior=ICE_IOR, roughness=0.1)


def _clip(bm, point, normal):
    """Keeps the part of the closed mesh `bm` on the side of the plane opposite `normal`, and
    closes the cut with one polygon, so the result is again a closed convex mesh."""
    if all((v.co - point).dot(normal) <= 1e-9 for v in bm.verts):
        return  # the plane misses the cell: nothing to cut
    geom = bm.verts[:] + bm.edges[:] + bm.faces[:]
    res = bmesh.ops.bisect_plane(bm, geom=geom, plane_co=point, plane_no=normal, dist=1e-9, clear_outer=True)
    cut = [e for e in res["geom_cut"] if isinstance(e, bmesh.types.BMEdge)]
    boundary = [e for e in cut if e.is_valid and e.is_boundary]
    if boundary:
        bmesh.ops.holes_fill(bm, edges=boundary, sides=0)


def _box(size):
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    for v in bm.verts:
        v.co = Vector((v.co.x * size[0], v.co.y * size[1], v.co.z * size[2]))
    return bm


def voronoi_points(size, count, seed):
    """The seeded points whose Voronoi cells `voronoi_cells` returns, in the same order."""
    rng = random.Random(seed)
    h = size / 2
    return [Vector((rng.uniform(-h, h), rng.uniform(-h, h), rng.uniform(-h, h))) for _ in range(count)]


def voronoi_cells(size, count, seed):
    """The Voronoi cells of `count` seeded random points inside a cube of edge `size` centred on
    the origin, each cut from the cube by repeated bisection with the planes half-way between its
    point and every other point. Returns closed bmeshes (convex polyhedra) that tile the cube."""
    points = voronoi_points(size, count, seed)
    cells = []
    for i, p in enumerate(points):
        bm = _box((size, size, size))
        others = sorted((q for j, q in enumerate(points) if j != i), key=lambda q: (q - p).length)
        for q in others:
            _clip(bm, (p + q) / 2, (q - p).normalized())
        cells.append(_finish(bm))
    return cells


def slivers(size, cuts, tilt):
    """A box of edge `size` cut by parallel planes at heights `cuts` (offsets along the slightly
    tilted normal `tilt`): thin slabs, the worst case for inertia (ratios of 10^3 and more)."""
    n = Vector(tilt).normalized()
    bounds = [-math.inf, *cuts, math.inf]
    pieces = []
    for lo, hi in zip(bounds, bounds[1:]):
        bm = _box((size, size, size))
        if hi != math.inf:
            _clip(bm, n * hi, n)
        if lo != -math.inf:
            _clip(bm, n * lo, -n)
        pieces.append(_finish(bm))
    return pieces


def _finish(bm):
    bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=1e-9)
    bmesh.ops.dissolve_degenerate(bm, edges=bm.edges, dist=1e-9)
    bmesh.ops.recalc_face_normals(bm, faces=bm.faces)
    assert all(e.is_manifold for e in bm.edges), "a cell is not closed"
    assert len(bm.verts) - len(bm.edges) + len(bm.faces) == 2, "a cell is not a polyhedron"
    return bm


def add_pieces(cells, name, mat, offset=(0, 0, 0), origin="world"):
    """One mesh object per cell, named name_000, name_001, …, moved by `offset`.
    `origin` "world": every object's origin is the world origin (identity transform, vertices
    in world coordinates); "com": each object's origin is its piece's centre of mass (volume
    centroid) and the vertices are relative to it."""
    objects = []
    for i, bm in enumerate(cells):
        me = bpy.data.meshes.new(f"{name}_{i:03d}")
        bm.to_mesh(me)
        me.transform(Matrix.Translation(Vector(offset)))
        me.materials.append(mat)
        ob = bpy.data.objects.new(f"{name}_{i:03d}", me)
        bpy.context.scene.collection.objects.link(ob)
        objects.append(ob)
    if origin == "com":
        bpy.ops.object.select_all(action="DESELECT")
        for ob in objects:
            ob.select_set(True)
        bpy.context.view_layer.objects.active = objects[0]
        bpy.ops.object.origin_set(type="ORIGIN_CENTER_OF_VOLUME", center="MEDIAN")
        bpy.ops.object.select_all(action="DESELECT")
    return objects


def rotate_objects_keep_shape(objects, seed):
    """Gives every object a seeded rotation while counter-rotating its mesh, so the world shape
    is unchanged but each object transform carries a real rotation (for decomposed exports)."""
    rng = random.Random(seed)
    for ob in objects:
        euler = (rng.uniform(-math.pi, math.pi), rng.uniform(-1.2, 1.2), rng.uniform(-math.pi, math.pi))
        rot = Euler(euler).to_matrix().to_4x4()
        ob.data.transform(rot.inverted())
        ob.rotation_euler = euler


def parent_under_empty(objects, name, location, rotation_euler, scale):
    """Parents the objects under a new empty with the given transform: their transforms become
    local to the empty, so the world shape is the empty's transform applied to what was built."""
    empty = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(empty)
    empty.location = location
    empty.rotation_euler = rotation_euler
    empty.scale = scale
    for ob in objects:
        ob.parent = empty
    bpy.context.view_layer.update()
    return empty


def plane(name, corners, mat):
    """An open quad through four corners (counter-clockwise seen from the side it faces)."""
    me = bpy.data.meshes.new(name)
    me.from_pydata([Vector(c) for c in corners], [], [(0, 1, 2, 3)])
    me.materials.append(mat)
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def cornell_box(half_x, half_y, height, light_power_w, light_size):
    """The walls of a Cornell box as open planes facing into the room: white floor (z = 0),
    ceiling and back wall, red left wall (−x), green right wall (+x), no front wall; a square
    area light of `light_power_w` watts 2 cm below the ceiling, facing down."""
    white, red, green = material("white", WHITE), material("red", RED), material("green", GREEN)
    x, y, z = half_x, half_y, height
    plane("floor", [(-x, -y, 0), (x, -y, 0), (x, y, 0), (-x, y, 0)], white)
    plane("ceiling", [(-x, -y, z), (-x, y, z), (x, y, z), (x, -y, z)], white)
    plane("back", [(-x, y, 0), (x, y, 0), (x, y, z), (-x, y, z)], white)
    plane("left", [(-x, -y, 0), (-x, y, 0), (-x, y, z), (-x, -y, z)], red)
    plane("right", [(x, -y, 0), (x, -y, z), (x, y, z), (x, y, 0)], green)
    data = bpy.data.lights.new("Area", "AREA")
    data.energy = light_power_w
    data.shape = "SQUARE"
    data.size = light_size
    light = bpy.data.objects.new("Area", data)
    bpy.context.scene.collection.objects.link(light)
    light.location = (0, 0, z - 0.02)


def camera(location, look_at, xfov_deg, aspect=16 / 9):
    """A camera at `location` looking at `look_at` with +Z up and the given horizontal FOV."""
    data = bpy.data.cameras.new("Camera")
    data.sensor_fit = "HORIZONTAL"
    data.angle = math.radians(xfov_deg)
    ob = bpy.data.objects.new("Camera", data)
    bpy.context.scene.collection.objects.link(ob)
    ob.location = location
    direction = Vector(look_at) - Vector(location)
    ob.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    scene = bpy.context.scene
    scene.render.resolution_x = 1920
    scene.render.resolution_y = round(1920 / aspect)
    scene.camera = ob
    return ob


def export(path, decomposed=False):
    """Blender's own COLLADA export, triangulated, with Blender's profile extras."""
    bpy.context.view_layer.update()
    result = bpy.ops.wm.collada_export(
        filepath=str(path),
        triangulate=True,
        use_blender_profile=True,
        include_animations=False,
        export_object_transformation_type_selection="decomposed" if decomposed else "matrix",
    )
    assert result == {"FINISHED"}, result


def facts(pieces):
    """What a test can check about the pieces: count, total volume and world bounding box
    (from the mesh in world space, so it does not depend on where the origins are)."""
    bpy.context.view_layer.update()
    volume = 0.0
    lo = Vector((math.inf,) * 3)
    hi = Vector((-math.inf,) * 3)
    triangles = 0
    for ob in pieces:
        bm = bmesh.new()
        bm.from_mesh(ob.data)
        bm.transform(ob.matrix_world)
        volume += bm.calc_volume(signed=True)
        bmesh.ops.triangulate(bm, faces=bm.faces)
        triangles += len(bm.faces)
        for v in bm.verts:
            lo = Vector(map(min, lo, v.co))
            hi = Vector(map(max, hi, v.co))
        bm.free()
    return {
        "pieces": len(pieces),
        "piece_triangles": triangles,
        "total_volume": round(volume, 9),
        "bbox_min": [round(c, 6) for c in lo],
        "bbox_max": [round(c, 6) for c in hi],
    }


# The scene that Blender 4.5 (COLLADA) and Blender 5.2 (glTF) both write, so that icefall can be
# checked to render the two files alike (tools/make_same_scene_dae.py, make_same_scene_gltf.py).
SAME_AREA_POWER_W = 60.0
SAME_AREA_SIZE = 0.5
SAME_BOX = (1.0, 1.0, 2.0)  # half x, half y, height
SAME_GLASS = {"name": "glass", "color": (1.0, 1.0, 1.0), "ior": 1.5, "roughness": 0.2}
SAME_CLEAR = {"name": "clear", "color": (0.85, 0.95, 1.0), "ior": 1.45, "roughness": 0.0}


def same_scene(area_light=True):
    """A small Cornell box (1 m half-width, 2 m high) with a rough glass ball (IOR 1.5, roughness
    0.2), a smooth tinted glass block (IOR 1.45) turned about Z, a coloured point light and a
    camera, all placed off-centre so that a mirrored or Y-up-swapped reading shows. The box's
    ceiling light is Blender's square area light (`area_light`), or, for Blender 5's glTF
    exporter that drops area lights, an emissive panel of the same radiance in the same place:
    Emission Strength L = P / (π A) (Cycles' area light of power P and area A)."""
    reset()
    hx, hy, h = SAME_BOX
    cornell_box(hx, hy, h, light_power_w=SAME_AREA_POWER_W, light_size=SAME_AREA_SIZE)
    if not area_light:
        area = bpy.data.objects["Area"]
        bpy.data.objects.remove(area, do_unlink=True)
        strength = SAME_AREA_POWER_W / (math.pi * SAME_AREA_SIZE**2)
        m = bpy.data.materials.new("panel")
        m.use_nodes = True
        bsdf = m.node_tree.nodes["Principled BSDF"]
        bsdf.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        bsdf.inputs["Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        bsdf.inputs["Emission Strength"].default_value = strength
        s, z = SAME_AREA_SIZE / 2, h - 0.02
        # Counter-clockwise seen from below: the panel faces down, as the area light does.
        plane("panel", [(-s, -s, z), (-s, s, z), (s, s, z), (s, -s, z)], m)
    g, c = SAME_GLASS, SAME_CLEAR
    glass = material(g["name"], g["color"], transmission=1.0, ior=g["ior"], roughness=g["roughness"])
    clear = material(c["name"], c["color"], transmission=1.0, ior=c["ior"], roughness=c["roughness"])
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=24, v_segments=12, radius=0.35)
    me = bpy.data.meshes.new("ball")
    bm.to_mesh(me)
    bm.free()
    me.materials.append(glass)
    ball = bpy.data.objects.new("ball", me)
    bpy.context.scene.collection.objects.link(ball)
    ball.location = (0.35, 0.1, 0.35)
    bm = _box((0.4, 0.3, 0.7))
    me = bpy.data.meshes.new("block")
    bm.to_mesh(me)
    bm.free()
    me.materials.append(clear)
    block = bpy.data.objects.new("block", me)
    bpy.context.scene.collection.objects.link(block)
    block.location = (-0.45, 0.35, 0.35)
    block.rotation_euler = (0.0, 0.0, 0.5)
    data = bpy.data.lights.new("Point", "POINT")
    data.energy = 25.0
    data.color = (1.0, 0.7, 0.4)
    data.shadow_soft_size = 0.0
    point = bpy.data.objects.new("Point", data)
    bpy.context.scene.collection.objects.link(point)
    point.location = (0.6, -0.5, 1.4)
    camera((0.1, -2.5, 0.8), (-0.05, 0.3, 0.4), xfov_deg=40.0, aspect=1.0)
    bpy.context.view_layer.update()
