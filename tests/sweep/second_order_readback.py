#!/usr/bin/python3
"""Second-order hexes from `rigidsweep sweep --order 2` read back by other readers
(docs/SWEEP.md "Second-order hexes", docs/FORMATS.md).

Usage: second_order_readback.py --cli PATH --examples DIR CASE | --list

Each case sweeps one of the sweep tests' cases (the O-grid disk onto a square, a revolve, a guide,
a CAD cylinder and a revolved CAD part) into hex20 or hex27 and writes .msh (4.1 and 2.2), .vtu,
.vtk, .inp (C3D20 / C3D27) and .exo (HEX20 / HEX27). Then:
- Gmsh's own reader (python3-gmsh) opens the .msh: element counts by type (17 hex20 / 12 hex27,
  16 quad8 / 10 quad9 for the face groups) and Gmsh's own Jacobian determinants at its 27 Gauss
  points (getJacobians with "Gauss5"), all positive;
- meshio reads every file: the same node and cell counts; from the nodes it read, the Jacobian of
  the isoparametric map at the 3x3x3 Gauss points, computed here with shape functions built from
  VTK's own parametric coordinates of each cell type (python3-vtk9's GetParametricCoords), positive;
  and every mid node near the trilinear image of its reference point (a node in the wrong slot
  would be half an element away). meshio keeps Exodus and Abaqus files in their own node order and
  has no C3D27, so those cells are put in VTK's order here, from each format's table of which corners
  a node sits between (FILE_ORDER below, from the Exodus II manual and Abaqus's element library), and
  C3D27 is read by a small parser here;
- the project's files read back by the project's own reader (`rigidsweep quality`) for .vtu/.vtk;
- for hex27 .inp, Gmsh's own Abaqus writer: Gmsh opens the .msh and writes .inp, and every C3D27 there
  lists the same points in the same slots as ours;
- VTK's own Exodus reader (vtkExodusIIReader) reads the .exo with the same counts.
Exit 0 pass, 77 skip (no gmsh / meshio / vtk, or a CAD case without the Gmsh module), 1 fail.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

CASES = {
    "disk_square_hex20": ("spec", "sweep_circle_to_square.json", "hex20"),
    "disk_square_hex27": ("spec", "sweep_circle_to_square.json", "hex27"),
    "revolve_hex20": ("spec", "sweep_revolve.json", "hex20"),
    "revolve_hex27": ("spec", "sweep_revolve.json", "hex27"),
    "guide_hex27": ("spec", "sweep_guide.json", "hex27"),
    "cad_cylinder_hex20": ("cad", "cad/cylinder.step", "hex20"),
    "cad_revolve_hex27": ("cad", "cad/revolve.step", "hex27"),
}


# Which corners (1-based, the order shared by every format) each node k > 8 of a file's hex sits
# between: 2 for a mid-edge node, 4 for a mid-face node, all 8 for the centre.
EDGES_RING = [(1, 2), (2, 3), (3, 4), (4, 1)]
TOP_RING = [(5, 6), (6, 7), (7, 8), (8, 5)]
VERTICAL = [(1, 5), (2, 6), (3, 7), (4, 8)]
FACES_Z = [(1, 2, 3, 4), (5, 6, 7, 8)]
FILE_ORDER = {
    # Exodus II HEX20/HEX27: bottom ring, verticals, top ring; centre; faces -z, +z, -x, +x, -y, +y.
    "exo": EDGES_RING + VERTICAL + TOP_RING + [tuple(range(1, 9))] + FACES_Z
    + [(1, 4, 5, 8), (2, 3, 6, 7), (1, 2, 5, 6), (3, 4, 7, 8)],
    # Abaqus C3D20/C3D27: bottom ring, top ring, verticals; centre; faces 1-2-3-4, 5-6-7-8, then the
    # faces S3 (1-5-6-2), S4 (2-6-7-3), S5 (3-7-8-4), S6 (4-8-5-1).
    "inp": EDGES_RING + TOP_RING + VERTICAL + [tuple(range(1, 9))] + FACES_Z
    + [(1, 2, 5, 6), (2, 3, 6, 7), (3, 4, 7, 8), (1, 4, 5, 8)],
}


def to_vtk_order(ext, n, ref):
    """perm with cell_vtk = cell_file[perm], from FILE_ORDER and VTK's reference coordinates."""
    corners = ref[:8]

    def vtk_set(i):
        return frozenset(c + 1 for c in range(8) if all(corners[c][d] == ref[i][d] for d in range(3) if ref[i][d] != 0))

    file_sets = [frozenset([k + 1]) for k in range(8)] + [frozenset(t) for t in FILE_ORDER[ext][: n - 8]]
    perm = [file_sets.index(vtk_set(i)) for i in range(n)]
    if sorted(perm) != list(range(n)):
        fail(f"FILE_ORDER[{ext}] does not cover VTK's {n} nodes")
    return np.array(perm)


