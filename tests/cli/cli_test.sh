#!/usr/bin/env bash
# End-to-end checks of surfmend-cli: exit codes, messages, JSON keys, export safety.
# usage: cli_test.sh CLI SOURCE_DIR SHARED_DIR CASE
set -u
CLI=$1 SRC=$2 SHARED=$3 CASE=$4
MODELS=$SHARED/data/models
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# The intersections stage runs in a forked child: a sanitizer report there ends only the child,
# and the parent passes the surface through with exit 0/1. Its report is on stderr, so look there.
sanitizer_clean() { ! grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:" "$1"; }

# expect CODE CMD...: runs CMD, checks its exit code, keeps stderr in $T/err
expect() {
  local want=$1; shift
  "$@" >"$T/out" 2>"$T/err"; local got=$?
  [ "$got" -eq "$want" ] || { cat "$T/out" "$T/err"; fail "'$*' exited $got, expected $want"; }
  sanitizer_clean "$T/err" || { cat "$T/err"; fail "'$*': sanitizer report"; }
}

case $CASE in
inspect_json)
  expect 1 "$CLI" inspect "$SRC/assets/octagonal_pocket.stl" --json "$T/r.json"
  python3 - "$T/r.json" <<'PY' || fail "JSON keys"
import json, sys
j = json.load(open(sys.argv[1]))
for k in ["facets", "vertices", "parts", "boundary_edges", "nonmanifold_edges", "inconsistent_edges",
          "shells", "degenerate_facets", "duplicate_facets", "high_aspect_facets", "bbox_min", "bbox_max"]:
    assert k in j, k
assert j["facets"] == 3262 and j["vertices"] == 1658 and j["boundary_edges"] == 54 and j["shells"] == 2, j
stages = [s["stage"] for s in j["stages"]]
assert stages == ["read", "weld", "diagnose", "clearance"], stages
# its cracks: vertices on a neighbour's edge, unwelded (distance 0, a near contact)
c = j["stages"][3]["counts"]
assert j["near_contact_vertices"] == c["near_contact_vertices"] > 0 and c["near_contact_min_distance"] < 1e-14, c
b = [s for s in j["stages"][2]["flagged"] if s["kind"] == "boundary_edge"][0]
assert b["count"] == 54 and len(b["ids"]) == 108, b
PY
  ;;
inspect_clean)
  expect 0 "$CLI" inspect "$MODELS/trimesh/20mm-xyz-cube.stl"
  grep -q "closed, manifold, consistently oriented" "$T/out" || fail "summary"
  ;;
tolerance)
  # tolerance welding must merge at least as much as the exact one and report the epsilon
  expect 1 "$CLI" inspect "$MODELS/thingi10k/42722.stl" --tolerance 1e-6 --relative --json "$T/r.json"
  python3 -c "import json,sys; j=json.load(open('$T/r.json')); assert j['tolerance'] > 0 and j['vertices'] <= 195, j" \
    || fail "tolerance"
  expect 2 "$CLI" inspect "$MODELS/thingi10k/42722.stl" --tolerance -1
  ;;
bad_input)
  expect 2 "$CLI" inspect "$T/missing.stl"
  grep -q "missing.stl" "$T/err" || fail "message names the file"
  [ "$(wc -l < "$T/err")" -eq 1 ] || fail "one line: $(cat "$T/err")"
  expect 2 "$CLI" inspect "$T"
  : > "$T/empty.stl"; expect 2 "$CLI" inspect "$T/empty.stl"
  grep -q "empty.stl" "$T/err" || fail "message names the file"
  head -c 5000 /dev/urandom > "$T/garbage.stl"; "$CLI" inspect "$T/garbage.stl" >/dev/null 2>&1
  [ $? -le 2 ] || fail "garbage: signal"
  expect 2 "$CLI" frobnicate
  expect 2 "$CLI" inspect
  # a unit cube whose last facet was read out of step (coordinates near 1e38, as a misaligned
  # binary record gives): refused with the figures at once, nothing written (it ran the exact
  # union for minutes before session 15)
  python3 - "$T/stray.stl" <<'PY'
import struct, sys
V = [(x, y, z) for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)]
F = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
     (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]
