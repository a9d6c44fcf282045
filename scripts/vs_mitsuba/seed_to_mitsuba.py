"""Convert a seed-dialect scene (.obj with extensions, docs/seed_format.md) into a
Mitsuba 3 scene dict with exactly photonlab's semantics, so both renderers draw the same
picture and their errors against one reference compare.

How each rule of the dialect maps onto stock Mitsuba plugins:

* One-sided faces (a ray meeting a face from behind passes through it). Mitsuba cannot
  nest `null` in `twosided` ("only materials without a transmission component"), so the
  rule is honoured where it matters: the camera. Faces the camera sees from behind, inside
  its view (the Cornell box's light wall at z = +1), are removed from camera rays by the
  sensor's `near_clip` (camera-space depth, so a wall facing the camera squarely is clipped
  exactly); `near_clip_for` computes it and refuses a scene where that would also clip
  geometry the camera sees from the front. Every other ray of the two seed scenes only
  meets faces from the front (the box's walls all face inward; the ring scene's light faces
  down from above everything, its floor up from below everything), so no other ray needs
  to pass a face. Camera rays beside the box meet nothing and see the backdrop.
* One-sided emitters: Mitsuba's `area` emitter already emits only on the front side.
* `diffuse` + `reflective` (BRDF = ρd/π + ρs·δ): a `blendbsdf` of `diffuse` and a perfect
  `conductor` (material "none" = 100 % mirror) with weight w and the components divided
  so that (1−w)·ρd' = ρd and w·ρs' = ρs, all ≤ 1 (w = max(ρs), clamped away from 0 and 1).
* Spheres are analytic (`sphere`), rings are an analytic `cylinder` pair (outer wall,
  inner wall with flipped normals) and two meshed annuli (4096 segments, outer edge
  circumscribed so no crack opens against the analytic wall).
* `texture_file`: the PPM is decoded from sRGB to linear here and handed over raw, rows
  flipped so that `t = 0` is the file's last row, nearest-neighbour, wrap.
* `background_color` is a backdrop, seen directly or through mirrors but never lighting a
  diffuse surface. A stock path tracer cannot express that with one environment emitter,
  so it is rendered as a second pass (`backdrop_scene`): every diffuse albedo and every
  emitter black, mirrors kept, a `constant` environment of the backdrop colour; the two
  passes add up to the photonlab image (the references were made the same way: see
  `refs/*_meta.json`, `bg_spp`).
* Camera: `perspective`, `fov` across the smaller side, `look_at`; box pixel filter.
"""

import math
import os
import numpy as np


def srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


