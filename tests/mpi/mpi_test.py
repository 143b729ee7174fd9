#!/usr/bin/python3
"""End-to-end checks of rigidsweep-mpi (docs/MPI.md; run by ctest, see CMakeLists.txt here: each
case is the ctest entry mpi.mpi_test.<case>, label mpi).

    mpi_test.py --mpi PATH/TO/rigidsweep-mpi --cli PATH/TO/rigidsweep --examples DIR CASE
    mpi_test.py --list

same_<example>: mpirun -np 1, 2 and 4 (oversubscribed) on examples/cad/<example>.step with
--gather: the files are byte for byte the same whatever the number of ranks; the mesh is serial
`rigidsweep sweep`'s after mapping (the same node coordinates to 1e-12 as a set, the same hexes as
sets of corner coordinates, the same physical groups with the same elements); Gmsh's reader,
meshio and `rigidsweep quality` read it; the report names a rank for every volume and merges every
rank's figures. pieces_pin_array: without --gather, one piece per rank (.pvtu, partitioned .msh,
Nemesis .exo) that together are the gathered mesh; pieces_are_split: each rank's piece is the
gathered mesh's part at its global ids; report_pieces_equal_gather: the report merged from the
pieces is --gather's; fail_write_one_rank: a piece only rank 1 cannot rename leaves nothing
anywhere (exit 3). fail_<case>: a volume that cannot be swept, or a group that fails while it is
swept on a rank other than 0: the exit code and the message are serial's, printed once (by rank 0),
and nothing is written. threads_np2: --threads sets each rank's OpenMP count without changing the
file, and a bad count is refused; names_note_np2: rank 0's report says where the names came from,
as serial's does. An exit code of 77 is a skip (no mpirun).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

SKIP = 77
CASES = {}
NPS = (1, 2, 4)


def case(fn):
    CASES[fn.__name__] = fn
    return fn


class Failed(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Failed(what)


def mpirun(args, np, ctx):
    cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np), ctx.mpi] + args
    env = dict(os.environ)
    if "ASAN_OPTIONS" in env:
        # Under the asan preset: OpenMPI itself leaks at MPI_Finalize (its MCA components, unloaded
        # by then, so no suppression can name them); leaks are checked everywhere else.
        env["ASAN_OPTIONS"] += ":detect_leaks=0"
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=ctx.tmp, env=env)


def mesh_key(path):
    """Nodes (sorted), hexes as sets of corner coordinates, and per physical group its elements as
    sets of corner coordinates: what a renumbering cannot change."""
    import meshio
    import numpy as np
    m = meshio.read(path)
    pts = np.asarray(m.points, dtype=float)
    order = np.lexsort(pts.T[::-1])
    r = lambda p: tuple(round(float(x), 9) for x in p)
    hexes = []
    for block in m.cells:
        if block.type == "hexahedron":
            hexes += [frozenset(r(pts[v]) for v in cell) for cell in block.data]
    groups = {}
    for name, per_block in m.cell_sets.items():
        if name.startswith("gmsh:"):
            continue  # meshio's own bookkeeping, not a group
        items = []
        for b, ids in enumerate(per_block):
            if ids is None or len(ids) == 0:
                continue
            data = m.cells[b].data
            items += [frozenset(r(pts[v]) for v in data[i]) for i in ids]
        groups[name] = sorted(map(sorted, items))
    return pts[order], sorted(map(sorted, hexes)), groups


def gmsh_counts(path):
    out = subprocess.run([sys.executable, "-c", (
        "import gmsh, sys\n"
        "gmsh.initialize(); gmsh.option.setNumber('General.Terminal', 0)\n"
        f"gmsh.open({path!r})\n"
        "t, n = gmsh.model.mesh.getElementsByType(5)\n"
        "names = sorted(gmsh.model.getPhysicalName(d, g) for d, g in gmsh.model.getPhysicalGroups())\n"
        "print(len(t)); print(len(gmsh.model.mesh.getNodes()[0])); print('|'.join(names))\n"
        "gmsh.finalize()\n")], capture_output=True, text=True, timeout=120)
    check(out.returncode == 0, f"gmsh could not read {path}: {out.stderr[-500:]}")
    hexes, nodes, names = out.stdout.strip().split("\n")[-3:]
    return int(hexes), int(nodes), names.split("|")


def same_case(example):
    def run(ctx):
        import numpy as np
        step = os.path.join(ctx.examples, "cad", example + ".step")
        serial = os.path.join(ctx.tmp, "serial.msh")
        s = subprocess.run([ctx.cli, "sweep", step, "-o", serial, "-q"], capture_output=True, text=True, timeout=120)
        check(s.returncode == 0, f"serial sweep failed: {s.stderr}")
        blobs = {}
        for np_ in NPS:
            out, rep = f"np{np_}.msh", f"np{np_}.json"
            p = mpirun(["sweep", step, "-o", out, "--gather", "--report", rep, "-q"], np_, ctx)
            check(p.returncode == 0, f"-np {np_}: exit {p.returncode}: {p.stderr[-800:]}")
            blobs[np_] = open(os.path.join(ctx.tmp, out), "rb").read()
            j = json.load(open(os.path.join(ctx.tmp, rep)))["mpi"]
            check(j["ranks"] == np_, f"-np {np_}: report says {j['ranks']} ranks")
            check(len(j["per_rank"]) == np_, "one entry per rank")
            check(all(0 <= v["rank"] < np_ for v in j["volumes"]), f"-np {np_}: a volume without its rank")
            check(sum(r["hexes"] for r in j["per_rank"]) == sum(v["hexes"] for v in j["volumes"]),
                  "the ranks' hexes add up to the volumes'")
            check(j["stages"]["sweep"]["max"] <= j["stages"]["sweep"]["sum"] + 1e-12, "max <= sum")
            used = {g["rank"] for g in j["groups"]}
            check(len(used) == min(np_, len(j["groups"])), f"-np {np_}: groups on ranks {sorted(used)}")
        for np_ in NPS[1:]:
            check(blobs[np_] == blobs[1], f"-np {np_} wrote different bytes from -np 1")
        a = mesh_key(serial)
        b = mesh_key(os.path.join(ctx.tmp, "np4.msh"))
        check(a[0].shape == b[0].shape and float(np.max(np.abs(a[0] - b[0]))) <= 1e-12,
              "node coordinates differ from the serial sweep's")
        check(a[1] == b[1], "hexes (as corner coordinates) differ from the serial sweep's")
        check(a[2].keys() == b[2].keys(), f"groups differ: {set(a[2]) ^ set(b[2])}")
        for name in a[2]:
            check(a[2][name] == b[2][name], f"group {name} has other elements than in the serial sweep")
        hexes, nodes, names = gmsh_counts(os.path.join(ctx.tmp, "np4.msh"))
        check(hexes == len(b[1]) and nodes == len(b[0]), f"gmsh reads {hexes} hexes, {nodes} nodes")
        check(sorted(names) == sorted(b[2].keys()), "gmsh's physical names are meshio's cell sets")
        q = subprocess.run([ctx.cli, "quality", os.path.join(ctx.tmp, "np2.msh"), "--fail-on-inverted"],
                           capture_output=True, text=True, timeout=120)
        check(q.returncode == 0 and f"{hexes} hexes" in q.stdout, f"rigidsweep quality: {q.returncode} {q.stdout[:200]}")
    return run


for _ex in ("pin_array", "stacked", "rod_in_tube"):
    CASES[f"same_{_ex}"] = same_case(_ex)


@case
def same_hex20_np2(ctx):
    """Second-order hexes travel too (their mid nodes after every corner node): -np 2 writes
    serial's bytes."""
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    s = subprocess.run([ctx.cli, "sweep", step, "-o", os.path.join(ctx.tmp, "s.msh"), "--order", "2", "-q"],
                       capture_output=True, text=True, timeout=120)
    check(s.returncode == 0, s.stderr)
    p = mpirun(["sweep", step, "-o", "m.msh", "--gather", "--order", "2", "-q"], 2, ctx)
    check(p.returncode == 0, p.stderr[-800:])
    a, b = (open(os.path.join(ctx.tmp, f), "rb").read() for f in ("s.msh", "m.msh"))
    check(a == b, "-np 2 hex20 file differs from serial's")