def read_inp27(path):
    """(points, C3D27 cells in file order) of an Abaqus file, node labels mapped to 0-based rows."""
    points, labels, cells, mode, pending = [], {}, [], None, []
    for line in open(path):
        line = line.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            key = line.upper().replace(" ", "")
            mode = "node" if key.startswith("*NODE") and not key.startswith("*NODEOUTPUT") else (
                "elem" if key.startswith("*ELEMENT") and "TYPE=C3D27" in key else None)
            continue
        v = [x for x in line.split(",") if x.strip()]
        if mode == "node":
            labels[int(v[0])] = len(points)
            points.append([float(x) for x in v[1:4]])
        elif mode == "elem":
            pending += [int(x) for x in v]
            if len(pending) == 28:
                cells.append([labels[t] for t in pending[1:]])
                pending = []
    return np.array(points), np.array(cells, dtype=int)


def check_gmsh_inp27(msh, ours):
    """Gmsh's Abaqus writer on our .msh numbers every C3D27 as ours does (same points, same slots)."""
    import gmsh
    inp = msh + ".gmsh.inp"
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(msh)
        gmsh.write(inp)
    finally:
        gmsh.finalize()
    gp, gc = read_inp27(inp)
    op, oc = read_inp27(ours)
    if len(gc) != len(oc) or len(gc) == 0:
        fail(f"Gmsh's .inp has {len(gc)} C3D27, ours {len(oc)}")
    key = {tuple(np.round(op[c].mean(axis=0), 9)): c for c in oc}
    for c in gc:
        mine = key.get(tuple(np.round(gp[c].mean(axis=0), 9)))
        if mine is None:
            fail("a C3D27 of Gmsh's .inp has no element of ours with its centroid")
        d = np.abs(gp[c] - op[mine]).max()
        if d > 1e-9:
            slot = int(np.argmax(np.abs(gp[c] - op[mine]).max(axis=1)))
            fail(f"C3D27 node {slot + 1}: Gmsh's writer puts another point there than ours (off by {d:.3g})")
    return len(gc)


def check_vtk_exodus(path, n, n_hexes, n_nodes):
    import vtk
    if not hasattr(vtk, "vtkExodusIIReader"):
        return None
    r = vtk.vtkExodusIIReader()
    r.SetFileName(path)
    r.UpdateInformation()
    r.Update()
    it = r.GetOutput().NewIterator()
    it.InitTraversal()
    cells, points, types = 0, 0, set()
    while not it.IsDoneWithTraversal():
        g = it.GetCurrentDataObject()
        cells += g.GetNumberOfCells()
        points = max(points, g.GetNumberOfPoints())
        types |= {g.GetCellType(i) for i in range(g.GetNumberOfCells())}
        it.GoToNextItem()
    want = 25 if n == 20 else 29
    if cells != n_hexes or types != {want}:
        fail(f"{path}: VTK's Exodus reader reads {cells} cells of types {types}, want {n_hexes} of type {want}")
    return cells


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def vtk_reference(n):
    """VTK's parametric coordinates of its quadratic (20) / triquadratic (27) hexahedron, on [-1, 1]^3."""
    import vtk
    cell = vtk.vtkQuadraticHexahedron() if n == 20 else vtk.vtkTriQuadraticHexahedron()
    pc = cell.GetParametricCoords()
    return np.array([[2 * pc[3 * i + d] - 1 for d in range(3)] for i in range(n)])


def shape_gradients(ref, xi):
    """(n, 3) gradients of the n shape functions at xi: triquadratic Lagrange for 27 nodes,
    serendipity for 20, each node's function picked by its reference coordinates."""
    n = len(ref)
    g = np.zeros((n, 3))

    def lag(a, x):
        return {-1: 0.5 * x * (x - 1), 0: 1 - x * x, 1: 0.5 * x * (x + 1)}[a]

    def dlag(a, x):
        return {-1: x - 0.5, 0: -2 * x, 1: x + 0.5}[a]

    for i, a in enumerate(np.rint(ref).astype(int)):
        if n == 27:
            for d in range(3):
                g[i, d] = np.prod([dlag(a[e], xi[e]) if e == d else lag(a[e], xi[e]) for e in range(3)])
        elif np.all(a != 0):
            f = 1 + xi * a
            s = np.dot(xi, a) - 2
            for d in range(3):
                others = np.prod([f[e] for e in range(3) if e != d])
                g[i, d] = a[d] * others * (s + f[d]) / 8
        else:
            z = int(np.where(a == 0)[0][0])
            f = np.array([1 - xi[e] ** 2 if e == z else 1 + xi[e] * a[e] for e in range(3)])
            for d in range(3):
                df = -2 * xi[d] if d == z else a[d]
                g[i, d] = df * np.prod([f[e] for e in range(3) if e != d]) / 4
    return g


