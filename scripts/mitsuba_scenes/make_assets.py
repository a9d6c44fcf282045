"""Writes the procedural assets of the shipped Mitsuba scenes (nothing third-party):

    python scripts/mitsuba_scenes/make_assets.py      # needs numpy and mitsuba (for EXR/PNG/JPEG)

* scenes/sky_textures/sky.exr: a 128 x 64 lat-long sky (Mitsuba's envmap convention:
  row 0 is straight up): a blue-to-white gradient above the horizon, a warm ground below,
  and a sun blob 25 degrees above the horizon; linear RGB, float32.
* scenes/sky_textures/tiles.png (sRGB 8-bit) and scenes/sky_textures/stripes.jpg: small
  albedo textures with a marked corner so that a flipped v shows.
* scenes/ply_metal/knot.ply: a (2, 3) torus knot tube, binary little-endian PLY with
  per-vertex normals and (u, v), outward triangles.
* scenes/cbox/meshes/*.obj: the Cornell box's walls and light, one OBJ each (a wall
  per file, so Mitsuba's vertex normals do not round its corners).
"""

import math
import os
import struct

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def mi_bitmap():
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    return mi


def sky(path):
    w, h = 128, 64
    img = np.zeros((h, w, 3), np.float32)
    sun_dir = np.array([math.cos(math.radians(25)) * math.sin(math.radians(60)), math.sin(math.radians(25)), -math.cos(math.radians(25)) * math.cos(math.radians(60))])
    for j in range(h):
        theta = (j + 0.5) / h * math.pi  # from +y
        for i in range(w):
            phi = ((i + 0.5) / w) * 2 * math.pi
            # Mitsuba: u = atan2(x, -z) / 2pi, v = acos(y) / pi.
            d = np.array([math.sin(theta) * math.sin(phi), math.cos(theta), -math.sin(theta) * math.cos(phi)])
            if d[1] > 0:
                t = d[1]
                c = (1 - t) * np.array([0.9, 0.95, 1.0]) + t * np.array([0.25, 0.45, 0.9])
            else:
                c = np.array([0.35, 0.28, 0.2])
            if np.dot(d, sun_dir) > math.cos(math.radians(6)):
                c = c + np.array([40.0, 36.0, 28.0])
            img[j, i] = c
    mi = mi_bitmap()
    mi.Bitmap(img).write(path)