@case
def same_no_cad_names_np2(ctx):
    """--no-cad-names (the STEP read without its labels) is bound for rigidsweep-mpi too: -np 2
    writes serial's bytes, with the volumes named volume_<tag>."""
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    s = subprocess.run([ctx.cli, "sweep", step, "-o", os.path.join(ctx.tmp, "s.msh"), "--no-cad-names", "-q"],
                       capture_output=True, text=True, timeout=120)
    check(s.returncode == 0, s.stderr)
    p = mpirun(["sweep", step, "-o", "m.msh", "--gather", "--no-cad-names", "--report", "m.json", "-q"], 2, ctx)
    check(p.returncode == 0, p.stderr[-800:])
    a, b = (open(os.path.join(ctx.tmp, f), "rb").read() for f in ("s.msh", "m.msh"))
    check(a == b, "-np 2 --no-cad-names file differs from serial's")
    names = [v["name"] for v in json.load(open(os.path.join(ctx.tmp, "m.json")))["mpi"]["volumes"]]
    check(names == [f"volume_{v}" for v in range(1, 13)], f"volume names {names}")


@case
def threads_np2(ctx):
    """--threads N (before the subcommand, as rigidsweep's) sets each rank's OpenMP threads: the
    report's per_rank threads and threads_from say so, and the file is the default's byte for byte;
    --threads 0 and --threads x are refused by rank 0 alone, exit 1, nothing written."""
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    blobs = {}
    for tag, pre in (("default", []), ("one", ["--threads", "1"]), ("two", ["--threads", "2"])):
        p = mpirun(pre + ["sweep", step, "-o", f"{tag}.msh", "--gather", "--report", f"{tag}.json", "-q"], 2, ctx)
        check(p.returncode == 0, f"{pre}: exit {p.returncode}: {p.stderr[-800:]}")
        blobs[tag] = open(os.path.join(ctx.tmp, f"{tag}.msh"), "rb").read()
        j = json.load(open(os.path.join(ctx.tmp, f"{tag}.json")))["mpi"]
        threads = [r["threads"] for r in j["per_rank"]]
        if pre:
            check(j["threads_from"] == "--threads", f"{pre}: threads_from {j['threads_from']!r}")
            check(threads == [int(pre[1])] * 2, f"{pre}: per-rank threads {threads}")
        else:
            check(j["threads_from"] != "--threads" and all(t >= 1 for t in threads), f"default: {j['threads_from']} {threads}")
    check(blobs["one"] == blobs["default"], "--threads 1 wrote different bytes from the default")
    check(blobs["two"] == blobs["default"], "--threads 2 wrote different bytes from the default")
    outdir = os.path.join(ctx.tmp, "out")
    os.makedirs(outdir)
    for bad in ("0", "x"):
        p = mpirun(["--threads", bad, "sweep", step, "-o", os.path.join(outdir, "m.msh"), "--gather"], 2, ctx)
        ours = [l for l in p.stderr.splitlines() if l.startswith("rigidsweep-mpi: error: ")]
        check(p.returncode == 1, f"--threads {bad}: exit {p.returncode}: {p.stderr[-500:]}")
        check(len(ours) == 1 and "--threads" in ours[0] and bad in ours[0], f"--threads {bad}: {ours}")
        check(os.listdir(outdir) == [], f"--threads {bad}: left {os.listdir(outdir)}")
    h = mpirun(["--help"], 1, ctx)
    check(h.returncode == 0 and "--threads" in h.stdout, f"--help: {h.returncode} {h.stdout[:300]}")


