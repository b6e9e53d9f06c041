"""Compare icefall's renderer with Mitsuba 3 on a Blender COLLADA scene (development check, not a test).

    export DRJIT_LIBLLVM_PATH=$(dpkg -L libllvm19 | grep 'libLLVM.so' | head -1)
    python3 tools/mitsuba_compare.py benches/scenes/bench_cornell_ice.dae \
        --materials benches/scenes/bench_cornell_ice_glass.toml --spp 256 --ref-spp 1024 [--time-spp 64]

Builds the same scene for Mitsuba (`path` integrator, same max depth; meshes in world space with face
normals, opaque BSDFs two-sided, Blender area lights as one-sided rectangles/disks of radiance
P/(pi A), camera with the x field of view), renders a reference in two halves with different seeds,
runs `icefall render` to an EXR and compares 16x16-pixel block averages where the two reference
halves agree (the reference has converged there). With --time-spp it also times both renderers at
that sample count (Mitsuba after a warm-up render that pays its JIT) and prints Msamples/s.
"""
import argparse, atexit, math, os, shutil, subprocess, sys, tempfile, time, tomllib, xml.etree.ElementTree as ET
import numpy as np

NS = {"c": "http://www.collada.org/2005/11/COLLADASchema"}


def floats(text):
    return np.array([float(x) for x in text.split()], dtype=np.float64)


def node_matrix(node):
    m = np.eye(4)
    for child in node:
        tag = child.tag.split("}")[1]
        if tag == "matrix":
            m = m @ floats(child.text).reshape(4, 4)
        elif tag == "translate":
            t = np.eye(4); t[:3, 3] = floats(child.text); m = m @ t
        elif tag == "scale":
            s = np.eye(4); s[0, 0], s[1, 1], s[2, 2] = floats(child.text); m = m @ s
        elif tag == "rotate":
            x, y, z, ang = floats(child.text); a = math.radians(ang)
            u = np.array([x, y, z]) / np.linalg.norm([x, y, z])
            k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
            r = np.eye(4); r[:3, :3] = np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * k @ k; m = m @ r
    return m


