"""An independent reading of a Blender-written COLLADA file, for the fixtures' facts: node
transforms composed as the COLLADA 1.4.1 spec says (<matrix> row-major; <translate>, <rotate>,
<scale> post-multiplied in document order; world = parent · local), <triangles> positions, and
from those per-node triangle counts, closed-ness, signed volume and the world bounding box.
Plain Python (no bpy, no numpy): it covers the Blender dialect only, no units or up axis."""
import math
import xml.etree.ElementTree as ET

NS = "{http://www.collada.org/2005/11/COLLADASchema}"


def _mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def _identity():
    return [[float(i == j) for j in range(4)] for i in range(4)]


def _local(node):
    m = _identity()
    for child in node:
        tag = child.tag[len(NS):]
        v = [float(t) for t in (child.text or "").split()]
        if tag == "matrix":
            t = [v[4 * i:4 * i + 4] for i in range(4)]
        elif tag == "translate":
            t = _identity()
            for i in range(3):
                t[i][3] = v[i]
        elif tag == "scale":
            t = _identity()
            for i in range(3):
                t[i][i] = v[i]
        elif tag == "rotate":
            x, y, z = v[:3]
            n = math.sqrt(x * x + y * y + z * z)
            x, y, z = x / n, y / n, z / n
            a = math.radians(v[3])
            c, s, C = math.cos(a), math.sin(a), 1 - math.cos(a)
            t = [[c + x * x * C, x * y * C - z * s, x * z * C + y * s, 0],
                 [y * x * C + z * s, c + y * y * C, y * z * C - x * s, 0],
                 [z * x * C - y * s, z * y * C + x * s, c + z * z * C, 0],
                 [0, 0, 0, 1]]
        else:
            continue
        m = _mat_mul(m, t)
    return m


def _apply(m, p):
    return [sum(m[i][k] * p[k] for k in range(3)) + m[i][3] for i in range(3)]


def _mesh(geometry):
    mesh = geometry.find(NS + "mesh")
    arrays = {s.get("id"): [float(t) for t in s.find(NS + "float_array").text.split()]
              for s in mesh.findall(NS + "source")}
    verts = mesh.find(NS + "vertices")
    pos_src = verts.find(NS + "input").get("source")[1:]
    flat = arrays[pos_src]
    positions = [flat[i:i + 3] for i in range(0, len(flat), 3)]
    triangles = []
    for block in mesh.findall(NS + "triangles"):
        inputs = block.findall(NS + "input")
        stride = max(int(i.get("offset")) for i in inputs) + 1
        vo = [int(i.get("offset")) for i in inputs if i.get("semantic") == "VERTEX"][0]
        p = [int(t) for t in (block.find(NS + "p").text or "").split()]
        idx = p[vo::stride]
        triangles += [idx[i:i + 3] for i in range(0, len(idx), 3)]
    return positions, triangles


def node_facts(path):
    """[(node name, triangles, closed, volume, bbox_min, bbox_max)] in document order."""
    root = ET.parse(path).getroot()
    geometries = {g.get("id"): g for g in root.iter(NS + "geometry")}
    out = []

    def walk(node, parent):
        world = _mat_mul(parent, _local(node))
        ig = node.find(NS + "instance_geometry")
        if ig is not None:
            positions, tris = _mesh(geometries[ig.get("url")[1:]])
            w = [_apply(world, p) for p in positions]
            used = sorted({i for t in tris for i in t})
            lo = [min(w[i][k] for i in used) for k in range(3)]
            hi = [max(w[i][k] for i in used) for k in range(3)]
            vol = 0.0
            for a, b, c in tris:
                pa, pb, pc = w[a], w[b], w[c]
                vol += (pa[0] * (pb[1] * pc[2] - pb[2] * pc[1])
                        - pa[1] * (pb[0] * pc[2] - pb[2] * pc[0])
                        + pa[2] * (pb[0] * pc[1] - pb[1] * pc[0])) / 6.0
            edges = {}
            for t in tris:
                for k in range(3):
                    e = (t[k], t[(k + 1) % 3])
                    edges[e] = edges.get(e, 0) + 1
            closed = all(n == 1 and edges.get((b, a)) == 1 for (a, b), n in edges.items())
            out.append((node.get("name"), len(tris), closed, vol, lo, hi))
        for child in node.findall(NS + "node"):
            walk(child, world)

    for vs in root.iter(NS + "visual_scene"):
        for node in vs.findall(NS + "node"):
            walk(node, _identity())
    return out


def summary(path):
    """Facts over the closed meshes (the pieces) of a file, as read by the spec."""
    nodes = node_facts(path)
    pieces = [n for n in nodes if n[2]]
    lo = [min(n[4][k] for n in pieces) for k in range(3)]
    hi = [max(n[5][k] for n in pieces) for k in range(3)]
    return {
        "pieces": len(pieces),
        "open_meshes": len(nodes) - len(pieces),
        "piece_triangles": sum(n[1] for n in pieces),
        "total_volume": round(sum(n[3] for n in pieces), 6),
        "bbox_min": [round(c, 6) for c in lo],
        "bbox_max": [round(c, 6) for c in hi],
    }
