#!/usr/bin/python3
"""fuzz_inputs.py CLI OUTDIR [--n N] [--seed S] [--timeout T] [--mesh] [--models DIR]

Bad-input campaign for the readers and the pipeline: writes N mutated copies of small seeds of
every format the CLI reads (ASCII and binary STL, OBJ, OFF, ASCII and binary PLY, DXF 3DFACE,
3MF; from the corpus where it has one, generated otherwise) and runs `CLI inspect` and
`CLI repair` on each (and, with --mesh, `CLI mesh --size 0.2` on the mutated unit cubes). Mutations: truncation, byte flips, a number
replaced by nan / inf / 1e400 / a huge count, a header count changed, a chunk duplicated,
an empty file. A finding is an exit status outside {0, 1, 2}, a signal, a sanitizer report on
stderr, an input file changed, or the time limit: each is kept in OUTDIR with its command.
Build the CLI with -fsanitize=address,undefined (build-asan) to catch memory errors.
Prints one line per finding and a summary; exit status 1 if anything was found."""
import argparse, hashlib, os, random, re, shutil, struct, subprocess, sys, zipfile, io

HERE = os.path.dirname(os.path.abspath(__file__))
MODELS = os.path.abspath(os.path.join(HERE, "..", "..", "shared", "data", "models"))


def gen_seeds():
    """Small well-formed models of each format (a unit cube, 12 facets)."""
    V = [(x, y, z) for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)]
    F = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
         (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]
    s = {}
    a = ["solid cube"]
    for f in F:
        a.append(" facet normal 0 0 0\n  outer loop")
        a += ["   vertex %g %g %g" % V[i] for i in f]
        a.append("  endloop\n endfacet")
    a.append("endsolid cube\nsolid second\n facet normal 0 0 1\n  outer loop\n   vertex 2 0 0\n"
             "   vertex 3 0 0\n   vertex 2 1 0\n  endloop\n endfacet\nendsolid second\n")
    s["cube_ascii.stl"] = "\n".join(a).encode()
    b = bytearray(b"binary cube".ljust(80, b" ")) + struct.pack("<I", len(F))
    for f in F:
        b += struct.pack("<3f", 0, 0, 0)
        for i in f:
            b += struct.pack("<3f", *V[i])
        b += b"\0\0"
    s["cube_binary.stl"] = bytes(b)
    s["cube.obj"] = ("o cube\n" + "".join("v %g %g %g\n" % v for v in V) + "vn 0 0 1\nvt 0 0\n" +
                     "".join("f %d/1/1 %d//1 %d\n" % tuple(i + 1 for i in f) for f in F)).encode()
    s["cube.off"] = ("OFF\n8 12 0\n" + "".join("%g %g %g\n" % v for v in V) +
                     "".join("3 %d %d %d\n" % f for f in F)).encode()
    hdr = "ply\nformat %s 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n" \
          "element face 12\nproperty list uchar int vertex_indices\nend_header\n"
    s["cube_ascii.ply"] = (hdr % "ascii" + "".join("%g %g %g\n" % v for v in V) +
                           "".join("3 %d %d %d\n" % f for f in F)).encode()
    pb = bytearray((hdr % "binary_little_endian").encode())
    for v in V:
        pb += struct.pack("<3f", *v)
    for f in F:
        pb += struct.pack("<B3i", 3, *f)
    s["cube_binary.ply"] = bytes(pb)
    d = ["0\nSECTION\n2\nENTITIES"]
    for f in F:
        p = [V[i] for i in f] + [V[f[2]]]
        d.append("0\n3DFACE\n8\nLAYER%d" % (f[0] % 2))
        for k, q in enumerate(p):
            d.append("%d\n%g\n%d\n%g\n%d\n%g" % (10 + k, q[0], 20 + k, q[1], 30 + k, q[2]))
    d.append("0\nENDSEC\n0\nEOF\n")
    s["cube.dxf"] = "\n".join(d).encode()
    # Gmsh MSH 2.2 (physical names, one quadrangle) and 4.1 (entities, two surface blocks).
    s["cube22.msh"] = ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n2 1 \"skin\"\n"
                       "$EndPhysicalNames\n$Nodes\n8\n" +
                       "".join("%d %g %g %g\n" % ((i + 1,) + v) for i, v in enumerate(V)) +
                       "$EndNodes\n$Elements\n11\n" +
                       "".join("%d 2 2 1 1 %d %d %d\n" % ((k + 1,) + tuple(i + 1 for i in f))
                               for k, f in enumerate(F[2:])) +
                       "11 3 2 1 1 1 3 4 2\n$EndElements\n").encode()
    blocks = [F[:6], F[6:]]
    m = ["$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 2 0\n"
         "1 0 0 0 1 1 1 0 0\n2 0 0 0 1 1 1 0 0\n$EndEntities\n$Nodes\n1 8 1 8\n2 1 0 8\n"]
    m += ["%d\n" % (i + 1) for i in range(8)] + ["%g %g %g\n" % v for v in V]
    m.append("$EndNodes\n$Elements\n2 12 1 12\n")
    for b, fs in enumerate(blocks):
        m.append("2 %d 2 %d\n" % (b + 1, len(fs)))
        m += ["%d %d %d %d\n" % ((6 * b + k + 1,) + tuple(i + 1 for i in f)) for k, f in enumerate(fs)]
    m.append("$EndElements\n")
    s["cube41.msh"] = "".join(m).encode()
    return s


def corpus_seeds(models):
    s = {}
    for rel in ("pymeshfix/planar_mesh.ply", "trimesh/pyramids.3mf", "trimesh/two_objects.obj",
                "trimesh/not_convex.obj", "admesh/block-exact-bad.stl", "prusa-slicer/shapes-helper_disk.stl"):
        p = os.path.join(models, rel)
        if os.path.exists(p) and os.path.getsize(p) < 200000:
            s[rel.replace("/", "_")] = open(p, "rb").read()
    return s


