#!/bin/bash
# peer_bench.sh CLI OUTDIR: the issue-#5 peer table of session 10 — ../shared/bench/run_bench.sh (Gmsh and Netgen,
# quality.py) on 9 models at two sizes each, ours = CLI mesh {in} -o {out} --size {h}; then
# peer_table.py OUTDIR prints the markdown tables (wall and CPU ratios). Takes ~30 min on 2 cores.
set -u
CLI=$(readlink -f "$1"); OUT=$(mkdir -p "$2" && cd "$2" && pwd)
HERE=$(cd "$(dirname "$0")" && pwd); SHARED=$(cd "$HERE/../../../shared" && pwd); M=$SHARED/data/models
for spec in "trimesh/plate_holes.STL 4 2" "common3d/fandisk.obj.stl 0.1 0.05" "openfoam/flange.stl.stl 0.001 0.0005" \
            "trimesh/20mm-xyz-cube.stl 0.5 0.25" "stl-models/objects/gearwheel.bin.stl 1 0.5" \
            "admesh/block-exact-bad.stl 0.2 0.1" "trimesh/featuretype.STL 0.1 0.05" "trimesh/teapot.stl 2 1" "thingi10k/40922.stl 4 2"; do
  set -- $spec; f=$1; shift
  for h in "$@"; do
    b=$(basename "$f"); echo "=== $f h=$h load $(cut -d' ' -f1 /proc/loadavg) $(date +%T)"
    OUTDIR=$OUT/${b%.*}_h$h TIMEOUT=600 TETGEN_TIMEOUT=120 TOOLS="gmsh netgen" \
      bash "$SHARED/bench/run_bench.sh" "$M/$f" "$h" "ours=$CLI mesh {in} -o {out} --size {h}"
  done
done
/usr/bin/python3 "$HERE/peer_table.py" "$OUT"