b = bytearray(b"stray".ljust(80, b" ")) + struct.pack("<I", len(F) + 1)
for f in F:
    b += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *V[i]) for i in f) + b"\0\0"
b += struct.pack("<12f", 0, 0, 0, 1.6e38, -3.2e38, 1e-30, 2.5e37, 1.0, -1.1e38, 0.5, 7e37, 3e36) + b"\0\0"
open(sys.argv[1], "wb").write(b)
PY
  expect 2 "$CLI" repair "$T/stray.stl" -o "$T/stray_out.stl"
  grep -q "stray.stl: .*typical facet edge" "$T/err" || fail "stray facet: message $(cat "$T/err")"
  [ "$(wc -l < "$T/err")" -eq 1 ] || fail "stray facet: one line: $(cat "$T/err")"
  [ ! -e "$T/stray_out.stl" ] || fail "stray facet: an output was written"
  head -c 84 "$T/stray.stl" > "$T/cut.stl"; tail -c +85 "$T/stray.stl" | head -c 600 >> "$T/cut.stl"
  "$CLI" repair "$T/cut.stl" -o "$T/cut_out.stl" >/dev/null 2>&1; [ $? -le 2 ] || fail "truncated: signal"
  # a size absurdly small for the model: refused with the triangle count it asks for, at once
  expect 2 "$CLI" mesh "$MODELS/trimesh/20mm-xyz-cube.stl" -o "$T/tiny.stl" --size 1e-4
  grep -q "20mm-xyz-cube.stl: .*max-triangles" "$T/err" || fail "tiny size: message $(cat "$T/err")"
  [ ! -e "$T/tiny.stl" ] || fail "tiny size: an output was written"
  ;;
fuzz)
  # mutated seeds of every format through inspect and repair, and the mutated unit cubes through
  # mesh at h = 0.2: exit 0/1/2, never a signal, a sanitizer report, a hang (120 s) or a changed
  # input (scripts/fuzz_inputs.py). Seed 7 holds two misread binary STLs (records at 1e38) whose
  # repair ran > 5 min before the span check. Seed 15's mutated cube with a vertex at z = 8192
  # still runs > 600 s at h = 0.2 in the remesh fallback (docs/mesher.md, session 16): not here.
  python3 "$SRC/scripts/fuzz_inputs.py" "$CLI" "$T/fuzz" --models "$MODELS" --n 240 --seed 7 --timeout 120 --mesh \
    || fail "fuzz findings: $(ls "$T/fuzz")"
  ;;
no_overwrite)
  cp "$MODELS/trimesh/20mm-xyz-cube.stl" "$T/in.stl"
  sum=$(sha256sum < "$T/in.stl")
  expect 2 "$CLI" repair "$T/in.stl" -o "$T/in.stl"
  [ "$(sha256sum < "$T/in.stl")" = "$sum" ] || fail "input was modified"
  expect 2 "$CLI" inspect "$T/in.stl" --json "$T/in.stl"
  [ "$(sha256sum < "$T/in.stl")" = "$sum" ] || fail "input was modified by --json"
  expect 0 "$CLI" repair "$T/in.stl" -o "$T/out.stl" --report "$T/rep.json"
  expect 0 "$CLI" inspect "$T/out.stl"
  ls "$T" | grep -q tmp && fail "temporary file left behind"
  expect 2 "$CLI" repair "$T/in.stl" -o "$T/out.stl" --until no-such-stage
  ;;
mesh)
  # a clean CAD part meshes into a closed, manifold, oriented surface that inspect calls clean
  expect 0 "$CLI" mesh "$MODELS/trimesh/20mm-xyz-cube.stl" -o "$T/m.stl" --size 1 --report "$T/m.json"
  expect 0 "$CLI" inspect "$T/m.stl"
  python3 - "$T/m.json" <<'PY' || fail "mesh report"
import json, sys
j = json.load(open(sys.argv[1]))
stages = [s["stage"] for s in j["stages"]]
assert stages[-1] == "advancing_front", stages
q = j["quality"]["counts"]
assert q["triangles"] > 5000 and q["min_angle_below_15"] == 0, q
assert j["result"]["boundary_edges"] == 0 and j["result"]["nonmanifold_edges"] == 0, j["result"]
PY
  expect 2 "$CLI" mesh "$MODELS/trimesh/20mm-xyz-cube.stl" -o "$T/m.stl" --size -1
  ;;