def read_dae(path):
    """meshes (name, world vertices, triangles, material name, parent material), lights, camera"""
    root = ET.parse(path).getroot()
    geoms = {}
    for g in root.iterfind(".//c:library_geometries/c:geometry", NS):
        mesh = g.find("c:mesh", NS)
        if mesh is None:
            continue
        srcs = {s.get("id"): floats(s.find("c:float_array", NS).text) for s in mesh.iterfind("c:source", NS)}
        pos = srcs[mesh.find("c:vertices/c:input[@semantic='POSITION']", NS).get("source")[1:]].reshape(-1, 3)
        blocks = []
        for prim in mesh:
            tag = prim.tag.split("}")[1]
            if tag not in ("triangles", "polylist"):
                continue
            inputs = prim.findall("c:input", NS)
            stride = max(int(i.get("offset", 0)) for i in inputs) + 1
            voff = int([i for i in inputs if i.get("semantic") == "VERTEX"][0].get("offset", 0))
            p = np.array(prim.find("c:p", NS).text.split(), dtype=np.int64).reshape(-1, stride)[:, voff]
            counts = [3] * (len(p) // 3) if tag == "triangles" else [int(x) for x in prim.find("c:vcount", NS).text.split()]
            tris, k = [], 0
            for n in counts:
                tris += [(p[k], p[k + j], p[k + j + 1]) for j in range(1, n - 1)]; k += n
            blocks.append((prim.get("material"), np.array(tris, dtype=np.int64)))
        geoms[g.get("id")] = (pos, blocks)
    effects = {}
    for e in root.iterfind(".//c:library_effects/c:effect", NS):
        col = e.find(".//c:diffuse/c:color", NS)
        effects[e.get("id")] = floats(col.text)[:3] if col is not None else np.array([0.8] * 3)
    mats = {m.get("id"): (m.get("name"), effects[m.find("c:instance_effect", NS).get("url")[1:]])
            for m in root.iterfind(".//c:library_materials/c:material", NS)}
    light_defs = {}
    for l in root.iterfind(".//c:library_lights/c:light", NS):
        t = l.find("c:extra/c:technique[@profile='blender']", NS)
        get = lambda k: float(t.find(f"c:{k}", NS).text)
        light_defs[l.get("id")] = dict(type=int(get("type")), energy=get("energy"), sx=get("area_size"),
                                       sy=get("area_sizey"), shape=int(get("area_shape")),
                                       rgb=np.array([get("red"), get("green"), get("blue")]))
    cams = {c.get("id"): float(c.find(".//c:perspective/c:xfov", NS).text)
            for c in root.iterfind(".//c:library_cameras/c:camera", NS)}
    out = {"meshes": [], "lights": [], "camera": None}

    def walk(node, parent_m, parent_mat):
        m = parent_m @ node_matrix(node)
        mine = parent_mat
        for ig in node.iterfind("c:instance_geometry", NS):
            pos, blocks = geoms[ig.get("url")[1:]]
            bind = {im.get("symbol"): im.get("target")[1:] for im in ig.iterfind(".//c:instance_material", NS)}
            wpos = (m[:3, :3] @ pos.T).T + m[:3, 3]
            for symbol, tris in blocks:
                name, rgb = mats.get(bind.get(symbol), (None, np.array([0.8] * 3)))
                out["meshes"].append((node.get("name"), wpos, tris, name, rgb, parent_mat))
                mine = name
        for il in node.iterfind("c:instance_light", NS):
            out["lights"].append((m, light_defs[il.get("url")[1:]]))
        for ic in node.iterfind("c:instance_camera", NS):
            out["camera"] = (m, cams[ic.get("url")[1:]])
        for ch in node.iterfind("c:node", NS):
            walk(ch, m, mine)

    for vs in root.iterfind(".//c:library_visual_scenes/c:visual_scene", NS):
        for n in vs.iterfind("c:node", NS):
            walk(n, np.eye(4), None)
    return out


def rgb(v):
    return {"type": "rgb", "value": [float(x) for x in v]}


def bsdf_for(name, colour, parent, overrides):
    """a Mitsuba BSDF for a material, following icefall's override kinds"""
    spec = overrides.get(name, {"kind": "lambert"})
    kind = spec["kind"]
    col = spec.get("color", colour)
    outside = overrides.get(parent, {}).get("ior", 1.0) if overrides.get(parent, {}).get("kind") in ("glass", "rough-glass") else 1.0
    if kind == "lambert":
        return {"type": "twosided", "material": {"type": "diffuse", "reflectance": rgb(col)}}
    if kind == "mirror":
        return {"type": "twosided", "material": {"type": "conductor", "material": "none", "specular_reflectance": rgb(col)}}
    if kind == "glass":
        return {"type": "dielectric", "int_ior": float(spec.get("ior", 1.5)), "ext_ior": float(outside)}
    if kind == "rough-glass":
        return {"type": "roughdielectric", "distribution": spec.get("distribution", "beckmann"), "alpha": float(spec["alpha"]),
                "int_ior": float(spec.get("ior", 1.5)), "ext_ior": float(outside)}
    if kind == "conductor":
        return {"type": "twosided", "material": {"type": "roughconductor", "distribution": spec.get("distribution", "beckmann"),
                "alpha": float(spec["alpha"]), "eta": rgb(spec["eta"]), "k": rgb(spec["k"])}}
    if kind == "emitter":
        return {"type": "diffuse", "reflectance": rgb([0, 0, 0])}
    raise SystemExit(f"unknown material kind {kind}")


def write_ply(wpos, tris):
    fd, path = tempfile.mkstemp(suffix=".ply")
    with os.fdopen(fd, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                 "property float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n"
                 % (len(wpos), len(tris))).encode())
        f.write(wpos.astype("<f4").tobytes())
        face = np.zeros(len(tris), dtype=[("n", "u1"), ("i", "<i4", 3)])
        face["n"], face["i"] = 3, tris
        f.write(face.tobytes())
    return path


def mitsuba_scene(scene, w, h, max_depth, overrides):
    import mitsuba as mi
    d = {"type": "scene", "integrator": {"type": "path", "max_depth": max_depth, "rr_depth": 5}}
    cm, xfov = scene["camera"]
    d["sensor"] = {"type": "perspective", "fov": xfov, "fov_axis": "x",
                   "to_world": mi.ScalarTransform4f(cm @ np.diag([-1.0, 1.0, -1.0, 1.0])),
                   "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent"}}
    for i, (name, wpos, tris, mname, colour, parent) in enumerate(scene["meshes"]):
        shape = {"type": "ply", "filename": write_ply(wpos, tris), "face_normals": True,
                 "bsdf": bsdf_for(mname, colour, parent, overrides)}
        spec = overrides.get(mname, {})
        if spec.get("kind") == "emitter":
            shape["emitter"] = {"type": "area", "radiance": rgb(spec["color"])}
        d[f"mesh_{i}"] = shape
    for j, (lm, l) in enumerate(scene["lights"]):
        if l["type"] != 4:
            print(f"warning: light type {l['type']} not converted", file=sys.stderr)
            continue
        sy = l["sy"] if l["shape"] in (1, 3) else l["sx"]
        area = l["sx"] * sy * (math.pi / 4 if l["shape"] in (2, 3) else 1.0)
        d[f"light_{j}"] = {"type": "disk" if l["shape"] in (2, 3) else "rectangle",
                           "to_world": mi.ScalarTransform4f(lm @ np.diag([l["sx"] / 2, sy / 2, -1.0, 1.0])),
                           "emitter": {"type": "area", "radiance": rgb(l["energy"] / (math.pi * area) * l["rgb"])},
                           "bsdf": {"type": "diffuse", "reflectance": rgb([0, 0, 0])}}
    return d