def check_cells(points, cells, ref, what):
    """Gauss-point Jacobians positive; mid nodes near the trilinear image of their reference point."""
    corners = ref[:8]
    gp = np.sqrt(0.6) * np.array([-1.0, 0.0, 1.0])
    grads = [shape_gradients(ref, np.array([a, b, c])) for a in gp for b in gp for c in gp]
    worst_ratio, worst_offset = np.inf, 0.0
    for k, cell in enumerate(cells):
        p = points[cell]
        dets = [np.linalg.det(p.T @ g) for g in grads]
        if min(dets) <= 0:
            fail(f"{what}: cell {k} has det J {min(dets):.3g} <= 0 at a Gauss point")
        worst_ratio = min(worst_ratio, min(dets) / max(dets))
        size = max(np.linalg.norm(p[a] - p[b]) for a in range(8) for b in range(8))
        for i in range(8, len(ref)):
            w = np.prod(1 + corners * ref[i], axis=1) / 8  # trilinear weights of the 8 corners
            off = np.linalg.norm(w @ p[:8] - p[i]) / size
            worst_offset = max(worst_offset, off)
            if off > 0.25:
                fail(f"{what}: cell {k} node {i} is {off:.2f} element sizes from its place: wrong order?")
    return worst_ratio, worst_offset


def check_gmsh(path, element, n_hexes, n_nodes, n_group_quads):
    import gmsh
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        hex_type, quad_type = (17, 16) if element == "hex20" else (12, 10)
        types, tags, _ = gmsh.model.mesh.getElements(3)
        counts = {int(t): len(g) for t, g in zip(types, tags)}
        if counts != {hex_type: n_hexes}:
            fail(f"{path}: Gmsh reads volume elements {counts}, want {{{hex_type}: {n_hexes}}}")
        types2, tags2, _ = gmsh.model.mesh.getElements(2)
        counts2 = {int(t): len(g) for t, g in zip(types2, tags2)}
        if counts2 != {quad_type: n_group_quads}:
            fail(f"{path}: Gmsh reads surface elements {counts2}, want {{{quad_type}: {n_group_quads}}}")
        node_tags, _, _ = gmsh.model.mesh.getNodes()
        if len(node_tags) != n_nodes:
            fail(f"{path}: Gmsh reads {len(node_tags)} nodes, want {n_nodes}")
        local, _ = gmsh.model.mesh.getIntegrationPoints(hex_type, "Gauss5")
        if len(local) != 3 * 27:
            fail(f"Gmsh's Gauss5 rule on hexahedra has {len(local) // 3} points, expected 27")
        _, dets, _ = gmsh.model.mesh.getJacobians(hex_type, local)
        if min(dets) <= 0:
            fail(f"{path}: Gmsh's own Jacobian determinant reaches {min(dets):.3g}")
        return min(dets)
    finally:
        gmsh.finalize()