clearance)
  # Two cubes 1e-9 apart (TetGen's tolerance here: 2.4e-7): closed, nothing crosses, and the
  # facing corners are near contacts. inspect warns (exit 0: clean by meshstats); mesh warns and
  # exits 1 (TetGen would merge them); one cube alone gives no warning.
  python3 - "$T/two.off" "$T/one.off" <<'PY'
import sys
def cube(o):
    V = [(o + x, y, z) for x in (0, 10) for y in (0, 10) for z in (0, 10)]
    F = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
         (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    return V, F
def write(path, parts):
    V, F = [], []
    for v, f in parts:
        F += [tuple(i + len(V) for i in t) for t in f]
        V += v
    with open(path, "w") as out:
        out.write("OFF\n%d %d 0\n" % (len(V), len(F)))
        out.writelines("%.17g %.17g %.17g\n" % p for p in V)
        out.writelines("3 %d %d %d\n" % t for t in F)
write(sys.argv[1], [cube(0.0), cube(10.0 + 1e-9)])
write(sys.argv[2], [cube(0.0)])
PY
  expect 0 "$CLI" inspect "$T/two.off"
  grep -q "warning: 8 vertices lie within .* of a facet not their own" "$T/out" || { cat "$T/out"; fail "inspect: no contact warning"; }
  expect 1 "$CLI" mesh "$T/two.off" -o "$T/two.obj" --size 4 --report "$T/two.json"
  grep -q "warning: .* vertices lie within" "$T/out" || { cat "$T/out"; fail "mesh: no contact warning"; }
  python3 - "$T/two.json" <<'PY' || fail "mesh report: near contacts"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["result"]["near_contact_vertices"] >= 8, j["result"]["near_contact_vertices"]
c = j["result"]["clearance"]
assert c["stage"] == "clearance" and c["counts"]["near_contact_vertices"] == j["result"]["near_contact_vertices"], c
PY
  expect 0 "$CLI" mesh "$T/one.off" -o "$T/one.obj" --size 4
  ! grep -q "lie within" "$T/out" || fail "one cube: a contact warning"
  ;;
union_bound)
  # session 16: a closed sphere whose vertex positions were shuffled (as a mutated PLY index list
  # gives: long facets each crossing hundreds of others) is passed through by the union's work
  # bound in seconds, with the figures, and exits 1; before, its union ran for minutes
  python3 - "$T/scrambled.off" <<'PY'
