#!/usr/bin/python3
"""The repair yardstick of the brief: the share of corpus models that come out CLEAN.

CLEAN = 0 boundary, 0 non-manifold and 0 inconsistent edges, 0 degenerate facets and 0
self-intersecting pairs, measured by the independent checker ../shared/tools/meshstats.py on the
file `surfmend-cli repair` wrote -- and the surface kept (area within 1 % of the input's, once the
area the report says it added as hole fills or removed as duplicates is accounted for).

  scripts/yardstick.py [--cli build/app/cli/surfmend-cli] [--ext stl] [--jobs 2] [--only SUBSTR]
                       [--json OUT.json] [--markdown]

Every corpus file of MANIFEST.json is repaired (all of them, not a sample), the output format is
--ext (stl = binary float32 STL, what most users export; ply = binary double PLY). A crash (signal)
or a timeout counts as not clean and is listed. Needs /usr/bin/python3 with numpy (meshstats).
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.abspath(os.path.join(HERE, "..", "..", "shared"))
MODELS = os.path.join(SHARED, "data", "models")
MESHSTATS = os.path.join(SHARED, "tools", "meshstats.py")
KEYS = ("boundary_edges", "nonmanifold_edges", "inconsistent_edges", "degenerate", "si_pairs")


def meshstats(path, timeout):
    r = subprocess.run(["/usr/bin/python3", MESHSTATS, "stats", path], capture_output=True, text=True,
                       errors="replace", timeout=timeout)
    if r.returncode != 0 or not r.stdout.strip():
        return None
    return json.loads(r.stdout.strip().splitlines()[-1])


def one(cli, f, s, tmp, ext, timeout):
    src = os.path.join(MODELS, f)
    out = os.path.join(tmp, f.replace("/", "__") + ".out." + ext)
    rep = out + ".json"
    row = {"file": f, "facets_in": s.get("facets", 0)}
    t0 = time.time()
    try:
        r = subprocess.run([cli, "repair", src, "-o", out, "--report", rep, "--max-ids", "0"],
                           capture_output=True, text=True, errors="replace", timeout=timeout)
        row["exit"] = r.returncode
        row["stderr"] = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""
    except subprocess.TimeoutExpired:
        row["exit"] = "timeout"
    row["seconds"] = round(time.time() - t0, 3)
    if row["exit"] not in (0, 1) or not os.path.exists(out):
        row["clean"] = False
        row["why"] = "exit %s %s" % (row["exit"], row.get("stderr", ""))
        return row
    # Area the repair changes on purpose, each change checked by its stage: hole fills (gaps),
    # verified overlapping zones and duplicates (overlap), lone facets (gaps), pieces inside other
    # parts (intersections).
    added = removed = 0.0
    try:
        report = json.load(open(rep))
        last = None
        for st in report.get("stages", []):
            c = st.get("counts", {})
            name = st.get("stage")
            if name == "gaps":
                added += float(c.get("hole_fill_area", 0.0))
                # Lone facets sharing no vertex with the rest (a stray sheet, part of no solid).
                removed += float(c.get("isolated_area_removed", 0.0))
            if name == "overlap":
                removed += max(0.0, float(c.get("area_before", 0.0)) - float(c.get("area_after", 0.0)))
            if name == "intersections" and last is not None:
                removed += max(0.0, last - float(report.get("result", {}).get("area", last)))
            if "area_after" in c:
                last = float(c["area_after"])
    except (OSError, ValueError):
        pass
    try:
        st = meshstats(out, timeout)
    except subprocess.TimeoutExpired:
        st = None
    if st is None:
        row["clean"] = False
        row["why"] = "checker failed on output"
        return row
    area_in = s.get("area") or 0.0
    ref = area_in - removed
    kept = st.get("area", 0.0) - added
    row.update({k: st.get(k, 0) for k in KEYS})
    row["area_in"], row["area_out"], row["area_added"], row["area_removed"] = area_in, st.get("area", 0.0), added, removed
    bad = [k for k in KEYS if st.get(k, 0)]
    area_ok = ref > 0 and abs(kept - ref) <= 0.01 * ref
    if not area_ok:
        bad.append("area %+.2f%%" % (100.0 * (kept - ref) / ref if ref else 0.0))
    row["clean"] = not bad
    row["why"] = ",".join(bad)
    for p in (out, rep):
        try:
            os.remove(p)
        except OSError:
            pass
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default=os.path.join(HERE, "..", "build", "app", "cli", "surfmend-cli"))
    ap.add_argument("--ext", default="stl")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=int, default=900)
    ap.add_argument("--only", default="")
    ap.add_argument("--json", default="")
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args()
    manifest = json.load(open(os.path.join(MODELS, "MANIFEST.json")))
    todo = [(e["file"], e["stats"]) for e in manifest if a.only in e["file"]]
    tmp = tempfile.mkdtemp(prefix="yardstick_")
    rows = []
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
        futs = [ex.submit(one, a.cli, f, s, tmp, a.ext, a.timeout) for f, s in todo]
        for fu in concurrent.futures.as_completed(futs):
            row = fu.result()
            rows.append(row)
            print("%-60s %-5s %7.1fs %s" % (row["file"], "CLEAN" if row["clean"] else "no", row["seconds"],
                                            row["why"]), flush=True)
    rows.sort(key=lambda r: r["file"])
    n = len(rows)
    k = sum(r["clean"] for r in rows)
    # exit 2 = the input was rejected with a message (empty or unreadable file): not a crash.
    rejected = [r["file"] for r in rows if r["exit"] == 2]
    crashed = [r["file"] for r in rows if r["exit"] not in (0, 1, 2)]
    print()
    print("CLEAN: %d of %d (%.1f %%); rejected with a message: %d %s; crashed or timed out: %d %s"
          % (k, n, 100.0 * k / max(1, n), len(rejected), " ".join(rejected), len(crashed), " ".join(crashed)))
    by_top = {}
    for r in rows:
        t = r["file"].split("/")[0]
        c = by_top.setdefault(t, [0, 0])
        c[0] += r["clean"]
        c[1] += 1
    print("by collection: " + ", ".join("%s %d/%d" % (t, c[0], c[1]) for t, c in sorted(by_top.items())))
    if a.markdown:
        print("\n| model | facets | s | result |\n|---|---:|---:|---|")
        for r in rows:
            print("| %s | %d | %.1f | %s |" % (r["file"], r["facets_in"], r["seconds"], "CLEAN" if r["clean"] else r["why"]))
    if a.json:
        json.dump(rows, open(a.json, "w"), indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
