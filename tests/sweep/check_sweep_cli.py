"""End-to-end check of `rigidsweep sweep`: run the CLI on bundled examples, read every output
format back with Gmsh's and meshio's own readers, compare counts and groups with the report, and
recompute the hex scaled Jacobian independently (numpy). Also: a sweep that cannot be made valid
exits 2 and writes nothing; a bad spec exits 1 naming FILE:LINE."""
import json
import os
import subprocess
import sys

import gmsh
import meshio
import numpy as np

cli, examples, work = sys.argv[1], sys.argv[2], sys.argv[3]
os.makedirs(work, exist_ok=True)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(*args):
    return subprocess.run([cli, "sweep", *args], capture_output=True, text=True)


def hex_sj(p):
    """Verdict's scaled Jacobian (8 corners + centre) of hexes p[h, 8, 3]."""
    nb = [(1, 3, 4), (2, 0, 5), (3, 1, 6), (0, 2, 7), (7, 5, 0), (4, 6, 1), (5, 7, 2), (6, 4, 3)]

    def sdet(a, b, c):
        d = np.einsum("ij,ij->i", a, np.cross(b, c))
        l = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
        return np.where(l > 0, d / np.where(l > 0, l, 1), 0.0)

    s = [sdet(p[:, i] - p[:, c], p[:, j] - p[:, c], p[:, k] - p[:, c]) for c, (i, j, k) in enumerate(nb)]
    x1 = (p[:, 1] - p[:, 0]) + (p[:, 2] - p[:, 3]) + (p[:, 5] - p[:, 4]) + (p[:, 6] - p[:, 7])
    x2 = (p[:, 3] - p[:, 0]) + (p[:, 2] - p[:, 1]) + (p[:, 7] - p[:, 4]) + (p[:, 6] - p[:, 5])
    x3 = (p[:, 4] - p[:, 0]) + (p[:, 5] - p[:, 1]) + (p[:, 6] - p[:, 2]) + (p[:, 7] - p[:, 3])
    s.append(sdet(x1, x2, x3))
    return np.min(np.array(s), axis=0)


def gmsh_groups(path):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.open(path)
    groups = {}
    for dim, tag in gmsh.model.getPhysicalGroups():
        n = 0
        for e in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
            _, tags, _ = gmsh.model.mesh.getElements(dim, e)
            n += sum(len(t) for t in tags)
        groups[gmsh.model.getPhysicalName(dim, tag)] = n
    gmsh.finalize()
    return groups


for name in ["sweep_ring_to_square", "sweep_twist180", "sweep_deep_star"]:
    spec = os.path.join(examples, name + ".json")
    out = os.path.join(work, name + ".msh")
    rep = os.path.join(work, name + ".report.json")
    r = run(spec, "-o", out, "--report", rep)
    check(r.returncode == 0, f"{name}: exit {r.returncode}: {r.stderr}")
    if r.returncode != 0:
        continue
    check("corners" in r.stdout and "quality" in r.stdout, f"{name}: summary printed")
    report = json.load(open(rep))
    H, N = report["hexes"]["hexes"], report["hexes"]["nodes"]
    Q, L = report["source"]["quads"], report["path"]["layers"]
    B = report["source"]["boundary_nodes"]
    check(H == Q * L, f"{name}: hexes {H} == quads {Q} x layers {L}")
    check(report["hexes"]["inverted"] == 0 and report["quality"]["inverted_count"] == 0, f"{name}: nothing inverted")
    g = gmsh_groups(out)
    check(g == {"source": Q, "target": Q, "side": B * L, "volume": H}, f"{name}: gmsh physical groups {g}")
    m = meshio.read(out)
    hexes = np.concatenate([c.data for c in m.cells if c.type == "hexahedron"])
    check(len(hexes) == H and len(m.points) == N, f"{name}: meshio msh counts")
    sj = hex_sj(m.points[hexes])
    check(sj.min() > 0, f"{name}: independent min SJ {sj.min()} > 0")
    check(abs(sj.min() - report["hexes"]["min_scaled_jacobian"]) < 1e-9,
          f"{name}: independent min SJ {sj.min()} == report {report['hexes']['min_scaled_jacobian']}")
    # Other formats: same counts through the readers.
    for ext, extra in [("msh", ["--msh-version", "22"]), ("vtu", []), ("vtk", []), ("inp", []), ("exo", [])]:
        o = os.path.join(work, f"{name}.{ext}" if ext != "msh" else f"{name}_22.msh")
        r = run(spec, "-o", o, "-q", *extra)
        check(r.returncode == 0, f"{name}.{ext}: exit {r.returncode}: {r.stderr}")
        if r.returncode != 0:
            continue
        mm = meshio.read(o)
        hh = sum(len(c.data) for c in mm.cells if c.type == "hexahedron")
        check(hh == H and len(mm.points) == N, f"{name}.{ext}: meshio reads {hh} hexes, {len(mm.points)} nodes")
        if ext in ("vtu", "vtk"):
            layer = np.concatenate([a for a in mm.cell_data["layer"]])
            check(int(layer.max()) == L - 1, f"{name}.{ext}: layer cell data up to {L - 1}")
        if ext in ("inp", "exo"):
            check({"source", "target", "side"} <= set(mm.point_sets), f"{name}.{ext}: node sets {list(mm.point_sets)}")
        if ext == "msh":
            check(gmsh_groups(o) == g, f"{name}: msh 2.2 groups")

# No valid result: untangling switched off on the deep star -> exit 2, nothing written.
bad = os.path.join(work, "no_untangle.json")
with open(bad, "w") as f:
    spec = json.load(open(os.path.join(examples, "sweep_deep_star.json")))
    spec["source"]["mesh"] = os.path.join(examples, spec["source"]["mesh"])
    spec["untangle"] = {"local_first": False, "global": False}
    json.dump(spec, f)
