#!/usr/bin/python3
"""make_big_stl.py - make a large binary STL for the read + weld benchmark.

Usage:
  make_big_stl.py [IN] OUT.stl [--min-facets N] [--meshstats DIR]

Reads IN (default: openfoam/propellerTip.obj.stl of the shared corpus, 33 432 facets),
welds it exactly, then splits every triangle 1 -> 4 at its edge midpoints until the mesh has
at least N facets (default 2 000 000; propellerTip x 64 = 2 139 648). Midpoints are shared by
the two triangles of an edge, so the result is watertight wherever the input was, and the
orientation of every facet is kept. Coordinates are rounded to float32 after each level, so
the file holds exactly the vertices the script computed. The output is deterministic: the same
input gives the same bytes.

Needs python3-numpy and /work/shared/tools/meshstats.py (its reader, weld and writer).
Run it with /usr/bin/python3 (Debian's, which has numpy).
"""
import argparse
import os
import sys

import numpy as np

DEFAULT_MESHSTATS_DIR = "/work/shared/tools"
DEFAULT_INPUT = "/work/shared/data/models/openfoam/propellerTip.obj.stl"


def subdivide(verts, tris):
    """One 1 -> 4 midpoint split. verts: (V,3) float64, tris: (F,3) int64."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    # Undirected edges (ab, bc, ca) of every triangle, keyed by (min, max) vertex id.
    e0 = np.stack([a, b, c], axis=1)
    e1 = np.stack([b, c, a], axis=1)
    lo = np.minimum(e0, e1).reshape(-1)
    hi = np.maximum(e0, e1).reshape(-1)
    keys = lo * np.int64(len(verts)) + hi
    # np.unique sorts, so edge (and thus new vertex) numbering is deterministic.
    uniq, inverse = np.unique(keys, return_inverse=True)
    ulo = uniq // np.int64(len(verts))
    uhi = uniq % np.int64(len(verts))
    # Round to float32 so the file holds exactly these points (the mean of two float32 values
    # is exact in float64; only this rounding is lossy, and it is the same for both neighbours).
    mid = ((verts[ulo] + verts[uhi]) * 0.5).astype(np.float32).astype(np.float64)
    new_verts = np.concatenate([verts, mid])
    m = (inverse.reshape(-1, 3) + len(verts)).astype(np.int64)
    mab, mbc, mca = m[:, 0], m[:, 1], m[:, 2]
    new_tris = np.concatenate([
        np.stack([a, mab, mca], axis=1),
        np.stack([mab, b, mbc], axis=1),
        np.stack([mca, mbc, c], axis=1),
        np.stack([mab, mbc, mca], axis=1),
    ])
    # Keep the four children of a facet next to each other (locality like a real export).
    new_tris = new_tris.reshape(4, -1, 3).transpose(1, 0, 2).reshape(-1, 3)
    return new_verts, new_tris


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="+", metavar="[IN] OUT.stl")
    ap.add_argument("--min-facets", type=int, default=2_000_000)
    ap.add_argument("--meshstats", default=DEFAULT_MESHSTATS_DIR,
                    help="folder holding meshstats.py (default %(default)s)")
    args = ap.parse_args(argv[1:])
    if len(args.paths) == 1:
        src, out = DEFAULT_INPUT, args.paths[0]
    elif len(args.paths) == 2:
        src, out = args.paths
    else:
        ap.error("expected [IN] OUT.stl")

    sys.path.insert(0, args.meshstats)
    import meshstats  # noqa: E402 (path set just above)

    m = meshstats.load(src)
    # Exact weld over the referenced corners (bitwise equal, -0.0 == 0.0).
    corners = m.verts[m.tris.reshape(-1)]
    verts, inverse = meshstats.weld(corners)
    tris = inverse.reshape(-1, 3).astype(np.int64)
    print("%s: %d facets, %d welded vertices" % (src, len(tris), len(verts)))
    if len(tris) == 0:
        print("no facets in input", file=sys.stderr)
        return 1

    levels = 0
    while len(tris) < args.min_facets:
        verts, tris = subdivide(verts, tris)
        levels += 1
        print("level %d: %d facets, %d vertices" % (levels, len(tris), len(verts)))

    # A midpoint that rounds onto an existing float32 point would weld away in the file.
    distinct = len(meshstats.weld(verts)[0])
    if distinct != len(verts):
        print("note: %d vertices coincide after float32 rounding" % (len(verts) - distinct))

    header = ("surfmend make_big_stl.py %s x%d" % (os.path.basename(src), 4 ** levels)).encode()
    out_dir = os.path.dirname(os.path.abspath(out))
    os.makedirs(out_dir, exist_ok=True)
    tmp = out + ".tmp"
    meshstats.write_binary_stl(tmp, verts, tris, header=header)
    os.replace(tmp, out)
    print("wrote %s: %d facets (%d levels of 1->4 subdivision), %d bytes"
          % (out, len(tris), levels, os.path.getsize(out)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
