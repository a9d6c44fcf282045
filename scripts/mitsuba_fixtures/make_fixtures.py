"""Pins Mitsuba 3's conventions as small JSON fixtures for tests/mitsuba_conventions.rs
(which cannot run Mitsuba: CI has none). Run after changing a fixture scene:

    python scripts/mitsuba_fixtures/make_fixtures.py   # Mitsuba 3.9.1, scalar_rgb

Writes in tests/fixtures/mitsuba/: corner.png (4 x 4 distinct sRGB colours),
meshes/cube_mitsuba.ply (Mitsuba's cube as its `write_ply` writes it), camera.json
(Mitsuba's camera rays for corner and centre pixels, for every fov axis and both film
orientations, with a look-at camera), instance.json and surfaces.json (hit point,
geometric normal, shading normal, uv and diffuse reflectance of rays shot at each shape,
and each BSDF's value seen from behind), asymmetric.json (the centroids of the red and
the blue panel in Mitsuba's render of asymmetric.xml, pixels from the top-left corner).
"""

import json
import os

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")
HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "fixtures", "mitsuba")


def corner_png():
    img = np.zeros((4, 4, 3), np.float32)
    for y in range(4):
        for x in range(4):
            img[y, x] = [(x + 1) / 4.0, (y + 1) / 4.0, ((x * 4 + y) % 5) / 4.0]
    b = mi.Bitmap(img).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True)
    b.write(os.path.join(HERE, "corner.png"))


def vec(v):
    return [float(v[0]), float(v[1]), float(v[2])]


def camera():
    out = []
    for axis in ["x", "y", "diagonal", "smaller", "larger"]:
        for w, h in [(64, 40), (40, 64)]:
            scene = mi.load_file(os.path.join(HERE, "camera.xml"), axis=axis, w=str(w), h=str(h))
            sensor = scene.sensors()[0]
            rays = []
            for x, y in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1), (w // 2, h // 2), (5, 30 if h > 30 else 3)]:
                ray, _ = sensor.sample_ray(0.0, 0.5, [(x + 0.5) / w, (y + 0.5) / h], [0.5, 0.5])
                rays.append({"x": x, "y": y, "o": vec(ray.o), "d": vec(ray.d)})
            out.append({"axis": axis, "w": w, "h": h, "rays": rays})
    return out


def shoot(scene, origin, d, keep):
    ray = mi.Ray3f(origin, d)
    si = scene.ray_intersect(ray)
    if not si.is_valid():
        return {"o": vec(origin), "d": vec(d), "hit": False}
    r = {"o": vec(origin), "d": vec(d), "hit": True, "t": float(si.t), "p": vec(si.p), "n": vec(si.n), "sh_n": vec(si.sh_frame.n), "uv": [float(si.uv[0]), float(si.uv[1])]}
    bsdf = si.bsdf()
    r["reflectance"] = vec(bsdf.eval_diffuse_reflectance(si))
    if not keep(r):
        return None
    return r


def grid_rays(scene, centre, half, n, keep=lambda r: True, z=10.0):
    rays = []
    for i in range(n):
        for j in range(n):
            o = [centre[0] - half + 2 * half * (i + 0.37) / n, centre[1] - half + 2 * half * (j + 0.61) / n, z]
            r = shoot(scene, o, [0.0, 0.0, -1.0] if z > 0 else [0.0, 0.0, 1.0], keep)
            if r is not None:
                rays.append(r)
    return rays


def away_from_texel_edges(r):
    if not r["hit"]:
        return True
    u, v = r["uv"]
    f = lambda c: abs(c * 4 - round(c * 4)) > 0.08
    return f(u % 1.0) and f(v % 1.0)


def instance():
    scene = mi.load_file(os.path.join(HERE, "instance.xml"))
    return {"rays": grid_rays(scene, [-1.0, 2.2], 2.5, 14)}


def surfaces():
    scene = mi.load_file(os.path.join(HERE, "surfaces.xml"))
    out = {}
    centres = {"obj_smooth": [-3, 0], "obj_flat": [-3, 3], "ply": [0, 3], "sphere": [3, 0], "rect_flipped": [3, 3], "cylinder": [0.5, -2.5], "disk": [-3, -3]}
    for name, c in centres.items():
        keep = away_from_texel_edges if name in ("obj_smooth", "ply", "sphere", "cylinder") else (lambda r: True)
        out[name] = grid_rays(scene, c, 1.2 if name != "sphere" else 0.95, 7, keep)
    # BSDF values seen from behind: a ray from -z meets the flat OBJ (one-sided diffuse)
    # and the disk (twosided diffuse) on their back sides.
    behind = {}
    for name, c in [("obj_smooth", [-3.2, 0.1]), ("disk", [-3.1, -3.1])]:
        si = scene.ray_intersect(mi.Ray3f([c[0], c[1], -10.0], [0.0, 0.0, 1.0]))
        ctx = mi.BSDFContext()
        wo = si.to_local(mi.Vector3f(0.0, 0.3, -1.0) / np.sqrt(1.09))
        behind[name] = vec(si.bsdf().eval(ctx, si, wo))
    out["eval_behind"] = behind
    return out


def asymmetric():
    """Where Mitsuba draws the red and the blue panel: their pixels' centroids."""
    scene = mi.load_file(os.path.join(HERE, "asymmetric.xml"))
    img = np.array(mi.render(scene, spp=16, integrator=mi.load_dict({"type": "path"})))[..., :3]
    out = {}
    for name, ch in [("red", 0), ("blue", 2)]:
        w = img[..., ch]
        ys, xs = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
        out[name] = [float((w * (xs + 0.5)).sum() / w.sum()), float((w * (ys + 0.5)).sum() / w.sum())]
    return out


def main():
    corner_png()
    # A PLY as Mitsuba writes one (binary, `s`/`t` texture coordinates).
    mi.load_dict({"type": "cube"}).write_ply(os.path.join(HERE, "meshes", "cube_mitsuba.ply"))
    for name, data in [("camera", camera()), ("instance", instance()), ("surfaces", surfaces()), ("asymmetric", asymmetric())]:
        with open(os.path.join(HERE, name + ".json"), "w") as f:
            json.dump({"mitsuba": mi.__version__, "variant": "scalar_rgb", "data": data}, f, separators=(",", ":"))
            f.write("\n")


if __name__ == "__main__":
    main()
