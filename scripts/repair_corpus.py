#!/usr/bin/python3
"""Repair the corpus set of issue #3 and score every output with the independent checker.

The set: every admesh/* model, and the thingi10k/ and trimesh/ models that are open, non-manifold,
inconsistently oriented or inside out (signed volume < 0), per ../shared/data/models/MANIFEST.json.
Non-STL originals are taken as their binary-STL twins (<name>.stl). The goal counts only models
whose parts do not intersect each other: by default no self-intersecting facet pair at all in the
input (meshstats si_pairs == 0). meshstats welds touching solids into one component, so its
si_pairs_between_components misses solids that touch or cross where they share a vertex
(trimesh/two_objects: 12 pairs, all "same component"); --goal between restores that narrower
filter (sessions 3-11).

  scripts/repair_corpus.py [--tool build/tests/repair/repair_tool] [--until STAGE] [--admesh]
                           [--markdown] [--goal any|between]

Needs /usr/bin/python3 (numpy, for meshstats.py). Prints one row per model: ours (and admesh's
with --admesh) as measured by meshstats: boundary / non-manifold / inconsistent edges,
degenerate facets, area change against the input; "clean" = all four zero and area within 1 %.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.abspath(os.path.join(HERE, "..", "..", "shared"))
MODELS = os.path.join(SHARED, "data", "models")
MESHSTATS = os.path.join(SHARED, "tools", "meshstats.py")
ADMESH = os.path.join(SHARED, "bench", "peers", "admesh_repair.sh")


def corpus_set():
    manifest = json.load(open(os.path.join(MODELS, "MANIFEST.json")))
    by_file = {e["file"]: e for e in manifest}
    out = []
    for e in manifest:
        f, s = e["file"], e["stats"]
        if not f.lower().endswith(".stl"):
            continue
        top = f.split("/")[0]
        defective = (s["boundary_edges"] or s["nonmanifold_edges"] or s["inconsistent_edges"]
                     or s.get("signed_volume", 0.0) < 0)
        if top == "admesh" or (top in ("thingi10k", "trimesh") and defective):
            out.append((f, s))
    return out


def stats(path):
    r = subprocess.run(["/usr/bin/python3", MESHSTATS, "stats", path], capture_output=True, text=True, errors="replace")
    if r.returncode != 0:
        return None
    return json.loads(r.stdout.strip().splitlines()[-1])


def clean(st, area_in):
    if st is None:
        return False, "no output"
    bad = [k for k in ("boundary_edges", "nonmanifold_edges", "inconsistent_edges", "degenerate") if st[k]]
    area_ok = area_in > 0 and "area" in st and abs(st["area"] - area_in) <= 0.01 * area_in
    return (not bad and area_ok), ",".join(bad + ([] if area_ok else ["area"]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", default=os.path.join(HERE, "..", "build", "tests", "repair", "repair_tool"))
    ap.add_argument("--admesh", action="store_true")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--until", default="", help="last repair stage (orient = issue #3's stages 1-5)")
    ap.add_argument("--goal", choices=["any", "between"], default="any")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="repair_corpus_")
    rows, n_goal, n_clean, n_clean_adm, n_topo, n_topo_adm, n_kept = [], 0, 0, 0, 0, 0, 0
    for f, s in corpus_set():
        src = os.path.join(MODELS, f)
        if "area" not in s:
            s = dict(s, area=stats(src)["area"])
        out = os.path.join(tmp, f.replace("/", "__"))
        r = subprocess.run([a.tool, src, out] + (["--until", a.until] if a.until else []), capture_output=True, text=True, errors="replace", timeout=600)
        ours = stats(out) if r.returncode == 0 else None
        # Area the repair may change legitimately: exact duplicates / verified overlaps removed
        # (overlap stage), hole fills added (gaps stage). dA' compares the rest with the input.
        areas = dict(zip(["in", "removed", "fill", "out"], [0.0] * 4))
        for line in r.stdout.splitlines():
            if line.startswith("areas:"):
                w = line.split()
                areas = {"in": float(w[2]), "removed": float(w[4]), "fill": float(w[6]), "out": float(w[8])}
        if ours is not None and "area" not in ours:
            print("note: meshstats gave no area for %s: %s" % (f, sorted(ours)), file=sys.stderr)
            ours["area"] = 0.0
        if ours is not None:
            ours["area_kept"] = ours["area"] - areas["fill"]
            ours["area_ref"] = areas["in"] - areas["removed"]
        ok, why = clean(ours, s["area"])
        adm = None
        if a.admesh:
            aout = out + ".admesh.stl"
            try:
                ra = subprocess.run(["sh", ADMESH, src, aout], capture_output=True, text=True,
                                    errors="replace", timeout=600)
                adm = stats(aout) if ra.returncode == 0 else None
            except subprocess.TimeoutExpired:
                adm = None
        aok, awhy = clean(adm, s["area"]) if a.admesh else (False, "")
        goal = s.get("si_pairs" if a.goal == "any" else "si_pairs_between_components", 0) == 0
        if goal:
            n_goal += 1
            n_clean += ok
            n_clean_adm += aok
            topo = clean(ours, 1.0)[1].replace("area", "").strip(",") == "" if ours else False
            n_topo += topo
            n_kept += topo and abs(ours["area_kept"] - ours["area_ref"]) <= 0.01 * ours["area_ref"]
            if a.admesh and adm is not None:
                n_topo_adm += clean(adm, 1.0)[1].replace("area", "").strip(",") == ""
        rows.append((f, s, ours, ok, why, adm, aok, awhy, goal))

    def fig(st, area_in):
        if st is None:
            return "fail"
        da = 100.0 * (st.get("area", 0.0) - area_in) / area_in if area_in else 0.0
        txt = "%d/%d/%d/%d %+.2f%%" % (st["boundary_edges"], st["nonmanifold_edges"],
                                        st["inconsistent_edges"], st["degenerate"], da)
        if "area_ref" in st and st["area_ref"] > 0:
            txt += " (%+.2f%%)" % (100.0 * (st["area_kept"] - st["area_ref"]) / st["area_ref"])
        return txt

    sep = " | " if a.markdown else "  "
    head = ["model", "in b/nm/inc/deg", "ours b/nm/inc/deg dA", "ok"]
    if a.admesh:
        head += ["admesh b/nm/inc/deg dA", "ok"]
    head += ["goal set"]
    if a.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
    else:
        print(sep.join(head))
    for f, s, ours, ok, why, adm, aok, awhy, goal in rows:
        cells = [f, "%d/%d/%d/%d" % (s["boundary_edges"], s["nonmanifold_edges"], s["inconsistent_edges"], s["degenerate"]),
                 fig(ours, s["area"]), "yes" if ok else "no (%s)" % why]
        if a.admesh:
            cells += [fig(adm, s["area"]), "yes" if aok else "no (%s)" % awhy]
        cells += ["yes" if goal else "no (parts intersect)"]
        print(("| " + " | ".join(cells) + " |") if a.markdown else sep.join(cells))
    print()
    print("goal set (no intersecting parts): %d models; clean with surfmend (area within 1 %% of the input): %d (%.0f %%)" %
          (n_goal, n_clean, 100.0 * n_clean / max(1, n_goal)))
    pc = lambda k: "%d (%.0f %%)" % (k, 100.0 * k / max(1, n_goal))
    print("  0 boundary/non-manifold/inconsistent/degenerate (area not tested): surfmend %s" % pc(n_topo)
          + (", admesh %s" % pc(n_topo_adm) if a.admesh else ""))
    print("  same, and area within 1 %% once hole fills and removed duplicates are accounted: surfmend %s" % pc(n_kept))
    if a.admesh:
        print("clean with admesh (area within 1 %% of the input): %s" % pc(n_clean_adm))


if __name__ == "__main__":
    sys.exit(main())