def load_scene(d):
    """mi.load_dict(d); the temporary PLY files the dict names are removed once Mitsuba has read them."""
    import mitsuba as mi
    try:
        return mi.load_dict(d)
    finally:
        for v in d.values():
            if isinstance(v, dict) and v.get("type") == "ply":
                os.remove(v["filename"])


def block_means(img, b=16):
    h, w = img.shape[0] // b * b, img.shape[1] // b * b
    return img[:h, :w].reshape(h // b, b, w // b, b, 3).mean(axis=(1, 3))


def run_icefall(exe, args, out, spp):
    cmd = [exe, "render", args.scene, "-o", out, "--spp", str(spp), "--size", args.size,
           "--max-depth", str(args.max_depth), "--seed", "1"]
    if args.materials:
        cmd += ["--materials", args.materials]
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return res.stdout.strip().splitlines()[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene"); ap.add_argument("--materials")
    ap.add_argument("--spp", type=int, default=256); ap.add_argument("--ref-spp", type=int, default=1024)
    ap.add_argument("--size", default="320x180"); ap.add_argument("--max-depth", type=int, default=16)
    ap.add_argument("--variant", default="llvm_ad_rgb"); ap.add_argument("--icefall", default="target/release/icefall")
    ap.add_argument("--time-spp", type=int, default=0); ap.add_argument("--keep", help="folder for the EXRs")
    a = ap.parse_args()
    import mitsuba as mi
    mi.set_variant(a.variant)
    w, h = map(int, a.size.split("x"))
    overrides = tomllib.load(open(a.materials, "rb")) if a.materials else {}
    scene = load_scene(mitsuba_scene(read_dae(a.scene), w, h, a.max_depth, overrides))
    half = max(a.ref_spp // 2, 1)
    ref_a = np.array(mi.render(scene, spp=half, seed=11))
    ref_b = np.array(mi.render(scene, spp=half, seed=12))
    ref = 0.5 * (ref_a + ref_b)
    tmp = a.keep or tempfile.mkdtemp()
    if not a.keep:
        atexit.register(shutil.rmtree, tmp, ignore_errors=True)
    ours_path = os.path.join(tmp, "icefall.exr")
    line = run_icefall(a.icefall, a, ours_path, a.spp)
    ours = np.array(mi.Bitmap(ours_path))[..., :3].astype(np.float64)
    if a.keep:
        mi.util.write_bitmap(os.path.join(tmp, "mitsuba.exr"), mi.TensorXf(ref.astype(np.float32)))
    print(f"icefall: {line}")
    print(f"image means: icefall {ours.mean(axis=(0, 1)).round(4)}  mitsuba {ref.mean(axis=(0, 1)).round(4)}")
    ba, bb, br, bo = (block_means(x).mean(axis=2) for x in (ref_a, ref_b, ref, ours))
    converged = (np.abs(ba - bb) <= 0.01 * br) & (br > 1e-3)
    rel = np.abs(bo - br) / np.maximum(br, 1e-6)
    print(f"16x16 blocks: {converged.sum()} of {converged.size} converged in the reference (halves within 1%)")
    if converged.any():
        r = rel[converged]
        print(f"relative block error where converged: median {np.median(r):.4f}, 90% {np.quantile(r, 0.9):.4f}, "
              f"max {r.max():.4f}; within 3%: {(r <= 0.03).mean():.1%}; mean signed {np.mean((bo - br)[converged] / br[converged]):+.4f}")
    print(f"all blocks: median relative error {np.median(rel):.4f}")
    if a.time_spp:
        mi.render(scene, spp=a.time_spp, seed=0)  # warm-up (JIT)
        t = time.perf_counter(); np.array(mi.render(scene, spp=a.time_spp, seed=1)); t = time.perf_counter() - t
        print(f"mitsuba {a.variant}: {w}x{h}, {a.time_spp} spp in {t:.2f} s ({w * h * a.time_spp / t / 1e6:.2f} Msamples/s)")
        print(f"icefall: {run_icefall(a.icefall, a, os.path.join(tmp, 'timed.exr'), a.time_spp)}")


if __name__ == "__main__":
    main()
