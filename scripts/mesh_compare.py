#!/usr/bin/python3
# mesh_compare.py BASE_CLI NEW_CLI LIST OUT.json: mesh each model of LIST (corpus paths, one per line) with both
# CLIs at diagonal/40; where the outputs differ, score both with ../shared/bench/quality.py (pass = >= 99.5 % of
# triangles >= 30 deg, closed manifold, TetGen accepts; hd = quality.py's Hausdorff / diagonal). Used for the mesher
# regression checks since session 10.
import sys, json, os, math, subprocess, time, filecmp, tempfile
base, new, lst, outj = sys.argv[1:5]
SHARED = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared"))
MODELS = os.path.join(SHARED, "data", "models"); QUALITY = os.path.join(SHARED, "bench", "quality.py")
man = {e["file"]: e["stats"] for e in json.load(open(os.path.join(MODELS, "MANIFEST.json")))}
tmp = tempfile.mkdtemp(prefix="m10reg2_")
rows = []
def mesh(cli, src, out, h):
    t0 = time.time()
    r = subprocess.run(["nice", "-n", "10", cli, "mesh", src, "-o", out, "--size", "%.9g" % h], capture_output=True, text=True, timeout=300)
    return r.returncode, time.time() - t0
def quality(src, ref, out, h):
    q = subprocess.run(["nice", "-n", "10", "/usr/bin/python3", QUALITY, ref, out, "--h", "%.9g" % h, "--samples", "20000", "--tetgen-timeout", "60"], capture_output=True, text=True, timeout=600)
    qj = json.loads(q.stdout)
    tet = qj.get("tetgen", {})
    frac = 1.0 - qj.get("frac_min_angle_lt30", 1.0)
    closed = bool(qj.get("topology", {}).get("closed_manifold"))
    ok = frac >= 0.995 and closed and bool(tet.get("accepted"))
    return dict(tris=qj.get("triangles", 0), ge30=frac, closed=closed, tetgen=bool(tet.get("accepted")),
                hd=qj.get("distance", {}).get("hausdorff_rel_diag"),
                tet_s=[tet.get("selfint_check", {}).get("seconds"), tet.get("pq1.4", {}).get("seconds")], ok=ok)
for f in [l.strip() for l in open(lst) if l.strip()]:
    s = man[f]; h = 0.025 * math.dist(s["bbox_min"], s["bbox_max"]); src = os.path.join(MODELS, f)
    ref = src
    if not src.lower().endswith(".stl"):
        ref = os.path.join(tmp, "ref.stl"); subprocess.run([base, "repair", src, "-o", ref, "--until", "weld"], capture_output=True)
    ob, on = os.path.join(tmp, "b.stl"), os.path.join(tmp, "n.stl")
    for p in (ob, on):
        if os.path.exists(p): os.remove(p)
    rb, tb = mesh(base, src, ob, h); rn, tn = mesh(new, src, on, h)
    row = dict(file=f, exit_base=rb, exit_new=rn, sec_base=round(tb, 2), sec_new=round(tn, 2))
    same = rb == 0 and rn == 0 and filecmp.cmp(ob, on, shallow=False)
    row["identical"] = same
    try:
        if same:
            row["base"] = row["new"] = None
        else:
            row["base"] = quality(src, ref, ob, h) if rb == 0 else None
            row["new"] = quality(src, ref, on, h) if rn == 0 else None
    except Exception as e:
        row["err"] = str(e)
    rows.append(row)
    b, n = row.get("base") or {}, row.get("new") or {}
    print("%-45s %s base %s %s %.4f hd %s %.1fs | new %s %s %.4f hd %s %.1fs %s" % (f, "SAME" if same else "DIFF", b.get("ok"), b.get("tris"), b.get("ge30", 0), b.get("hd"), tb, n.get("ok"), n.get("tris"), n.get("ge30", 0), n.get("hd"), tn, n.get("tet_s")), flush=True)
    json.dump(rows, open(outj, "w"), indent=1)