class SeedScene:
    """The parsed seed file: materials, faces per material, spheres, rings, camera."""

    def __init__(self, path):
        self.path = path
        self.dir = os.path.dirname(os.path.abspath(path))
        self.materials = []
        self.verts, self.uvs = [], []
        self.tris = {}  # material index -> list of (i, j, k) 0-based vertex indices
        self.spheres, self.rings = [], []
        self.background = (1.0, 1.0, 1.0)
        self.camera = {}
        self._parse()

    def _parse(self):
        with open(self.path) as f:
            lines = f.read().splitlines()
        cur, mat, cam = None, 0, None
        for no, raw in enumerate(lines, 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            tok = line.replace("<", " ").replace(">", " ").replace(",", " ").replace("{", " { ").split()
            key, args = tok[0], tok[1:]
            try:
                if cam is not None:
                    if key == "}":
                        self.camera = cam
                        cam = None
                    elif key in ("camera_position", "point_of_interest", "up"):
                        cam[key] = tuple(float(a) for a in args[:3])
                    elif key == "angle":
                        cam["angle"] = float(args[0])
                    elif key == "size":
                        raise ValueError("OrthographicCamera is not converted")
                    else:
                        raise ValueError(f"unknown camera keyword {key}")
                elif key == "PerspectiveCamera":
                    cam = {}
                elif key == "material":
                    cur = {"diffuse": (0.0, 0.0, 0.0), "texture": None, "reflective": (0.0, 0.0, 0.0),
                           "emitted": (0.0, 0.0, 0.0), "roughness": 0.0}
                    self.materials.append(cur)
                elif key in ("diffuse", "reflective", "emitted"):
                    cur[key] = tuple(float(a) for a in args[:3])
                elif key == "texture_file":
                    cur["texture"] = os.path.join(self.dir, args[0])
                elif key == "roughness":
                    cur["roughness"] = float(args[0])
                elif key == "m":
                    mat = int(args[0])
                elif key == "v":
                    self.verts.append(tuple(float(a) for a in args[:3]))
                    self.uvs.append((0.0, 0.0))
                elif key == "vt":
                    self.uvs[-1] = (float(args[0]), float(args[1]))
                elif key in ("f", "f3"):
                    idx = [int(a) - 1 for a in args]
                    t = self.tris.setdefault(mat, [])
                    t.append((idx[0], idx[1], idx[2]))
                    if len(idx) == 4:
                        t.append((idx[0], idx[2], idx[3]))
                elif key == "s":
                    x, y, z, r = (float(a) for a in args[:4])
                    self.spheres.append((mat, (x, y, z), r))
                elif key == "r":
                    x, y, z, h, rin, rout = (float(a) for a in args[:6])
                    self.rings.append((mat, (x, y, z), h, rin, rout))
                elif key == "background_color":
                    self.background = tuple(float(v) for v in srgb_to_linear([float(a) for a in args[:3]]))
                else:
                    raise ValueError(f"unknown keyword {key}")
            except (ValueError, IndexError) as e:
                raise ValueError(f"{self.path}:{no}: {e}") from e
        if "camera_position" not in self.camera:
            raise ValueError(f"{self.path}: no PerspectiveCamera block")


def read_ppm_linear(path):
    """Binary PPM (P6, maxval 255) -> linear float32 HxWx3, row 0 = the file's last row."""
    with open(path, "rb") as f:
        data = f.read()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    if fields[0] != b"P6" or int(fields[3]) != 255:
        raise ValueError(f"{path}: only binary P6 PPM with maxval 255 is supported")
    w, h = int(fields[1]), int(fields[2])
    px = np.frombuffer(data, dtype=np.uint8, count=w * h * 3, offset=pos + 1).reshape(h, w, 3)
    lin = srgb_to_linear(px / 255.0).astype(np.float32)
    return np.ascontiguousarray(lin[::-1])


def write_ply(path, positions, faces, uvs=None):
    """Binary little-endian PLY, flat (face) normals are asked for at load time."""
    positions = np.asarray(positions, dtype=np.float32)
    faces = np.asarray(faces, dtype=np.int32)
    with open(path, "wb") as f:
        hdr = ["ply", "format binary_little_endian 1.0", f"element vertex {len(positions)}",
               "property float x", "property float y", "property float z"]
        if uvs is not None:
            hdr += ["property float u", "property float v"]
        hdr += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
        f.write(("\n".join(hdr) + "\n").encode())
        vdata = positions if uvs is None else np.hstack([positions, np.asarray(uvs, dtype=np.float32)])
        f.write(vdata.astype("<f4").tobytes())
        rec = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<i4", 3)])
        rec["n"], rec["i"] = 3, faces
        f.write(rec.tobytes())


def annulus(center, y, rin, rout, up, segments=4096):
    """Triangles of a flat annulus at height y, normal +y (up) or -y."""
    cx, cz = center
    a = np.arange(segments) * (2 * math.pi / segments)
    rout_c = rout / math.cos(math.pi / segments)  # circumscribe the outer circle: no crack
    inner = np.stack([cx + rin * np.cos(a), np.full(segments, y), cz + rin * np.sin(a)], 1)
    outer = np.stack([cx + rout_c * np.cos(a), np.full(segments, y), cz + rout_c * np.sin(a)], 1)
    pos = np.vstack([inner, outer])
    i = np.arange(segments)
    j = (i + 1) % segments
    # (inner_i, inner_j, outer_j): with the angle turning from +x toward +z, B-A points
    # along +z and C-B along +x at angle 0, so (B-A)x(C-B) is +y; swap for -y.
    t1 = np.stack([i, j, segments + j], 1)
    t2 = np.stack([i, segments + j, segments + i], 1)
    tris = np.vstack([t1, t2])
    if not up:
        tris = tris[:, [0, 2, 1]]
    return pos, tris


def near_clip_for(seed, aspect, eps=1e-4):
    """Camera-space depth behind which faces seen from behind are clipped (see the module
    doc), or Mitsuba's default 0.01 when the camera sees no face from behind."""
    cam = seed.camera
    o = np.asarray(cam["camera_position"], dtype=np.float64)
    fwd = np.asarray(cam["point_of_interest"], dtype=np.float64) - o
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, np.asarray(cam["up"], dtype=np.float64))
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    t = math.tan(math.radians(cam["angle"]) / 2)
    tx, ty = (t * aspect, t) if aspect >= 1 else (t, t / aspect)
    verts = np.asarray(seed.verts, dtype=np.float64)
    clip, front_depths = 0.0, []
    for tris in seed.tris.values():
        for i, j, k in tris:
            p = verts[[i, j, k]]
            n = np.cross(p[1] - p[0], p[2] - p[1])
            rel = np.vstack([p, p.mean(0)]) - o
            z = rel @ fwd
            visible = np.any((z > 0) & (np.abs(rel @ right) < tx * z) & (np.abs(rel @ up) < ty * z))
            if not visible:
                continue
            if np.dot(n, p[0] - o) > 0:  # the camera is behind this face
                clip = max(clip, float(z[:3].max()))
            else:
                front_depths.append(float(z[:3].max()))
    for _, c, r in seed.spheres:
        front_depths.append(float((np.asarray(c) - o) @ fwd + r))
    for _, c, h, _, rout in seed.rings:
        front_depths.append(float((np.asarray(c) - o) @ fwd + rout))
    if clip == 0.0:
        return 0.01
    clip += eps
    hidden = [d for d in front_depths if d < clip]
    if hidden:
        raise ValueError(f"near_clip {clip:.4f} would hide geometry the camera faces (depth {min(hidden):.4f})")
    return clip


