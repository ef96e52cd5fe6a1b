#!/usr/bin/python3
"""Where do the mesher's crossing triangles lie on the background? (session 14, docs/mesher.md)

Usage:
  surfmend-cli repair MODEL -o BG.obj                    # the mesh command's background (doubles kept)
  surfmend-cli mesh BG.obj --no-repair -o OUT.stl --size H --report REP.json --max-ids 1000000
  /usr/bin/python3 scripts/bench/crossing_sheets.py BG.obj OUT.stl REP.json H

For every output triangle flagged `self_intersecting` in the report, the closest point of the
background on its own sheet (a facet whose normal agrees with the triangle's, dot > 0.3) is found,
and from there the nearest background facet facing the other way (normals dot < -0.9). The
distance between the two is the gap of the sheet pair the triangle sits on. Classes:
  fill        the triangle is a last-resort fill (`fallback_fill` in the advancing_front stage)
  coincident  a facing sheet within 1e-6 of the diagonal (a flap lying back on its neighbour,
              a zero-thickness fin: two sheets closer than the STL's float32 resolution)
  thin        a facing sheet within h/25 (a slit or wall much thinner than h)
  other       anything else
Also prints the background's fold edges (two facets on an edge with normals within 10 degrees
of opposite). Needs numpy; reads OBJ (v/f) or binary STL for the background, binary STL output.
"""
import json
import struct
import sys

import numpy as np


def read_mesh(path):
    if path.lower().endswith(".obj"):
        vs, fs = [], []
        for line in open(path):
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                vs.append([float(x) for x in t[1:4]])
            elif t[0] == "f":
                idx = [int(x.split("/")[0]) - 1 for x in t[1:]]
                for k in range(1, len(idx) - 1):
                    fs.append([idx[0], idx[k], idx[k + 1]])
        return np.array(vs, float), np.array(fs, int)
    data = open(path, "rb").read()
    nt = struct.unpack("<I", data[80:84])[0]
    rec = np.frombuffer(data[84:84 + 50 * nt], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    allv = rec["v"].astype(float).reshape(-1, 3)
    uv, inv = np.unique(allv, axis=0, return_inverse=True)
    return uv, inv.reshape(-1, 3)


def closest_points(x, A, B, C):
    """Closest points of x on each triangle (A[i], B[i], C[i]) (Ericson), vectorised."""
    ab, ac, ap = B - A, C - A, x - A
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp = x - B
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    cp = x - C
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    den = va + vb + vc
    den = np.where(np.abs(den) > 0, den, 1.0)
    v = vb / den
    w = vc / den
    out = A + ab * v[:, None] + ac * w[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        # edge regions (later assignments win in Ericson's order reversed below)
        m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        out[m] = (B + (C - B) * t[:, None])[m]
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        out[m] = (A + ac * t[:, None])[m]
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        out[m] = (A + ab * t[:, None])[m]
    m = (d6 >= 0) & (d5 <= d6)
    out[m] = C[m]
    m = (d3 >= 0) & (d4 <= d3)
    out[m] = B[m]
    m = (d1 <= 0) & (d2 <= 0)
    out[m] = A[m]
    return out


def main():
    if len(sys.argv) != 5:
        print(__doc__)
        sys.exit(2)
    bg_path, out_path, rep_path, h = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
    V, F = read_mesh(bg_path)
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    nrm = np.cross(B - A, C - A)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1), 1e-300)[:, None]
    cen = (A + B + C) / 3.0
    rad = np.max(np.stack([np.linalg.norm(P - cen, axis=1) for P in (A, B, C)]), axis=0)
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))

    def nearest(x, mask):
        idx = np.nonzero(mask)[0]
        if len(idx) == 0:
            return np.inf, None
        lb = np.linalg.norm(cen[idx] - x, axis=1) - rad[idx]
        order = np.argsort(lb)
        best, bp = np.inf, None
        for s in range(0, len(order), 256):
            chunk = idx[order[s:s + 256]]
            if lb[order[s]] > best:
                break
            p = closest_points(x, A[chunk], B[chunk], C[chunk])
            d = np.linalg.norm(p - x, axis=1)
            k = int(np.argmin(d))
            if d[k] < best:
                best, bp = float(d[k]), p[k]
        return best, bp

    # fold edges of the background
    edges = {}
    for f, t in enumerate(F):
        for k in range(3):
            a, b = int(t[k]), int(t[(k + 1) % 3])
            edges.setdefault((min(a, b), max(a, b)), []).append(f)
    folds = sum(1 for fs in edges.values() if len(fs) == 2 and nrm[fs[0]] @ nrm[fs[1]] < -np.cos(np.radians(10)))

    OV, OF = read_mesh(out_path)
    rep = json.load(open(rep_path))
    af = [s for s in rep["stages"] if s["stage"] == "advancing_front"][0]
    sets = {f["kind"]: set(f.get("ids", [])) for f in af.get("flagged", [])}
    crossing = sorted(sets.get("self_intersecting", set()))
    fills = sets.get("fallback_fill", set())
    counts = {"fill": 0, "coincident": 0, "thin": 0, "other": 0}
    gaps = []
    for t in crossing:
        P3 = OV[OF[t]]
        tn = np.cross(P3[1] - P3[0], P3[2] - P3[0])
        tn /= max(np.linalg.norm(tn), 1e-300)
        if t in fills:
            counts["fill"] += 1
            continue
        x = P3.mean(0)
        _, p = nearest(x, nrm @ tn > 0.3)
        if p is None:
            counts["other"] += 1
            continue
        g, _ = nearest(p, nrm @ tn < -0.9)
        gaps.append(g)
        if g <= 1e-6 * diag:
            counts["coincident"] += 1
        elif g <= h / 25.0:
            counts["thin"] += 1
        else:
            counts["other"] += 1
    print("background: %d facets, diagonal %.6g, %d fold edges (normals within 10 deg of opposite)" % (len(F), diag, folds))
    print("output: %d triangles, %d flagged self_intersecting, %d fallback_fill" % (len(OF), len(crossing), len(fills)))
    print("crossing triangles by class: " + ", ".join("%s %d" % kv for kv in counts.items()))
    if gaps:
        g = np.array(gaps)
        print("gap to the facing sheet (non-fill crossing triangles), / h: median %.2e, 90th pct %.2e" %
              (np.median(g) / h, np.percentile(g, 90) / h))


if __name__ == "__main__":
    main()