@case
def names_note_np2(ctx):
    """Rank 0's report has the serial sweep's notes on where the names came from: the product
    structure (rod_in_tube, --gather), Gmsh's labels and why (a copy with a layer assignment, in
    pieces)."""
    step = os.path.join(ctx.examples, "cad", "rod_in_tube.step")
    text = open(step).read()
    end = "ENDSEC;\nEND-ISO-10303-21;"
    check(end in text, "rod_in_tube.step does not end as expected")
    layered = os.path.join(ctx.tmp, "layered.step")
    with open(layered, "w") as f:
        f.write(text.replace(end, "#900 = PRESENTATION_LAYER_ASSIGNMENT('layer','',(#37));\n" + end))
    for src, out, extra, want in ((step, "g.msh", ["--gather"], "volume names: from the STEP file's product structure"),
                                  (layered, "p.pvtu", [], "volume names: from Gmsh's labels, not the product structure: ")):
        s = subprocess.run([ctx.cli, "sweep", src, "-o", os.path.join(ctx.tmp, "s.msh"), "--report",
                            os.path.join(ctx.tmp, "s.json"), "-q"], capture_output=True, text=True, timeout=120)
        check(s.returncode == 0, s.stderr)
        serial = json.load(open(os.path.join(ctx.tmp, "s.json")))["notes"]
        p = mpirun(["sweep", src, "-o", out, "--report", "m.json", "-q"] + extra, 2, ctx)
        check(p.returncode == 0, f"{out}: exit {p.returncode}: {p.stderr[-800:]}")
        notes = json.load(open(os.path.join(ctx.tmp, "m.json")))["notes"]
        check(notes[:1] == serial[:1] and notes[0].startswith(want), f"{out}: notes {notes}, serial's {serial}")