class MitsubaScene:
    """Builds the two Mitsuba scene dicts (light pass, backdrop pass) of one seed scene."""

    def __init__(self, seed, work_dir, width, height):
        import mitsuba as mi

        self.mi = mi
        self.seed = seed
        self.work = work_dir
        self.size = (width, height)
        os.makedirs(work_dir, exist_ok=True)
        self._check_normals()
        self.near_clip = near_clip_for(seed, width / height)

    def _check_normals(self):
        # Verify the annulus winding once (the annulus function's comment is the contract).
        pos, tris = annulus((0.0, 0.0), 0.0, 1.0, 2.0, up=True, segments=8)
        a, b, c = pos[tris[0, 0]], pos[tris[0, 1]], pos[tris[0, 2]]
        n = np.cross(b - a, c - b)
        if n[1] <= 0:
            raise AssertionError("annulus winding: expected +y normal")

    def sensor(self, spp):
        mi, cam = self.mi, self.seed.camera
        w, h = self.size
        return {
            "type": "perspective",
            "fov": cam["angle"],
            "fov_axis": "smaller",
            "near_clip": self.near_clip,
            "to_world": mi.ScalarTransform4f().look_at(
                origin=cam["camera_position"], target=cam["point_of_interest"], up=cam["up"]),
            "film": {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "rgb",
                     "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": spp},
        }

    def bsdf(self, m, backdrop):
        """The front-side BSDF of material m; in the backdrop pass albedos are black."""
        mi = self.mi
        rs = np.minimum(np.asarray(m["reflective"], dtype=np.float64), 1.0)
        if m["texture"] is not None:
            bmp = mi.Bitmap(read_ppm_linear(m["texture"]))
            diffuse_tex = {"type": "bitmap", "bitmap": bmp, "raw": True,
                           "filter_type": "nearest", "wrap_mode": "repeat"}
            rd = None
        else:
            rd = np.minimum(np.asarray(m["diffuse"], dtype=np.float64), 1.0 - rs)
            diffuse_tex = None
        if m["roughness"] > 0:
            raise ValueError("roughness (glossy) materials are not converted: no seed scene compared here uses one")
        has_mirror = rs.max() > 0
        has_diffuse = diffuse_tex is not None or rd.max() > 0
        if backdrop or not has_diffuse:
            if not has_mirror:
                return {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}}
            return {"type": "conductor", "material": "none",
                    "specular_reflectance": {"type": "rgb", "value": rs.tolist()}}
        diffuse = {"type": "diffuse",
                   "reflectance": diffuse_tex or {"type": "rgb", "value": rd.tolist()}}
        if not has_mirror:
            return diffuse
        if diffuse_tex is not None:
            raise ValueError("textured diffuse + mirror is not converted (no seed scene has one)")
        # w >= max(rs) keeps the mirror's reflectance <= 1; when the diffuse part cannot then
        # fit in 1 - w, give the diffuse part priority (the conductor accepts values > 1).
        w = float(min(max(rs.max(), 0.05), 0.95))
        if rd.max() > 1.0 - w:
            w = float(max(1.0 - rd.max(), 0.05))
        diffuse["reflectance"]["value"] = (rd / (1.0 - w)).tolist()
        mirror = {"type": "conductor", "material": "none",
                  "specular_reflectance": {"type": "rgb", "value": (rs / w).tolist()}}
        return {"type": "blendbsdf", "weight": w, "bsdf_0": diffuse, "bsdf_1": mirror}

    def scene_dict(self, spp, backdrop):
        """backdrop=False: lights, no environment. backdrop=True: the backdrop alone."""
        s = self.seed
        d = {"type": "scene", "sensor": self.sensor(spp),
             "integrator": {"type": "path", "max_depth": -1, "rr_depth": 5}}
        if backdrop:
            d["backdrop"] = {"type": "constant", "radiance": {"type": "rgb", "value": list(s.background)}}
        verts = np.asarray(s.verts, dtype=np.float64)
        uvs = np.asarray(s.uvs, dtype=np.float64)
        for mat, tris in sorted(s.tris.items()):
            m = s.materials[mat]
            tris = np.asarray(tris)
            used = np.unique(tris)
            remap = np.full(len(verts), -1)
            remap[used] = np.arange(len(used))
            ply = os.path.join(self.work, f"faces_m{mat}.ply")
            write_ply(ply, verts[used], remap[tris], uvs[used] if m["texture"] else None)
            shape = {"type": "ply", "filename": ply, "face_normals": True,
                     "bsdf": self.bsdf(m, backdrop)}
            if not backdrop and max(m["emitted"]) > 0:
                shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": list(m["emitted"])}}
            d[f"faces_m{mat}"] = shape
        for k, (mat, c, r) in enumerate(s.spheres):
            d[f"sphere{k}"] = {"type": "sphere", "center": list(c), "radius": r,
                               "bsdf": self.bsdf(s.materials[mat], backdrop)}
        for k, (mat, (x, y, z), h, rin, rout) in enumerate(s.rings):
            b = self.bsdf(s.materials[mat], backdrop)
            lo, hi = [x, y - h / 2, z], [x, y + h / 2, z]
            d[f"ring{k}_outer"] = {"type": "cylinder", "p0": lo, "p1": hi, "radius": rout, "bsdf": b}
            d[f"ring{k}_inner"] = {"type": "cylinder", "p0": lo, "p1": hi, "radius": rin,
                                   "flip_normals": True, "bsdf": b}
            for name, yy, up in (("top", y + h / 2, True), ("bottom", y - h / 2, False)):
                pos, tris = annulus((x, z), yy, rin, rout, up)
                ply = os.path.join(self.work, f"ring{k}_{name}.ply")
                write_ply(ply, pos, tris)
                d[f"ring{k}_{name}"] = {"type": "ply", "filename": ply, "face_normals": True, "bsdf": b}
        return d


def exr_write(path, rgb):
    """Writes an HxWx3 linear float image as a float32 RGB OpenEXR."""
    import mitsuba as mi

    mi.Bitmap(np.ascontiguousarray(rgb, dtype=np.float32), mi.Bitmap.PixelFormat.RGB).write(path)


__all__ = ["SeedScene", "MitsubaScene", "exr_write", "srgb_to_linear"]