def run(cli, examples, case):
    try:
        import gmsh  # noqa: F401
        import meshio
        import vtk  # noqa: F401
    except ImportError as e:
        print(f"skipped: {e}")
        sys.exit(77)
    kind, src, element = CASES[case]
    n = 20 if element == "hex20" else 27
    h = subprocess.run([cli, "sweep", "--help"], capture_output=True, text=True).stdout
    exodus = ".exo" in h and "without Exodus" not in h
    with tempfile.TemporaryDirectory() as tmp:
        outputs = [os.path.join(tmp, f"out.{ext}") for ext in ("msh", "vtu", "vtk", "inp")]
        if exodus:
            outputs.append(os.path.join(tmp, "out.exo"))
        outputs.append(os.path.join(tmp, "out22.msh"))
        report = os.path.join(tmp, "r.json")
        extra = ["--size", "0.25", "--layers", "4"] if kind == "cad" else []
        for i, out in enumerate(outputs):
            cmd = [cli, "sweep", os.path.join(examples, src), "-o", out, "--order", "2", "--element", element,
                   "-q"] + extra
            if out.endswith("out22.msh"):
                cmd += ["--msh-version", "22"]
            if i == 0:
                cmd += ["--report", report]
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode != 0:
                if kind == "cad" and "Gmsh module" in p.stderr:
                    print("skipped: no Gmsh module in this build")
                    sys.exit(77)
                fail(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr}")
        with open(report) as f:
            r = json.load(f)
        n_hexes, n_nodes = r["hexes"]["hexes"], r["hexes"]["nodes"]
        so = r["hexes"]["second_order"]
        q = r["quality"]["second_order"]
        if so["element"] != element or q["nodes_per_hex"] != n or q["nonpositive_count"] != 0:
            fail(f"report: {so}, {q}")
        if kind == "spec" and ("revolve" in src or "guide" in src) and so["curved_edges"] == 0:
            fail("a revolve or a bent guide has curved mid-layer edges, the report counts none")
        if kind == "cad" and so["curved_edges"] == 0:
            fail("the CAD cylinder's boundary edges on its curved face should be projected")
        ref = vtk_reference(n)
        lines = [f"{case}: {n_hexes} {element}, {n_nodes} nodes"]
        n_group_quads = None
        for out in outputs:
            ext = out.rsplit(".", 1)[1]
            key = "hexahedron20" if n == 20 else "hexahedron27"
            if ext == "inp" and n == 27:
                points, hexes = read_inp27(out)
                m = meshio.Mesh(points, [(key, hexes)])
            else:
                m = meshio.read(out)
            hexes = np.concatenate([c.data for c in m.cells if c.type == key]) if any(
                c.type == key for c in m.cells) else np.zeros((0, n), int)
            if ext in FILE_ORDER and len(hexes):
                hexes = hexes[:, to_vtk_order(ext, n, ref)]
            others = {c.type for c in m.cells} - {key, "quad8", "quad9"}
            if len(hexes) != n_hexes or len(m.points) != n_nodes or others:
                fail(f"{out}: meshio reads {len(hexes)} {key} and {len(m.points)} points (other cells {others}); "
                     f"want {n_hexes} and {n_nodes}")
            if out.endswith(".vtu") or out.endswith(".msh"):
                quads = sum(len(c.data) for c in m.cells if c.type in ("quad8", "quad9"))
                n_group_quads = quads if n_group_quads is None else n_group_quads
                if quads != n_group_quads or quads == 0:
                    fail(f"{out}: {quads} face-group quads, other files {n_group_quads}")
            ratio, offset = check_cells(np.asarray(m.points, float), hexes, ref, out)
            lines.append(f"  {os.path.basename(out)}: meshio counts agree, min det J ratio {ratio:.3f}, "
                         f"mid nodes within {offset:.3f} element sizes of the trilinear places")
        for out in (o for o in outputs if o.endswith(".msh")):
            d = check_gmsh(out, element, n_hexes, n_nodes, n_group_quads)
            lines.append(f"  {os.path.basename(out)}: Gmsh counts agree, Gmsh's min det J {d:.4g}")
        if n == 27:
            k = check_gmsh_inp27(outputs[0], os.path.join(tmp, "out.inp"))
            lines.append(f"  out.inp: Gmsh's own Abaqus writer numbers all {k} C3D27 as ours")
        if exodus and check_vtk_exodus(os.path.join(tmp, "out.exo"), n, n_hexes, n_nodes):
            lines.append("  out.exo: VTK's Exodus reader agrees on the counts and cell type")
        for out in (o for o in outputs if o.endswith(".vtu") or o.endswith(".vtk")):
            qjson = os.path.join(tmp, "q.json")
            p = subprocess.run([cli, "quality", out, "--report", qjson, "-q"], capture_output=True, text=True)
            if p.returncode != 0:
                fail(f"rigidsweep quality {out}: exit {p.returncode}: {p.stderr}")
            with open(qjson) as f:
                so2 = json.load(f).get("second_order", {})
            if so2.get("nodes_per_hex") != n or so2.get("nonpositive_count") != 0:
                fail(f"rigidsweep quality {out}: second_order {so2}")
            lines.append(f"  {os.path.basename(out)}: our reader reads {element} back")
        print("\n".join(lines))


def main():
    a = sys.argv[1:]
    if a == ["--list"] or a[-1:] == ["--list"]:
        print("\n".join(CASES))
        return
    if len(a) != 5 or a[0] != "--cli" or a[2] != "--examples" or a[4] not in CASES:
        sys.exit(__doc__)
    run(a[1], a[3], a[4])


if __name__ == "__main__":
    main()