@case
def write_options_np2(ctx):
    """The writer's options travel: --binary with --gather is serial's binary file byte for byte;
    compressed appended .pvtu pieces and binary .msh pieces hold the same hexes as the gathered mesh
    (VTK's parallel reader, Gmsh merging the pieces); --msh-version 22 pieces are refused."""
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    s = subprocess.run([ctx.cli, "sweep", step, "-o", os.path.join(ctx.tmp, "s.msh"), "--binary", "-q"],
                       capture_output=True, text=True, timeout=120)
    check(s.returncode == 0, s.stderr)
    p = mpirun(["sweep", step, "-o", "m.msh", "--gather", "--binary", "-q"], 2, ctx)
    check(p.returncode == 0, p.stderr[-800:])
    a, b = (open(os.path.join(ctx.tmp, f), "rb").read() for f in ("s.msh", "m.msh"))
    check(a == b, "-np 2 --binary differs from serial's binary file")
    n_hexes = len(mesh_key(os.path.join(ctx.tmp, "s.msh"))[1])
    p = mpirun(["sweep", step, "-o", "c.pvtu", "--vtu-encoding", "appended", "--compress", "-q"], 2, ctx)
    check(p.returncode == 0, p.stderr[-800:])
    check(b"compressor=" in open(os.path.join(ctx.tmp, "c_0.vtu"), "rb").read(1 << 16), "piece 0 is not compressed")
    import vtk
    r = vtk.vtkXMLPUnstructuredGridReader()
    r.SetFileName(os.path.join(ctx.tmp, "c.pvtu"))
    r.Update()
    g = r.GetOutput()
    got = sum(1 for c in range(g.GetNumberOfCells()) if g.GetCellType(c) == 12)
    check(got == n_hexes, f"VTK reads {got} hexes from the compressed pieces, want {n_hexes}")
    p = mpirun(["sweep", step, "-o", "b.msh", "--binary", "-q"], 2, ctx)
    check(p.returncode == 0, p.stderr[-800:])
    code = ("import gmsh\ngmsh.initialize(); gmsh.option.setNumber('General.Terminal', 0)\n"
            + "".join(f"gmsh.merge({os.path.join(ctx.tmp, f'b_{k}.msh')!r})\n" for k in (1, 2))
            + "print(len(set(gmsh.model.mesh.getElementsByType(5)[0])))\ngmsh.finalize()\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    check(out.returncode == 0 and int(out.stdout.split()[-1]) == n_hexes, f"Gmsh on binary pieces: {out.stdout}{out.stderr[-300:]}")
    p = mpirun(["sweep", step, "-o", "v22.msh", "--msh-version", "22", "-q"], 2, ctx)
    check(p.returncode == 1 and "MSH 4.1" in p.stderr, f"--msh-version 22 pieces: exit {p.returncode} {p.stderr[-300:]}")
    check(not [f for f in os.listdir(ctx.tmp) if f.startswith("v22")], "MSH 2.2 pieces were written")


@case
def refused_without_gather(ctx):
    """Without --gather the output is one piece per rank: a format that has no pieces (.vtu) is
    refused before any work, naming the ones that do, and nothing is written."""
    outdir = os.path.join(ctx.tmp, "out")
    os.makedirs(outdir)
    p = mpirun(["sweep", os.path.join(ctx.examples, "cad", "stacked.step"), "-o", os.path.join(outdir, "m.vtu")], 2,
               ctx)
    check(p.returncode == 1, f"exit {p.returncode}")
    check("add --gather" in p.stderr and ".pvtu" in p.stderr, p.stderr[-500:])
    check(os.listdir(outdir) == [], f"left {os.listdir(outdir)}")


@case
def pieces_pin_array(ctx):
    """Without --gather: -o X.pvtu, X.msh, X.exo write one piece per rank (and the .pvtu master).
    Every piece holds the hexes of the groups its rank swept (the report's ranks); together they are
    the gathered mesh: the project's own reader of the .pvtu gives its quality and counts, VTK's
    parallel reader its points and hexes (as corner coordinates), Gmsh merging the .msh pieces and
    meshio reading each Nemesis piece its counts."""
    import numpy as np
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    for np_ in (2, 3):
        d = os.path.join(ctx.tmp, f"np{np_}")
        os.makedirs(d)
        p = mpirun(["sweep", step, "-o", os.path.join(d, "g.msh"), "--gather", "--report", os.path.join(d, "g.json"),
                    "-q"], np_, ctx)
        check(p.returncode == 0, p.stderr[-800:])
        for out in ("m.pvtu", "m.msh", "m.exo"):
            p = mpirun(["sweep", step, "-o", os.path.join(d, out), "-q"], np_, ctx)
            if out == "m.exo" and "Exodus" in p.stderr and p.returncode == 1:
                continue  # a build without Exodus
            check(p.returncode == 0, f"-np {np_} -o {out}: {p.stderr[-800:]}")
        files = sorted(os.listdir(d))
        want = {"g.msh", "g.json", "m.pvtu"} | {f"m_{r}.vtu" for r in range(np_)} | {
            f"m_{r + 1}.msh" for r in range(np_)}
        check(want <= set(files), f"-np {np_}: files {files}")
        check(not [f for f in files if f.startswith(".")], f"-np {np_}: a temporary is left: {files}")
        gathered = mesh_key(os.path.join(d, "g.msh"))
        n_nodes, n_hexes = len(gathered[0]), len(gathered[1])
        # The project's reader: the .pvtu is the gathered mesh.
        qa, qb = os.path.join(d, "qa.json"), os.path.join(d, "qb.json")
        for src, rep in ((os.path.join(d, "g.msh"), qa), (os.path.join(d, "m.pvtu"), qb)):
            q = subprocess.run([ctx.cli, "quality", src, "--report", rep, "-q"], capture_output=True, text=True,
                               timeout=120)
            check(q.returncode == 0, f"rigidsweep quality {src}: {q.stderr}")
        ja, jb = json.load(open(qa)), json.load(open(qb))
        for key in ("elements", "inverted_count"):
            check(ja[key] == jb[key], f"quality {key}: gathered {ja[key]}, pieces {jb[key]}")
        sa, sb = ja["metrics"]["scaled_jacobian"], jb["metrics"]["scaled_jacobian"]
        check(abs(sa["min"] - sb["min"]) <= 1e-12 and abs(sa["mean"] - sb["mean"]) <= 1e-12,
              f"scaled Jacobians: gathered {sa}, pieces {sb}")
        # VTK's own parallel reader.
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
        r = vtk.vtkXMLPUnstructuredGridReader()
        r.SetFileName(os.path.join(d, "m.pvtu"))
        r.Update()
        g = r.GetOutput()
        pts = vtk_to_numpy(g.GetPoints().GetData())
        rr = lambda x: tuple(round(float(v), 9) for v in x)
        hexes = []
        for c in range(g.GetNumberOfCells()):
            if g.GetCellType(c) == 12:
                ids = g.GetCell(c).GetPointIds()
                hexes.append(sorted(rr(pts[ids.GetId(k)]) for k in range(8)))
        check(len(pts) == n_nodes, f"VTK reads {len(pts)} points, the gathered mesh has {n_nodes}")
        check(sorted(hexes) == gathered[1], "VTK's hexes (as corner coordinates) are not the gathered mesh's")
        # Which rank swept which hexes: piece r holds exactly the hexes of the groups of rank r.
        rep = json.load(open(os.path.join(d, "g.json")))["mpi"]
        per_rank = {x["rank"]: 0 for x in rep["volumes"]}
        for v in rep["volumes"]:
            per_rank[v["rank"]] += v["hexes"]
        for rank in range(np_):
            pr = vtk.vtkXMLUnstructuredGridReader()
            pr.SetFileName(os.path.join(d, f"m_{rank}.vtu"))
            pr.Update()
            pg = pr.GetOutput()
            got = sum(1 for c in range(pg.GetNumberOfCells()) if pg.GetCellType(c) == 12)
            check(got == per_rank.get(rank, 0), f"piece {rank}: {got} hexes, its rank swept {per_rank.get(rank, 0)}")
        # Gmsh merging every .msh piece.
        code = ("import gmsh, sys\n"
                "gmsh.initialize(); gmsh.option.setNumber('General.Terminal', 0)\n"
                + "".join(f"gmsh.merge({os.path.join(d, f'm_{k + 1}.msh')!r})\n" for k in range(np_))
                + "print(len(set(gmsh.model.mesh.getElementsByType(5)[0])), len(set(gmsh.model.mesh.getNodes()[0])))\n"
                "gmsh.finalize()\n")
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
        check(out.returncode == 0, out.stderr[-500:])
        gh, gn = map(int, out.stdout.split()[-2:])
        check(gh >= n_hexes and gn >= n_nodes, f"Gmsh merges {gh} hexes and {gn} nodes of {n_hexes}, {n_nodes}")
        check(gh == n_hexes, f"Gmsh's merged pieces hold {gh} hexes, the gathered mesh {n_hexes}")
        # meshio on each Nemesis piece.
        exo = sorted(f for f in files if f.startswith("m.exo."))
        if exo:
            import meshio
            check(len(exo) == np_, f"{len(exo)} Nemesis pieces for {np_} ranks: {exo}")
            total = sum(sum(len(c.data) for c in meshio.read(os.path.join(d, f), file_format="exodus").cells
                            if c.type == "hexahedron") for f in exo)
            check(total == n_hexes, f"the Nemesis pieces hold {total} hexes, the gathered mesh {n_hexes}")
            nemesis_tables_are_sums(d, exo)


def nemesis_tables_are_sums(d, pieces):
    """Every piece's global block / node-set / side-set tables hold what the pieces together hold:
    block and side-set sizes summed, node sets as the union of their global node ids."""
    import netCDF4
    blk, ss, ns, tables = {}, {}, {}, []
    for f in pieces:
        ds = netCDF4.Dataset(os.path.join(d, f))
        dims = {k: len(v) for k, v in ds.dimensions.items()}
        var = lambda k: ds.variables[k][:].tolist() if k in ds.variables else []
        nmap = var("node_num_map")
        for k, b in enumerate(var("eb_prop1")):
            blk[b] = blk.get(b, 0) + dims.get(f"num_el_in_blk{k + 1}", 0)
        for k, i in enumerate(var("ss_prop1")):
            ss[i] = ss.get(i, 0) + dims.get(f"num_side_ss{k + 1}", 0)
        for k, i in enumerate(var("ns_prop1")):
            ns.setdefault(i, set()).update(nmap[v - 1] for v in var(f"node_ns{k + 1}"))
        tables.append((f, var("el_blk_ids_global"), var("el_blk_cnt_global"), var("ns_node_cnt_global"),
                       var("ss_side_cnt_global")))
        ds.close()
    want = ([blk.get(b, 0) for b in range(1, max(blk) + 1)], [len(ns[k]) for k in sorted(ns)],
            [ss[k] for k in sorted(ss)])
    for f, ids, blocks, nodes, sides in tables:
        check(ids == list(range(1, len(want[0]) + 1)), f"{f}: el_blk_ids_global {ids}")
        check((blocks, nodes, sides) == want, f"{f}: global tables {blocks} {nodes} {sides}, the pieces give {want}")


def piece_is_split_of(piece, gathered_pts, gathered_hexes, what):
    """A .vtu piece is split_mesh's part of the gathered mesh: its points are the gathered points at
    its GlobalNodeId (increasing, as split_mesh orders them), its hexes the gathered hexes at its
    GlobalElementId (increasing) through GlobalNodeId."""
    import numpy as np
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(piece)
    r.Update()
    g = r.GetOutput()
    gid = vtk_to_numpy(g.GetPointData().GetArray("GlobalNodeId")) if g.GetNumberOfPoints() else np.zeros(0, int)
    eid = vtk_to_numpy(g.GetCellData().GetArray("GlobalElementId")) if g.GetNumberOfCells() else np.zeros(0, int)
    cells = [c for c in range(g.GetNumberOfCells()) if g.GetCellType(c) == 12]  # the face groups' quads follow
    check(np.all(np.diff(gid) > 0) and np.all(np.diff(eid[cells]) > 0), f"{what}: global ids not increasing")
    pts = vtk_to_numpy(g.GetPoints().GetData()) if g.GetNumberOfPoints() else np.zeros((0, 3))
    check(len(gid) == len(pts) and np.array_equal(pts, gathered_pts[gid]), f"{what}: points are not the gathered ones")
    for c in cells:
        ids = g.GetCell(c).GetPointIds()
        local = [int(gid[ids.GetId(k)]) for k in range(ids.GetNumberOfIds())]
        check(local == gathered_hexes[int(eid[c])], f"{what}: hex {c} is not gathered hex {eid[c]}")


def vtu_mesh(path):
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    g = r.GetOutput()
    hexes = []
    for c in range(g.GetNumberOfCells()):
        if g.GetCellType(c) == 12:
            ids = g.GetCell(c).GetPointIds()
            hexes.append([int(ids.GetId(k)) for k in range(ids.GetNumberOfIds())])
    return vtk_to_numpy(g.GetPoints().GetData()), hexes


@case
def pieces_are_split(ctx):
    """Each rank writes its own piece: piece r is split_mesh's part r of the gathered mesh (the
    points and hexes at their global ids), for -np 2 and 3, and the .pvtu lists every piece."""
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    for np_ in (2, 3):
        d = os.path.join(ctx.tmp, f"np{np_}")
        os.makedirs(d)
        for out in ("g.vtu", "m.pvtu"):
            p = mpirun(["sweep", step, "-o", os.path.join(d, out), "-q"] + (["--gather"] if out == "g.vtu" else []),
                       np_, ctx)
            check(p.returncode == 0, f"-np {np_} -o {out}: {p.stderr[-800:]}")
        pts, hexes = vtu_mesh(os.path.join(d, "g.vtu"))
        total = 0
        for r in range(np_):
            piece = os.path.join(d, f"m_{r}.vtu")
            piece_is_split_of(piece, pts, hexes, f"-np {np_} piece {r}")
            total += len(vtu_mesh(piece)[1])
        check(total == len(hexes), f"-np {np_}: the pieces hold {total} hexes, the gathered mesh {len(hexes)}")
        master = open(os.path.join(d, "m.pvtu")).read()
        check(all(f'Source="m_{r}.vtu"' in master for r in range(np_)), f"-np {np_}: the master misses a piece")


def same_figures(a, b, where):
    """Equal JSON values: numbers to 1e-12 (integers exactly), everything else exactly."""
    if isinstance(a, dict):
        check(isinstance(b, dict) and a.keys() == b.keys(), f"{where}: keys {sorted(a)} vs {sorted(b) if isinstance(b, dict) else b}")
        for k in a:
            same_figures(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        check(isinstance(b, list) and len(a) == len(b), f"{where}: {len(a)} items vs {b if not isinstance(b, list) else len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            same_figures(x, y, f"{where}[{i}]")
    elif isinstance(a, bool) or isinstance(a, int) or a is None or isinstance(a, str):
        check(type(a) == type(b) and a == b, f"{where}: {a!r} vs {b!r}")
    else:
        check(isinstance(b, (int, float)) and abs(a - b) <= 1e-12, f"{where}: {a!r} vs {b!r}")


@case
def report_pieces_equal_gather(ctx):
    """Without --gather rank 0 holds no mesh: the quality report is merged from the pieces'
    reports. Its figures (counts, min / mean / max of every metric, histogram, thresholds, worst
    hexes with their global ids and volumes, layers; for hex20 the curved Jacobian) and the mesh
    sizes are --gather's, to 1e-12 (counts exactly), for -np 2 and 3; so are the text summary's."""
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    for np_, extra in ((2, []), (3, []), (2, ["--order", "2"])):
        reps, hexline = {}, {}
        for tag, out in (("g", "g.msh"), ("p", "p.pvtu")):
            rep = f"{tag}{np_}{len(extra)}.json"
            p = mpirun(["sweep", step, "-o", out, "--report", rep] + (["--gather"] if tag == "g" else []) + extra,
                       np_, ctx)
            check(p.returncode == 0, f"-np {np_} {tag} {extra}: {p.stderr[-800:]}")
            reps[tag] = json.load(open(os.path.join(ctx.tmp, rep)))
            hexline[tag] = [l for l in p.stdout.splitlines() if l.strip().startswith("hexes ")]
        g, p = reps["g"], reps["p"]
        check("quality" in g and g["quality"]["worst"], "the report has no quality or no worst hexes")
        if extra:
            check(g["hexes"].get("second_order"), "hex20: no second-order figures")
        same_figures(g["quality"], p["quality"], f"-np {np_} {extra} quality")
        same_figures(g["hexes"], p["hexes"], f"-np {np_} {extra} hexes")
        for vg, vp in zip(g["volumes"], p["volumes"]):
            for key in ("volume", "hexes", "layers", "worst_hex", "min_scaled_jacobian", "per_layer_min_sj"):
                same_figures(vg[key], vp[key], f"-np {np_} {extra} volume {vg['name']} {key}")
        check(hexline["g"] == hexline["p"] and len(hexline["g"]) == 1, f"summary: {hexline}")


@case
def fail_write_one_rank(ctx):
    """A piece that only rank 1 cannot write (a folder where its X_1.vtu goes: the rename fails on
    rank 1 alone, after rank 0 may have renamed its own): exit 3 (I/O, docs/EXIT_CODES.md), one
    message naming the file, and nothing written anywhere: no master, no piece 0, no report, no
    hidden temporary. The same for the .msh pieces (X_2.msh)."""
    step = os.path.join(ctx.examples, "cad", "pin_array.step")
    for out, blocked in (("m.pvtu", "m_1.vtu"), ("m.msh", "m_2.msh")):
        d = os.path.join(ctx.tmp, out.replace(".", "_"))
        os.makedirs(os.path.join(d, blocked))
        p = mpirun(["sweep", step, "-o", os.path.join(d, out), "--report", os.path.join(d, "r.json")], 2, ctx)
        check(p.returncode == 3, f"{out}: exit {p.returncode}, expected 3: {p.stderr[-800:]}")
        ours = [l for l in p.stderr.splitlines() if l.startswith("rigidsweep-mpi: ")]
        check(len(ours) == 1 and blocked in ours[0], f"{out}: messages {ours}")
        check(sorted(os.listdir(d)) == [blocked], f"{out}: left {sorted(os.listdir(d))}")
        check(os.listdir(os.path.join(d, blocked)) == [], f"{out}: wrote into the folder")
        check(p.stdout.strip() == "", f"{out}: a summary was printed: {p.stdout[:200]}")


def fail_case(make_input, want_code):
    def run(ctx):
        src = make_input(ctx)
        s = subprocess.run([ctx.cli, "sweep", src, "-o", os.path.join(ctx.tmp, "serial.msh")], capture_output=True,
                           text=True, timeout=120)
        check(s.returncode == want_code, f"serial exit {s.returncode}, expected {want_code}: {s.stderr}")
        serial_msg = s.stderr.strip().split("rigidsweep: error: ", 1)[-1]
        for np_ in NPS:
            outdir = os.path.join(ctx.tmp, f"out{np_}")
            os.makedirs(outdir)
            p = mpirun(["sweep", src, "-o", os.path.join(outdir, "m.msh"), "--gather", "--report",
                        os.path.join(outdir, "r.json")], np_, ctx)
            check(p.returncode == want_code, f"-np {np_}: exit {p.returncode}, expected {want_code}: {p.stderr[-800:]}")
            ours = [l for l in p.stderr.splitlines() if l.startswith("rigidsweep-mpi: ")]
            check(len(ours) == 1, f"-np {np_}: the error is printed {len(ours)} times: {ours}")
            check(ours[0] == "rigidsweep-mpi: error: " + serial_msg, f"-np {np_}: {ours[0]!r} vs serial {serial_msg!r}")
            check(os.listdir(outdir) == [], f"-np {np_}: left {os.listdir(outdir)}")
    return run


def not_sweepable(ctx):
    return os.path.join(ctx.examples, "cad", "pin_array_bad.step")


def both_towards_shared(example, lower, upper):
    """Volumes `lower` and `upper` of examples/cad/<example>.step both swept towards their shared
    face: refused when their group is swept (a spec over a copy of the file)."""
    def make(ctx):
        step = os.path.join(ctx.tmp, example + ".step")
        shutil.copy(os.path.join(ctx.examples, "cad", example + ".step"), step)
        d = subprocess.run([ctx.cli, "sweep", step, "--dry-run", "--report", os.path.join(ctx.tmp, "c.json")],
                           capture_output=True, text=True, timeout=120)
        check(d.returncode == 0, d.stderr)
        vols = {v["name"]: v for v in json.load(open(os.path.join(ctx.tmp, "c.json")))["volumes"]}
        lo, up = vols[lower], vols[upper]
        shared = ({lo["source"], lo["target"]} & {up["source"], up["target"]}).pop()
        other = lambda v: v["target"] if v["source"] == shared else v["source"]
        spec = {"geometry": {"file": example + ".step"},
                "volumes": {lower: {"source": other(lo), "target": shared},
                            upper: {"source": other(up), "target": shared}}}
        path = os.path.join(ctx.tmp, "both.json")
        json.dump(spec, open(path, "w"))
        return path
    return make


# column_1's group is swept on rank 1 of 2, rank 3 of 4 (the report of a good run says where it goes).
target_of_both = both_towards_shared("pin_array", "column_1_lower", "column_1_upper")


def pins_block(ctx, n):
    """A block with n pins through it (make_cad_examples.py's pins_block): one group of n + 1 volumes."""
    d = os.path.join(ctx.tmp, "pins")
    os.makedirs(d, exist_ok=True)
    code = (f"import sys; sys.path.insert(0, {os.path.join(ctx.examples, 'cad')!r})\n"
            "import gmsh, make_cad_examples as m\n"
            "gmsh.initialize(); gmsh.option.setNumber('General.Terminal', 0)\n"
            f"m.build({d!r}, 'pins_block_{n}', m.pins_block, {n}); gmsh.finalize()\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    check(p.returncode == 0, f"making pins_block_{n}: {p.stderr[-500:]}")
    return os.path.join(d, f"pins_block_{n}.step")


def split_report(j, np_, what, want_split=True):
    """The report says which volumes of which group went to which rank: a split group's
    volume_ranks are its volumes' ranks, all in range, and its work is on more than one rank."""
    split = [g for g in j["groups"] if g["split"]]
    check(bool(split) == want_split, f"{what}: {len(split)} groups split")
    rank_of = {v["name"]: v["rank"] for v in j["volumes"]}
    for g in split:
        check(len(g["volume_ranks"]) == len(g["volumes"]), f"{what}: group {g['group']}: a volume without a rank")
        check(all(rank_of[n] == r for n, r in zip(g["volumes"], g["volume_ranks"])),
              f"{what}: group {g['group']}: volume_ranks are not the volumes' ranks")
        check(all(0 <= r < np_ for r in g["volume_ranks"] + [g["rank"]]), f"{what}: a rank out of range")
        check(len(set(g["volume_ranks"]) | {g["rank"]}) > 1, f"{what}: group {g['group']} is split onto one rank")
    for g in j["groups"]:
        if not g["split"]:
            check(all(rank_of[n] == g["rank"] for n in g["volumes"]), f"{what}: a whole group's volume elsewhere")
    check(sum(r["hexes"] for r in j["per_rank"]) == sum(v["hexes"] for v in j["volumes"]),
          f"{what}: the ranks' hexes add up to the volumes'")


def example(name):
    return lambda ctx: os.path.join(ctx.examples, "cad", name + ".step")


def split_case(make_input, nps):
    """One group larger than a rank's share (docs/MPI.md "Split groups"): its surfaces on one rank,
    its volumes' interiors on others; --gather writes serial's bytes, the report says where each
    volume went; --no-split keeps the group whole and writes the same bytes."""
    def run(ctx):
        step = make_input(ctx)
        serial = os.path.join(ctx.tmp, "serial.msh")
        s = subprocess.run([ctx.cli, "sweep", step, "-o", serial, "-q"], capture_output=True, text=True, timeout=120)
        check(s.returncode == 0, f"serial sweep failed: {s.stderr}")
        want = open(serial, "rb").read()
        for np_ in nps:
            for extra in ([], ["--no-split"]) if np_ == nps[-1] else ([],):
                tag = f"-np {np_} {' '.join(extra)}"
                out, rep = f"np{np_}{len(extra)}.msh", f"np{np_}{len(extra)}.json"
                p = mpirun(["sweep", step, "-o", out, "--gather", "--report", rep, "-q"] + extra, np_, ctx)
                check(p.returncode == 0, f"{tag}: exit {p.returncode}: {p.stderr[-800:]}")
                check(open(os.path.join(ctx.tmp, out), "rb").read() == want, f"{tag}: not serial's bytes")
                split_report(json.load(open(os.path.join(ctx.tmp, rep)))["mpi"], np_, tag, want_split=not extra)
    return run


CASES["split_rod_in_tube"] = split_case(example("rod_in_tube"), (2,))
CASES["split_stacked"] = split_case(example("stacked"), (2, 3))
CASES["split_pins_block"] = split_case(lambda ctx: pins_block(ctx, 6), (2, 4))


@case
def pieces_split_group(ctx):
    """Without --gather a split group is assembled on its owner: the pieces (-np 2 and 4, .pvtu) are
    still split_mesh's parts of the gathered mesh (points and hexes at their global ids, every hex
    in exactly one piece), and the group's hexes are all in its owner's piece."""
    step = pins_block(ctx, 6)
    for np_ in (2, 4):
        d = os.path.join(ctx.tmp, f"np{np_}")
        os.makedirs(d)
        for out in ("g.vtu", "m.pvtu"):
            args = ["sweep", step, "-o", os.path.join(d, out), "-q"]
            args += ["--gather"] if out == "g.vtu" else ["--report", os.path.join(d, "r.json")]
            p = mpirun(args, np_, ctx)
            check(p.returncode == 0, f"-np {np_} -o {out}: {p.stderr[-800:]}")
        pts, hexes = vtu_mesh(os.path.join(d, "g.vtu"))
        owner = json.load(open(os.path.join(d, "r.json")))["mpi"]["groups"][0]
        check(owner["split"], f"-np {np_}: the block was not split")
        for r in range(np_):
            piece = os.path.join(d, f"m_{r}.vtu")
            piece_is_split_of(piece, pts, hexes, f"-np {np_} piece {r}")
            n = len(vtu_mesh(piece)[1])
            check(n == (len(hexes) if r == owner["rank"] else 0), f"-np {np_}: piece {r} holds {n} hexes")


CASES["fail_not_sweepable"] = fail_case(not_sweepable, 1)
CASES["fail_target_of_both"] = fail_case(target_of_both, 1)
# stacked is one group, split at -np 2 and 4: its surface stage fails on its owner.
CASES["fail_split_target_of_both"] = fail_case(both_towards_shared("stacked", "cylinder", "loft"), 1)


class Ctx:
    pass


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mpi")
    ap.add_argument("--cli")
    ap.add_argument("--examples")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("case", nargs="?")
    a = ap.parse_args()
    if a.list:
        print("\n".join(CASES))
        return 0
    if shutil.which("mpirun") is None:
        print("no mpirun: skipped")
        return SKIP
    ctx = Ctx()
    ctx.mpi, ctx.cli, ctx.examples = a.mpi, a.cli, a.examples
    with tempfile.TemporaryDirectory() as tmp:
        ctx.tmp = tmp
        try:
            CASES[a.case](ctx)
        except Failed as e:
            print(f"FAILED {a.case}: {e}")
            return 1
    print(f"ok {a.case}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
