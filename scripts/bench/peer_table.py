#!/usr/bin/python3
# peer_table.py OUTDIR: markdown tables of a peer_bench.sh run (per row: status, wall and CPU seconds, triangles,
# angles, radius ratio, Hausdorff, closedness, TetGen; then ours / Gmsh and ours / Netgen in wall and CPU time).
import json, glob, os, re, sys
os.chdir(sys.argv[1] if len(sys.argv) > 1 else ".")
rows = []
def timeinfo(p):
    try: s = open(p).read()
    except Exception: return None, None
    u = float(re.search(r"User time \(seconds\): ([\d.]+)", s).group(1)); sy = float(re.search(r"System time \(seconds\): ([\d.]+)", s).group(1))
    w = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", s).group(1).split(':')
    wall = sum(float(x) * 60 ** i for i, x in enumerate(reversed(w)))
    return wall, u + sy
order = ['plate_holes_h4','plate_holes_h2','fandisk.obj_h0.1','fandisk.obj_h0.05','flange.stl_h0.001','flange.stl_h0.0005','20mm-xyz-cube_h0.5','20mm-xyz-cube_h0.25','gearwheel.bin_h1','gearwheel.bin_h0.5','block-exact-bad_h0.2','block-exact-bad_h0.1','featuretype_h0.1','featuretype_h0.05','teapot_h2','teapot_h1','40922_h4','40922_h2']
print('| model, h | tool | status | wall s | CPU s | triangles | min angle | < 30° % | RR mean | Hausdorff % diag | closed | TetGen -d / -pq1.4 |')
print('|---|---|---|---|---|---|---|---|---|---|---|---|')
ratios = []
for d in order:
    cpu = {}; wall = {}
    for t in ['gmsh', 'netgen', 'ours']:
        run = open('%s/%s.run' % (d, t)).read() if os.path.exists('%s/%s.run' % (d, t)) else ''
        st = re.search(r"status=(.*)", run); st = st.group(1) if st else '?'
        w, c = timeinfo('%s/%s.time' % (d, t))
        try: r = json.load(open('%s/%s.json' % (d, t)))
        except Exception: r = None
        if r is None or not st.startswith('ok'):
            print('| %s | %s | %s | %s | %s | – | – | – | – | – | – | – |' % (d, t, st[:60], '%.1f' % w if w else '–', '%.1f' % c if c else '–')); continue
        cpu[t] = c; wall[t] = w
        ma = r['min_angle_deg']; rr = r['radius_ratio']; topo = r['topology']; tg = r.get('tetgen', {})
        sc = tg.get('selfint_check', {}); pq = tg.get('pq1.4', {})
        tgs = '%s / %s' % (sc.get('intersecting_pairs') if sc.get('rc') != 'timeout' else 'timeout', 'ok' if pq.get('ok') else ('timeout' if pq.get('rc') == 'timeout' else 'FAIL'))
        closed = 'yes' if topo['boundary_edges'] == 0 and topo['nonmanifold_edges'] == 0 else 'no (%d/%d)' % (topo['boundary_edges'], topo['nonmanifold_edges'])
        print('| %s | %s | ok | %.1f | %.1f | %d | %.1f° | %.2f | %.3f | %.4f | %s | %s |' % (d, t, w, c, r['triangles'], ma['min'], 100 * r['frac_min_angle_lt30'], rr['mean'], 100 * r['distance']['hausdorff_rel_diag'], closed, tgs))
    ratios.append((d, cpu, wall))
print()
print('| model, h | ours/Gmsh wall | ours/Netgen wall | ours/Gmsh CPU | ours/Netgen CPU |')
print('|---|---|---|---|---|')
for d, cpu, wall in ratios:
    f = lambda a, b: ('%.3f' % (a[b[0]] / a[b[1]])) if b[0] in a and b[1] in a and a[b[1]] > 0 else '–'
    print('| %s | %s | %s | %s | %s |' % (d, f(wall, ('ours', 'gmsh')), f(wall, ('ours', 'netgen')), f(cpu, ('ours', 'gmsh')), f(cpu, ('ours', 'netgen'))))