def texture(path, stripes):
    n = 64
    img = np.zeros((n, n, 3), np.float32)
    for y in range(n):
        for x in range(n):
            if stripes:
                c = [0.8, 0.2, 0.1] if (x // 8) % 2 == 0 else [0.9, 0.85, 0.6]
            else:
                c = [0.2, 0.3, 0.7] if ((x // 16) + (y // 16)) % 2 == 0 else [0.85, 0.85, 0.8]
            if x < 12 and y < 12:  # the top-left corner of the file, v = 0 in Mitsuba
                c = [0.1, 0.7, 0.1]
            img[y, x] = c
    mi = mi_bitmap()
    b = mi.Bitmap(img).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True)
    b.write(path)


def knot(path, p=2, q=3, segs=144, sides=16, r_tube=0.13):
    def curve(t):
        r = 0.5 * (2 + math.cos(q * t)) / 3
        return np.array([r * math.cos(p * t), 0.5 * math.sin(q * t) / 3 + 0.0, r * math.sin(p * t)]) * 1.6

    verts, norms, uvs = [], [], []
    for i in range(segs):
        t = 2 * math.pi * i / segs
        c0, c1 = curve(t), curve(t + 1e-3)
        tan = (c1 - c0) / np.linalg.norm(c1 - c0)
        ref = np.array([0.0, 1.0, 0.0])
        nrm = np.cross(tan, ref)
        nrm /= np.linalg.norm(nrm)
        bin_ = np.cross(tan, nrm)
        for k in range(sides):
            a = 2 * math.pi * k / sides
            n = math.cos(a) * nrm + math.sin(a) * bin_
            verts.append(c0 + r_tube * n)
            norms.append(n)
            uvs.append((i / segs, k / sides))
    faces = []
    for i in range(segs):
        for k in range(sides):
            a = i * sides + k
            b = ((i + 1) % segs) * sides + k
            c = ((i + 1) % segs) * sides + (k + 1) % sides
            d = i * sides + (k + 1) % sides
            faces += [(a, d, c), (a, c, b)]  # Mitsuba's PLY reader takes triangles only
    # Orient faces outward: the first face's normal against its vertex normals.
    v = np.array(verts)
    f0 = faces[0]
    gn = np.cross(v[f0[1]] - v[f0[0]], v[f0[2]] - v[f0[0]])
    if np.dot(gn, norms[f0[0]]) < 0:
        faces = [tuple(reversed(f)) for f in faces]
    with open(path, "wb") as out:
        out.write(b"ply\nformat binary_little_endian 1.0\ncomment a (2, 3) torus knot tube, written by scripts/mitsuba_scenes/make_assets.py\n")
        out.write(f"element vertex {len(verts)}\n".encode())
        for name in ["x", "y", "z", "nx", "ny", "nz", "u", "v"]:
            out.write(f"property float {name}\n".encode())
        out.write(f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n".encode())
        for p_, n_, uv in zip(verts, norms, uvs):
            out.write(struct.pack("<8f", *p_, *n_, *uv))
        for f in faces:
            out.write(struct.pack("<B3i", 3, *f))


def quad_obj(path, corner, u, v, comment):
    c, u, v = np.array(corner, float), np.array(u, float), np.array(v, float)
    pts = [c, c + u, c + u + v, c + v]
    with open(path, "w") as out:
        out.write(f"# {comment} (front side u x v), written by scripts/mitsuba_scenes/make_assets.py\n")
        for p_ in pts:
            out.write("v {:g} {:g} {:g}\n".format(*p_))
        for t in [(0, 0), (1, 0), (1, 1), (0, 1)]:
            out.write("vt {:g} {:g}\n".format(*t))
        out.write("f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")


def main():
    d = os.path.join(ROOT, "scenes", "sky_textures")
    os.makedirs(d, exist_ok=True)
    sky(os.path.join(d, "sky.exr"))
    texture(os.path.join(d, "tiles.png"), stripes=False)
    texture(os.path.join(d, "stripes.jpg"), stripes=True)
    d = os.path.join(ROOT, "scenes", "ply_metal")
    os.makedirs(d, exist_ok=True)
    knot(os.path.join(d, "knot.ply"))
    d = os.path.join(ROOT, "scenes", "cbox", "meshes")
    os.makedirs(d, exist_ok=True)
    # The box is [-1, 1]^3, open towards +z; every wall faces into the box.
    quad_obj(os.path.join(d, "floor.obj"), (-1, -1, -1), (0, 0, 2), (2, 0, 0), "floor y = -1, facing +y")
    quad_obj(os.path.join(d, "ceiling.obj"), (-1, 1, -1), (2, 0, 0), (0, 0, 2), "ceiling y = 1, facing -y")
    quad_obj(os.path.join(d, "back.obj"), (-1, -1, -1), (2, 0, 0), (0, 2, 0), "back wall z = -1, facing +z")
    quad_obj(os.path.join(d, "left.obj"), (-1, -1, -1), (0, 2, 0), (0, 0, 2), "left wall x = -1, facing +x")
    quad_obj(os.path.join(d, "right.obj"), (1, -1, -1), (0, 0, 2), (0, 2, 0), "right wall x = 1, facing -x")
    quad_obj(os.path.join(d, "light.obj"), (-0.25, 0.99, -0.25), (0.5, 0, 0), (0, 0, 0.5), "ceiling light y = 0.99, facing -y")


if __name__ == "__main__":
    main()