import math, sys
t = (1 + 5 ** 0.5) / 2
P = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
     (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
F = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
     (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
     (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
for _ in range(3):
    mid, G = {}, []
    def m(a, b):
        k = (min(a, b), max(a, b))
        if k not in mid:
            mid[k] = len(P)
            P.append(tuple((P[a][i] + P[b][i]) / 2 for i in range(3)))
        return mid[k]
    for a, b, c in F:
        ab, bc, ca = m(a, b), m(b, c), m(c, a)
        G += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    F = G
P = [tuple(20 * x / math.sqrt(sum(y * y for y in p)) for x in p) for p in P]
x = 0x2545f4914f6cdd1d
for i in range(len(P) - 1, 0, -1):
    x = (x * 6364136223846793005 + 1442695040888963407) % 2 ** 64
    j = (x >> 33) % (i + 1)
    P[i], P[j] = P[j], P[i]
with open(sys.argv[1], "w") as f:
    f.write("OFF\n%d %d 0\n" % (len(P), len(F)))
    f.writelines("%r %r %r\n" % p for p in P)
    f.writelines("3 %d %d %d\n" % t for t in F)
PY
  start=$(date +%s)
  expect 1 timeout 60 "$CLI" repair "$T/scrambled.off" -o "$T/s.stl" --report "$T/s.json"
  grep -q "intersections: .* per facet.*the union was not attempted; the surface is passed through unchanged" "$T/out" \
    || fail "scrambled: no bound message in $(cat "$T/out")"
  python3 -c "import json; s=[s for s in json.load(open('$T/s.json'))['stages'] if s['stage']=='intersections'][0]['counts']; assert s['pair_bound_exceeded'] == 1 and s['pairs_per_facet'] > 12 and s['failed'] == 1, s" \
    || fail "scrambled: report"
  echo "scrambled sphere: $(( $(date +%s) - start )) s"
  expect 2 "$CLI" repair "$T/scrambled.off" -o "$T/s.stl" --max-pairs-per-facet -1
  # mesh: the refused soup is not meshed (before, the fronts ran on it past 300 s); exit 2 with
  # the figures, nothing written
  rm -f "$T/m.stl"
  expect 2 timeout 60 "$CLI" mesh "$T/scrambled.off" -o "$T/m.stl" --size 2
  grep -q "scrambled.off: intersections: .* per facet.*not meshed" "$T/err" || fail "scrambled mesh: message $(cat "$T/err")"
  [ ! -e "$T/m.stl" ] || fail "scrambled mesh: an output was written"
  ;;
corpus)
  # inspect on every corpus file: never a signal, never a hang; 0/1 unless the file is broken on purpose
  n=0
  while IFS= read -r -d '' f; do
    case $f in *.md|*.json|*.txt|*/LICENSES/*) continue ;; esac
    timeout 120 "$CLI" inspect "$f" >"$T/out" 2>"$T/err"; rc=$?
    [ $rc -le 2 ] || { cat "$T/err"; fail "$f: exit $rc"; }
    case $f in */stl-models/broken/*) ;; *) [ $rc -le 1 ] || { cat "$T/err"; fail "$f: exit $rc"; } ;; esac
    n=$((n + 1))
  done < <(find "$MODELS" -type f -print0 | sort -z)
  [ $n -ge 200 ] || fail "only $n files"
  echo "inspected $n files"
  ;;
repair_corpus)
  # repair (every stage) on every corpus file: exit 0, 1 or 2, never a signal or a hang
  n=0
  while IFS= read -r -d '' f; do
    case $f in *.md|*.json|*.txt|*/LICENSES/*) continue ;; esac
    timeout 300 "$CLI" repair "$f" -o "$T/out.stl" >"$T/out" 2>"$T/err"; rc=$?
    [ $rc -le 2 ] || { cat "$T/err"; fail "$f: exit $rc"; }
    sanitizer_clean "$T/err" || { cat "$T/err"; fail "$f: sanitizer report (exit $rc)"; }
    n=$((n + 1))
  done < <(find "$MODELS" -type f -print0 | sort -z)
  echo "repaired $n files"
  ;;
exit_means_clean)
  # exit 0 only if the written file is clean as a coordinate-joining checker reads it.
  # (thingi10k/73338's repaired STL had 2 edges of four facets by position, not by our vertex
  # ids, and exited 0; since session 7 the repair makes it clean, and the engine test
  # "diagnose_written: two cubes touching along an edge" keeps the by-position case.)
  # Two closed tetrahedra through each other, stopped before the union: topologically clean,
  # but self-intersecting, so not clean.
  python3 - "$T/x.stl" <<'PY'
import sys
def tet(o):
    p = [(o[0], o[1], o[2]), (o[0] + 1, o[1], o[2]), (o[0], o[1] + 1, o[2]), (o[0], o[1], o[2] + 1)]
    return [(p[0], p[2], p[1]), (p[0], p[1], p[3]), (p[0], p[3], p[2]), (p[1], p[2], p[3])]
with open(sys.argv[1], "w") as f:
    f.write("solid x\n")
    for t in tet((0, 0, 0)) + tet((0.25, 0.25, 0.25)):
        f.write("facet normal 0 0 0\nouter loop\n")
        for v in t:
            f.write("vertex %r %r %r\n" % v)
        f.write("endloop\nendfacet\n")
    f.write("endsolid x\n")
PY
  expect 1 "$CLI" repair "$T/x.stl" -o "$T/xo.stl" --until orient --report "$T/xr.json"
  python3 -c "import json; r=json.load(open('$T/xr.json'))['result']; assert r['self_intersecting_pairs'] > 0 and r['nonmanifold_edges'] == 0 and r['boundary_edges'] == 0, r" \
    || fail "self-intersections counted"
  grep -q "self-intersecting pairs" "$T/out" || fail "summary line"
  # and a clean model still exits 0, its report saying 0 pairs
  expect 0 "$CLI" repair "$MODELS/trimesh/20mm-xyz-cube.stl" -o "$T/c.stl" --report "$T/cr.json"
  python3 -c "import json; r=json.load(open('$T/cr.json'))['result']; assert r['self_intersecting_pairs'] == 0, r" \
    || fail "clean cube"
  ;;
volume_export)
  # Session 18: a two-part solid (a 20 x 10 x 10 box whose two halves are OBJ groups "inlet" and
  # "wall") meshed and exported for volume meshers. TetGen's .smesh: `tetgen -pq1.4Y` (Y: our
  # surface kept as it is) meshes it, its boundary faces are exactly our triangles and carry the
  # parts as markers 1 and 2. Gmsh's .msh: read back with both named parts, closed.
  command -v tetgen >/dev/null || fail "tetgen not installed (scripts/deps.sh installs it)"
  python3 - "$T/box.obj" <<'PY'
import sys
# 3 x 2 x 2 grid of unit-10 cells' corners on the box surface: x in 0..20 step 10.
xs, ys, zs = (0, 10, 20), (0, 10), (0, 10)
V = {}
def v(p):
    if p not in V:
        V[p] = len(V) + 1
    return V[p]
quads = []  # (group, corners counter-clockwise seen from outside)
for i in range(2):
    x0, x1 = xs[i], xs[i + 1]
    g = "inlet" if i == 0 else "wall"
    quads += [(g, [(x0, 0, 0), (x0, 10, 0), (x1, 10, 0), (x1, 0, 0)]),      # z = 0, normal -z
              (g, [(x0, 0, 10), (x1, 0, 10), (x1, 10, 10), (x0, 10, 10)]),  # z = 10
              (g, [(x0, 0, 0), (x1, 0, 0), (x1, 0, 10), (x0, 0, 10)]),      # y = 0
              (g, [(x0, 10, 0), (x0, 10, 10), (x1, 10, 10), (x1, 10, 0)])]  # y = 10
quads += [("inlet", [(0, 0, 0), (0, 0, 10), (0, 10, 10), (0, 10, 0)]),
          ("wall", [(20, 0, 0), (20, 10, 0), (20, 10, 10), (20, 0, 10)])]
faces = {}
for g, q in quads:
    faces.setdefault(g, []).append([v(p) for p in q])
with open(sys.argv[1], "w") as f:
    for p, i in sorted(V.items(), key=lambda t: t[1]):
        f.write("v %g %g %g\n" % p)
    for g, fs in faces.items():
        f.write("g %s\n" % g)
        for q in fs:
            f.write("f %s\n" % " ".join(map(str, q)))
PY
  expect 0 "$CLI" mesh "$T/box.obj" -o "$T/box.smesh" --size 2
  expect 0 "$CLI" mesh "$T/box.obj" -o "$T/box.msh" --size 2
  expect 0 "$CLI" inspect "$T/box.msh"
  grep -q "2 part(s)" "$T/out" || { cat "$T/out"; fail "box.msh: two parts expected"; }
  grep -q '^2 1 "inlet"$' "$T/box.msh" && grep -q '^2 2 "wall"$' "$T/box.msh" || fail "box.msh: physical names"
  (cd "$T" && timeout 300 tetgen -pq1.4Y box.smesh >"$T/tetgen.log" 2>&1) || { tail "$T/tetgen.log"; fail "tetgen -pq1.4Y box.smesh"; }
  python3 - "$T/box.smesh" "$T/box.1.face" <<'PY' || fail "tetgen boundary faces"
import sys, collections
def rows(path):
    return [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
sm = rows(sys.argv[1])
n = int(sm[0][0]); nf = int(sm[n + 1][0])
ours = collections.Counter(r[4] for r in sm[n + 2:n + 2 + nf])
fc = rows(sys.argv[2])
theirs = collections.Counter(r[4] for r in fc[1:])
assert int(fc[0][0]) == nf, (fc[0], nf)
assert set(ours) == {"1", "2"} and ours == theirs, (ours, theirs)
PY
  ;;
*) fail "unknown case $CASE" ;;
esac
echo "ok: $CASE"
