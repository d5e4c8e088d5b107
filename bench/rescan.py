#!/usr/bin/python3
"""rescan.py - the bench's re-scanned skulls: each skull of DATA_DIR scanned again by
another pipeline, for `make bench-accuracy`'s `rescan` perturbation.

A re-scan: points sampled uniformly over the surface (area-weighted, seeded), each moved
along its face's normal by Gaussian noise (RMS = NOISE x the mean edge of the source), the
surface rebuilt from the oriented points by screened Poisson reconstruction (Kazhdan and
Hoppe 2013, Open3D's create_from_point_cloud_poisson: Debian's python3-open3d), and the
reconstruction's extrapolated part trimmed: a vertex goes when its density is below the
DENSITY_QUANTILE quantile of the vertex densities and it lies farther than FAR x the mean
sample spacing from every sample (a balloon over a large opening; the density alone, at a
3 % quantile, also cut thousands of small holes into well-sampled surface). Small holes
and openings come back closed, the triangulation is Poisson's (marching cubes on an
octree), with many more vertices.

Files: OUT_DIR/<stem>.s<seed>.ply (binary PLY) and OUT_DIR/index.tsv (file, seed, path,
key), the cache: a row is made again only when its key changes (sha256 of the source
file, the seed and VERSION). Deterministic: numpy's seeded generator for the samples and
the noise, one thread for Open3D (its reconstruction is run twice on the first mesh to
check, with --check).

Usage: rescan.py DATA_DIR OUT_DIR [--seeds N] [--check]
"""
import hashlib
import os
import sys

import numpy as np
import open3d as o3d

VERSION = "2"  # part of the cache key: change it when the method below changes
SAMPLES = 200000
NOISE = 0.25  # RMS displacement along the normal, x the source's mean edge
DEPTH = 8  # Poisson octree depth: 2^8 cells across the bounding cube
DENSITY_QUANTILE = 0.05
FAR = 4.0  # x the mean sample spacing: farther from every sample is extrapolated
EXTENSIONS = (".ply", ".obj", ".stl", ".off")


def key_of(path, seed):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    h.update(("seed %d version %s" % (seed, VERSION)).encode())
    return h.hexdigest()[:16]


def mean_edge(v, f):
    e = np.concatenate([v[f[:, 0]] - v[f[:, 1]], v[f[:, 1]] - v[f[:, 2]], v[f[:, 2]] - v[f[:, 0]]])
    return float(np.mean(np.linalg.norm(e, axis=1)))


def sample(v, f, rng, n):
    """n points area-weighted over the triangles, each with its face's unit normal."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    keep = area > 0
    a, b, c, cross, area = a[keep], b[keep], c[keep], cross[keep], area[keep]
    tri = rng.choice(len(area), size=n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    u, w = 1 - s, s * r2  # uniform in the triangle
    p = u[:, None] * a[tri] + (1 - u - w)[:, None] * b[tri] + w[:, None] * c[tri]
    normal = cross[tri] / (2 * area[tri])[:, None]
    return p, normal


def rescan(path, seed):
    src = o3d.io.read_triangle_mesh(path)
    v, f = np.asarray(src.vertices, dtype=np.float64), np.asarray(src.triangles)
    if len(v) < 4 or len(f) < 1:
        raise ValueError("%s: no triangles Open3D can read" % path)
    rng = np.random.default_rng(seed)
    p, n = sample(v, f, rng, SAMPLES)
    p = p + (NOISE * mean_edge(v, f) * rng.standard_normal(len(p)))[:, None] * n
    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(p)
    pcd.normals = o3d.utility.Vector3dVector(n)
    mesh, density = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
        pcd, depth=DEPTH, n_threads=1)
    density = np.asarray(density)
    spacing = np.sqrt(src.get_surface_area() / SAMPLES)
    verts = o3d.geometry.PointCloud()
    verts.points = mesh.vertices
    far = np.asarray(verts.compute_point_cloud_distance(pcd)) > FAR * spacing
    mesh.remove_vertices_by_mask((density < np.quantile(density, DENSITY_QUANTILE)) & far)
    mesh.remove_unreferenced_vertices()
    return mesh


def main(argv):
    args = [a for a in argv[1:] if not a.startswith("--")]
    seeds = 2
    if "--seeds" in argv:
        seeds = int(argv[argv.index("--seeds") + 1])
        args.remove(str(seeds))
    if len(args) != 2:
        sys.stderr.write(__doc__.split("Usage: ")[1])
        return 2
    data, out = args
    os.makedirs(out, exist_ok=True)
    index = os.path.join(out, "index.tsv")
    cached = {}
    if os.path.exists(index):
        for line in open(index):
            cols = line.rstrip("\n").split("\t")
            if len(cols) == 4 and cols[0] != "file":
                cached[(cols[0], int(cols[1]))] = (cols[2], cols[3])
    rows = []
    names = sorted(n for n in os.listdir(data) if n.lower().endswith(EXTENSIONS))
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    for name in names:
        for seed in range(1, seeds + 1):
            key = key_of(os.path.join(data, name), seed)
            stem = os.path.splitext(name)[0]
            path = os.path.join(out, "%s.s%d.ply" % (stem, seed))
            if cached.get((name, seed)) != (os.path.basename(path), key) or not os.path.exists(path):
                mesh = rescan(os.path.join(data, name), seed)
                if not o3d.io.write_triangle_mesh(path, mesh, write_ascii=False):
                    raise OSError("%s: cannot write" % path)
                print("rescan: %s seed %d: %d vertices, %d faces" %
                      (name, seed, len(mesh.vertices), len(mesh.triangles)), flush=True)
            rows.append((name, seed, os.path.basename(path), key))
    with open(index + ".tmp", "w") as f:
        f.write("file\tseed\tpath\tkey\n")
        for r in rows:
            f.write("%s\t%d\t%s\t%s\n" % r)
    os.replace(index + ".tmp", index)
    if "--check" in argv and names:
        a, b = rescan(os.path.join(data, names[0]), 1), rescan(os.path.join(data, names[0]), 1)
        same = (np.array_equal(np.asarray(a.vertices), np.asarray(b.vertices)) and
                np.array_equal(np.asarray(a.triangles), np.asarray(b.triangles)))
        print("rescan: %s seed 1 made twice: %s" % (names[0], "identical" if same else "DIFFERENT"))
        return 0 if same else 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