NUM = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")
BAD_NUMBERS = [b"nan", b"-nan", b"inf", b"-inf", b"1e400", b"-1e400", b"4294967295", b"99999999999",
               b"-1", b"0", b"1e-320", b"NaN", b"1.#QNAN", b"0x10"]


def mutate_zip(data, rng):
    """3MF: mutate the model XML inside the zip (or the zip itself)."""
    try:
        zin = zipfile.ZipFile(io.BytesIO(data))
    except zipfile.BadZipFile:
        return mutate_bytes(data, rng, False)
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            body = zin.read(info.filename)
            if info.filename.lower().endswith(".model"):
                body = mutate_bytes(body, rng, True)
            zout.writestr(info.filename, body)
    return out.getvalue()


def mutate_bytes(data, rng, text):
    b = bytearray(data)
    kind = rng.randrange(8 if text else 6)
    if not b:
        return bytes(b)
    if kind == 0:  # truncate
        return bytes(b[:rng.randrange(len(b))])
    if kind == 1:  # flip bytes
        for _ in range(rng.randint(1, 16)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    if kind == 2:  # duplicate or delete a chunk
        i = rng.randrange(len(b)); j = min(len(b), i + rng.randint(1, 400))
        return bytes(b[:i] + b[i:j] * rng.randint(0, 3) + b[j:])
    if kind == 3:  # binary STL/PLY count fields and floats
        if len(b) >= 84:
            pos = rng.choice([80, 84 + 12 * rng.randrange(4), rng.randrange(len(b) - 4)])
            pos = min(pos, len(b) - 4)
            val = rng.choice([0, 1, 0x7fffffff, 0xffffffff, 0x7fc00000, 0x7f800000, 0xff800000, 0x00000001])
            b[pos:pos + 4] = struct.pack("<I", val)
        return bytes(b)
    if kind == 4:  # empty or header only
        return bytes(b[:rng.choice([0, 1, 5, 80, 84])])
    if kind == 5:  # random garbage appended
        return bytes(b + bytes(rng.randrange(256) for _ in range(rng.randint(1, 300))))
    # text: numbers replaced
    ms = list(NUM.finditer(bytes(b)))
    if not ms:
        return bytes(b)
    out = bytes(b)
    for m in sorted(rng.sample(ms, min(len(ms), rng.randint(1, 6))), key=lambda m: -m.start()):
        out = out[:m.start()] + rng.choice(BAD_NUMBERS) + out[m.end():]
    if kind == 7:  # and a line dropped
        lines = out.split(b"\n")
        if len(lines) > 2:
            del lines[rng.randrange(len(lines))]
        out = b"\n".join(lines)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cli"); ap.add_argument("outdir")
    ap.add_argument("--n", type=int, default=300); ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=60.0); ap.add_argument("--mesh", action="store_true")
    ap.add_argument("--models", default=MODELS, help="the corpus (seeds from it where present)")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    os.makedirs(a.outdir, exist_ok=True)
    work = os.path.join(a.outdir, "work"); os.makedirs(work, exist_ok=True)
    seeds = gen_seeds(); seeds.update(corpus_seeds(a.models))
    names = sorted(seeds)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0:abort_on_error=0", UBSAN_OPTIONS="print_stacktrace=1")
    findings = 0; runs = 0; by_rc = {}
    for i in range(a.n):
        name = names[i % len(names)]
        data = seeds[name]
        mutated = mutate_zip(data, rng) if name.lower().endswith(".3mf") else \
            mutate_bytes(data, rng, not name.endswith("binary.stl") and not name.endswith("binary.ply"))
        ext = os.path.splitext(name)[1]
        src = os.path.join(work, "in%04d%s" % (i, ext))
        open(src, "wb").write(mutated)
        digest = hashlib.sha256(mutated).hexdigest()
        cmds = [["inspect", src], ["repair", src, "-o", os.path.join(work, "out.stl")]]
        if a.mesh and name.startswith("cube"):  # unit-size seeds: --size 0.2 is a real job
            cmds.append(["mesh", src, "-o", os.path.join(work, "mesh.stl"), "--size", "0.2"])
        for c in cmds:
            runs += 1
            why = None
            try:
                r = subprocess.run([a.cli] + c, capture_output=True, timeout=a.timeout, env=env)
                rc, err = r.returncode, r.stderr.decode("utf-8", "replace")
                by_rc[rc] = by_rc.get(rc, 0) + 1
                if rc not in (0, 1, 2):
                    why = "exit %d" % rc
                elif "runtime error" in err or "AddressSanitizer" in err or "LeakSanitizer" in err:
                    why = "sanitizer report"
                elif rc == 2 and not err.strip():
                    why = "exit 2 without a message"
            except subprocess.TimeoutExpired:
                why = "timeout %.0f s" % a.timeout; err = ""
            if hashlib.sha256(open(src, "rb").read()).hexdigest() != digest:
                why = (why + ", " if why else "") + "input changed"
            if why:
                findings += 1
                keep = os.path.join(a.outdir, "finding%04d_%s%s" % (i, c[0], ext))
                shutil.copy(src, keep)
                open(keep + ".txt", "w").write("%s\n%s %s\n\n%s" % (why, a.cli, " ".join(c), err[-4000:]))
                print("FINDING %s: %s %s (seed %s)" % (why, c[0], keep, name), flush=True)
        os.remove(src)
    print("%d inputs, %d runs, exit codes %s, %d findings" % (a.n, runs, dict(sorted(by_rc.items())), findings))
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
