#!/usr/bin/python3
"""The meshing yardstick of the brief, on every corpus model (not a sample).

For each model of MANIFEST.json: `surfmend-cli mesh MODEL -o OUT.stl --size H` with
H = --frac x the bounding-box diagonal (repair first, as a user gets it), then
../shared/bench/quality.py on the output against the input. A model PASSES when the mesher
exits 0 and the output has >= 99.5 % of its triangles with minimum angle >= 30 deg, is a closed
manifold, and TetGen (-pq1.4) accepts it. Hausdorff distance (/ diagonal) and output
triangles per second (wall time of the whole CLI run: read, repair, mesh, write) are reported.

  scripts/mesh_yardstick.py [--cli build/app/cli/surfmend-cli] [--frac 0.025] [--jobs 1]
                            [--only SUBSTR] [--list FILE] [--start N] [--samples 20000] [--json OUT.json]

A crash (signal), a timeout or a non-zero exit counts as a failure and is listed with its reason.
Needs /usr/bin/python3 with numpy and scipy (quality.py) and tetgen.
"""
import argparse
import concurrent.futures
import json
import math
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.abspath(os.path.join(HERE, "..", "..", "shared"))
MODELS = os.path.join(SHARED, "data", "models")
QUALITY = os.path.join(SHARED, "bench", "quality.py")


def one(a, f, s, tmp):
    src = os.path.join(MODELS, f)
    lo, hi = s.get("bbox_min"), s.get("bbox_max")
    row = {"file": f}
    if not lo or not hi:
        row.update(ok=False, why="no bounding box in MANIFEST (empty model)")
        return row
    diag = math.dist(lo, hi)
    h = a.frac * diag
    row["h"] = h
    out = os.path.join(tmp, f.replace("/", "__") + ".mesh.stl")
    t0 = time.time()
    try:
        r = subprocess.run([a.cli, "mesh", src, "-o", out, "--size", "%.9g" % h], capture_output=True,
                           text=True, errors="replace", timeout=a.timeout)
        row["exit"] = r.returncode
        row["stderr"] = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""
    except subprocess.TimeoutExpired:
        row["exit"] = "timeout"
    row["seconds"] = round(time.time() - t0, 3)
    if row["exit"] != 0 or not os.path.exists(out):
        row.update(ok=False, why="exit %s %s" % (row["exit"], row.get("stderr", "")))
        return row
    # quality.py reads STL only: for OBJ/OFF/PLY/3MF/DXF originals the reference is the input as
    # read and welded (no repair), written as STL by the same CLI.
    ref = src
    if not src.lower().endswith(".stl"):
        ref = os.path.join(tmp, f.replace("/", "__") + ".ref.stl")
        try:
            subprocess.run([a.cli, "repair", src, "-o", ref, "--until", "weld"], capture_output=True,
                           timeout=a.timeout)
        except subprocess.TimeoutExpired:
            pass
        if not os.path.exists(ref):
            row.update(ok=False, why="could not write an STL reference of the input for quality.py")
            return row
    try:
        q = subprocess.run(["/usr/bin/python3", QUALITY, ref, out, "--h", "%.9g" % h, "--samples", str(a.samples),
                            "--tetgen-timeout", str(a.tetgen_timeout)], capture_output=True, text=True,
                           errors="replace", timeout=a.timeout + 2 * a.tetgen_timeout)
        qj = json.loads(q.stdout)
    except (subprocess.TimeoutExpired, ValueError):
        row.update(ok=False, why="quality.py failed")
        return row
    tris = qj.get("triangles", 0)
    lt30 = qj.get("frac_min_angle_lt30", 1.0)
    topo = qj.get("topology", {})
    tet = qj.get("tetgen", {})
    dist = qj.get("distance", {})
    row.update(triangles=tris, tris_per_s=tris / max(row["seconds"], 1e-9), frac_ge30=1.0 - lt30,
               min_angle=qj.get("min_angle_deg", {}).get("min"), closed=bool(topo.get("closed_manifold")),
               tetgen=bool(tet.get("accepted")), hausdorff_rel_diag=dist.get("hausdorff_rel_diag"))
    bad = []
    if row["frac_ge30"] < 0.995:
        bad.append("%.2f%% >= 30deg" % (100 * row["frac_ge30"]))
    if not row["closed"]:
        bad.append("not closed manifold")
    if not row["tetgen"]:
        bad.append("tetgen refused")
    row["ok"] = not bad
    row["why"] = ",".join(bad)
    for path in {out, ref} - {src}:
        try:
            os.remove(path)
        except OSError:
            pass
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default=os.path.join(HERE, "..", "build", "app", "cli", "surfmend-cli"))
    ap.add_argument("--frac", type=float, default=0.025)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--timeout", type=int, default=600)
    ap.add_argument("--tetgen-timeout", type=int, default=120)
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--only", default="")
    ap.add_argument("--start", type=int, default=0, help="skip the first N models of MANIFEST.json (resume a sweep)")
    ap.add_argument("--list", default="", help="only the corpus paths listed in this file, one per line (re-run a subset)")
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    manifest = json.load(open(os.path.join(MODELS, "MANIFEST.json")))
    listed = set(l.strip() for l in open(a.list) if l.strip()) if a.list else None
    todo = [(e["file"], e["stats"]) for e in manifest if a.only in e["file"] and (listed is None or e["file"] in listed)][a.start:]
    tmp = tempfile.mkdtemp(prefix="mesh_yardstick_")
    rows = []
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
        for fu in concurrent.futures.as_completed([ex.submit(one, a, f, s, tmp) for f, s in todo]):
            r = fu.result()
            rows.append(r)
            extra = ""
            if "triangles" in r:
                extra = "%7d tris %6.0f k/s  >=30: %6.2f%%  H/diag %.2e" % (
                    r["triangles"], r["tris_per_s"] / 1e3, 100 * r["frac_ge30"], r["hausdorff_rel_diag"] or -1)
            print("%-55s %-4s %6.1fs %s %s" % (r["file"], "PASS" if r["ok"] else "no", r.get("seconds", 0), extra,
                                               r["why"]), flush=True)
    rows.sort(key=lambda r: r["file"])
    n, k = len(rows), sum(r["ok"] for r in rows)
    crashed = [r["file"] for r in rows if r.get("exit") not in (0, 1, 2, None)]
    print("\nPASS: %d of %d (%.1f %%); crashed or timed out: %d %s" % (k, n, 100.0 * k / max(1, n), len(crashed),
                                                                     " ".join(crashed)))
    meshed = [r for r in rows if "triangles" in r]
    if meshed:
        tot_t = sum(r["triangles"] for r in meshed)
        tot_s = sum(r["seconds"] for r in meshed)
        print("meshed %d models: %d triangles in %.1f s of CLI wall time (%.0f k tris/s overall, read+repair included)"
              % (len(meshed), tot_t, tot_s, tot_t / max(tot_s, 1e-9) / 1e3))
    if a.json:
        json.dump(rows, open(a.json, "w"), indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