out = os.path.join(work, "no_untangle.msh")
r = run(bad, "-o", out)
check(r.returncode == 2, f"no valid result: exit {r.returncode}: {r.stderr}")
check(not os.path.exists(out), "no valid result: nothing written")
check("element" in r.stderr, f"no valid result names an element: {r.stderr}")

# --stream (docs/SWEEP.md "Streaming"): the same bytes as the binary / appended in-memory output,
# read by Gmsh and meshio; refused formats and an inverted hex mid-stream leave no file.
name = "sweep_twist180"
spec = os.path.join(examples, name + ".json")
for ext, flags in (("msh", ["--binary"]), ("vtu", ["--vtu-encoding", "appended"]), ("exo", [])):
    mem, st = os.path.join(work, f"mem.{ext}"), os.path.join(work, f"stream.{ext}")
    r1, r2 = run(spec, "-o", mem, *flags), run(spec, "-o", st, "--stream")
    check(r1.returncode == 0 and r2.returncode == 0, f"--stream {ext}: exit {r1.returncode} {r2.returncode}: {r2.stderr}")
    if r1.returncode or r2.returncode:
        continue
    check("streamed layer by layer" in r2.stdout, f"--stream {ext}: the summary says so")
    check(open(mem, "rb").read() == open(st, "rb").read(), f"--stream {ext}: the same bytes as {flags}")
    if ext == "exo":
        try:
            import netCDF4  # noqa: F401  (meshio's Exodus reader needs it)
        except ImportError:
            continue
        mm = meshio.read(st)
        hexes = np.concatenate([c.data for c in mm.cells if c.type == "hexahedron"])
        check({"source", "target", "side"} <= set(mm.point_sets), f"--stream exo: node sets {list(mm.point_sets)}")
        points, data = mm.points, np.concatenate(mm.cell_data["scaled_jacobian"])
    elif ext == "msh":
        mm = meshio.read(st)
        hexes = np.concatenate([c.data for c in mm.cells if c.type == "hexahedron"])
        points, data = mm.points, np.concatenate(mm.cell_data["scaled_jacobian"])[: len(hexes)]
    else:
        # meshio 5's raw appended reader re-encodes header and data as one base64 run and misreads
        # UInt64 headers (the in-memory file fails alike); VTK's own reader is what ParaView uses.
        try:
            from vtkmodules.util.numpy_support import vtk_to_numpy
            from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
        except ImportError:
            print("python3-vtk9 is not installed: --stream vtu read-back skipped")
            continue
        rd = vtkXMLUnstructuredGridReader()
        rd.SetFileName(st)
        rd.Update()
        ug = rd.GetOutput()
        types = vtk_to_numpy(ug.GetCellTypesArray())
        conn = vtk_to_numpy(ug.GetCells().GetConnectivityArray())
        hexes = conn[: 8 * int(np.sum(types == 12))].reshape(-1, 8)
        check(np.all(types[: len(hexes)] == 12) and np.all(types[len(hexes):] == 9), "--stream vtu: hexes then quads")
        points = vtk_to_numpy(ug.GetPoints().GetData())
        data = vtk_to_numpy(ug.GetCellData().GetArray("scaled_jacobian"))[: len(hexes)]
    sj = hex_sj(points[hexes])
    check(len(hexes) > 0 and np.allclose(sj, data, atol=1e-9), f"--stream {ext}: scaled_jacobian read back matches numpy's")
    if ext == "msh":
        g = gmsh_groups(st)
        check(set(g) == {"source", "target", "side", "volume"} and g["volume"] == len(hexes),
              f"--stream msh: gmsh groups {g}")
for out, args in ((os.path.join(work, "stream.vtk"), []), (os.path.join(work, "stream22.msh"), ["--msh-version", "22"])):
    r = run(spec, "-o", out, "--stream", *args)
    check(r.returncode == 1 and not os.path.exists(out), f"--stream {out} {args}: refused: {r.returncode} {r.stderr}")
fold = os.path.join(work, "fold.json")
with open(fold, "w") as f:
    json.dump({"source": {"mesh": os.path.join(examples, "disk_ogrid.msh")},
               "target": {"loops": [[[-1, -1], [1, -1], [1, 1], [-1, 1]]]},
               "path": {"type": "guide", "points": [[0, 0, 0], [0, 0, 3], [0.3, 0, 3.05], [3, 0, 3.05]], "layers": 12}}, f)
out = os.path.join(work, "fold.msh")
r = run(fold, "-o", out, "--stream")
check(r.returncode == 2 and not os.path.exists(out) and "layer 6" in r.stderr,
      f"--stream, a hex inverted in layer 6: exit {r.returncode}, nothing written: {r.stderr}")
check(not [f for f in os.listdir(work) if ".tmp." in f], "no temporary left behind")

# A bad spec -> exit 1 with FILE:LINE.
bad = os.path.join(work, "bad.json")
with open(bad, "w") as f:
    f.write('{\n"source": {"mesh": "%s"},\n"target": {"loops": [[[0,0],[1,0]]]},\n"path": {"length": 1}}\n'
            % os.path.join(examples, "disk_ogrid.msh"))
r = run(bad, "-o", os.path.join(work, "bad.msh"))
check(r.returncode == 1, f"bad spec: exit {r.returncode}")
check(bad + ":3" in r.stderr and "at least 3 points" in r.stderr, f"bad spec names FILE:LINE: {r.stderr}")

print("ok" if not failures else f"{len(failures)} failures")
sys.exit(1 if failures else 0)
