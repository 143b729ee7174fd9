#!/usr/bin/python3
"""End-to-end checks of the CAD sweep through the `rigidsweep` command line (issue 14; run by ctest,
see CMakeLists.txt here: each case is the ctest entry apps.cad_cli_test.<case>).

    cad_cli_test.py --cli PATH/TO/rigidsweep --examples PATH/TO/examples CASE

readback_<example>: the CLI sweeps examples/cad/<example>.step to .msh (and .vtu for some), and
Gmsh's own reader and meshio read it back: counts, one physical surface per CAD face and three
per volume with the right element counts, hexes per volume, no inverted hex (numpy, 8 corners);
the .vtu's face groups (face_group_names, quads per face_group) are the .msh's physical surfaces.
volume_groups_<assembly>: one physical volume per CAD volume, named by it (the writers' blocks).
The bad-input cases check the exit code, that the message names the file, volume or face, and
that nothing is left in the output folder. A build without the Gmsh module skips every case.
"""
import argparse
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile

CASES = {}
SKIP = 77  # ctest SKIP_RETURN_CODE

EXAMPLES = ["cylinder", "loft_circle_square", "revolve", "bent_pipe", "domed_cylinder", "plate_hole_loft",
            "rod_in_tube", "stacked", "twisted_loft", "l_shape", "pipe_line_arc_line"]
ASSEMBLIES = {"rod_in_tube": ["rod", "tube"], "stacked": ["cylinder", "loft", "block"], "l_shape": ["foot", "leg"]}
WITH_VTU = {"cylinder", "rod_in_tube", "stacked"}


def case(fn):
    CASES[fn.__name__] = fn
    return fn


class Ctx:
    def __init__(self, cli, examples, tmp):
        self.cli, self.examples, self.tmp = cli, examples, tmp

    def cad(self, stem):
        return os.path.join(self.examples, "cad", stem + ".step")

    def path(self, name):
        return os.path.join(self.tmp, name)

    def write(self, name, text, mode="w"):
        with open(self.path(name), mode) as f:
            f.write(text)
        return self.path(name)

    def run(self, *args, timeout=300):
        p = subprocess.run([self.cli, *args], cwd=self.tmp, capture_output=True, text=True, timeout=timeout)
        return p.returncode, p.stdout, p.stderr


def check(cond, what):
    if not cond:
        raise AssertionError(what)


def have_gmsh_module(ctx):
    """False when the CLI was built without the Gmsh module (it then refuses every CAD file)."""
    rc, out, err = ctx.run("sweep", ctx.cad("cylinder"), "--dry-run")
    return not (rc != 0 and "needs the Gmsh module" in err)


def read_meshio(path):
    import meshio
    with contextlib.redirect_stdout(io.StringIO()):  # meshio prints a blank line
        return meshio.read(path)


def gmsh_groups(path):
    """Physical groups as Gmsh's own reader sees them: {(dim, name): element count}."""
    import gmsh
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        groups = {}
        for dim, tag in gmsh.model.getPhysicalGroups():
            n = 0
            for e in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                _, tags, _ = gmsh.model.mesh.getElements(dim, e)
                n += sum(len(t) for t in tags)
            groups[(dim, gmsh.model.getPhysicalName(dim, tag))] = n
        return groups
    finally:
        gmsh.finalize()


def min_corner_volume(points, hexes):
    """The smallest of the 8 corner tetrahedra of each hex (numpy), independent of the library."""
    import numpy as np
    p = points[hexes]
    corners = [(0, 1, 3, 4), (1, 2, 0, 5), (2, 3, 1, 6), (3, 0, 2, 7), (4, 7, 5, 0), (5, 4, 6, 1), (6, 5, 7, 2),
               (7, 6, 4, 3)]
    vols = [np.einsum("ij,ij->i", p[:, b] - p[:, a], np.cross(p[:, c] - p[:, a], p[:, d] - p[:, a])) / 6.0
            for a, b, c, d in corners]
    return np.min(np.array(vols), axis=0)


def sweep_example(ctx, stem, ext="msh", extra=()):
    out, rep = ctx.path(f"{stem}.{ext}"), ctx.path(f"{stem}.{ext}.json")
    rc, stdout, err = ctx.run("sweep", ctx.cad(stem), "-o", out, "--report", rep, "-q", *extra)
    check(rc == 0, f"{stem}: exit {rc}: {err}")
    check(os.path.exists(out) and os.path.exists(rep), f"{stem}: outputs {os.listdir(ctx.tmp)}")
    return out, json.load(open(rep))


def readback(ctx, stem):
    import numpy as np
    if not have_gmsh_module(ctx):
        return SKIP
    out, report = sweep_example(ctx, stem)
    cls = report["classification"]
    vols = report["volumes"]
    H, N = report["hexes"]["hexes"], report["hexes"]["nodes"]
    names = [v["name"] for v in cls["volumes"]]
    check(len(vols) == len(names), f"{stem}: {len(vols)} volume reports for {names}")
    for v in vols:
        check(v["hexes"] == v["source_quads"] * v["layers"],
              f"{stem} {v['name']}: {v['hexes']} hexes != {v['source_quads']} quads x {v['layers']} layers")
    check(sum(v["hexes"] for v in vols) == H, f"{stem}: volume hexes do not add up to {H}")
    faces = {f["face"]: f["name"] for f in cls["faces"]}
    check(len(faces) > 0, f"{stem}: no faces in the report")

    # Gmsh's own reader: one physical surface per CAD face, three per volume, the hexes.
    g = gmsh_groups(out)
    surfaces = {n: c for (d, n), c in g.items() if d == 2}
    want = set(faces.values()) | {f"{n}_{w}" for n in names for w in ("source", "target", "side")}
    check(set(surfaces) == want, f"{stem}: physical surfaces {sorted(surfaces)}, expected {sorted(want)}")
    for v in vols:
        for w in ("source", "target"):
            check(surfaces[f"{v['name']}_{w}"] == v["source_quads"],
                  f"{stem}: {v['name']}_{w} has {surfaces[v['name'] + '_' + w]} quads, not {v['source_quads']}")
        # The source and target CAD faces' groups hold (at least: a shared cap is one group) those quads.
        check(surfaces[faces[v["source"]]] == v["source_quads"], f"{stem}: source face group of {v['name']}")
        check(surfaces[faces[v["target"]]] == v["source_quads"], f"{stem}: target face group of {v['name']}")
    side_total = sum(surfaces[f"{n}_side"] for n in names)
    linking = {f for v in cls["volumes"] for f in v["linking"]}
    shared_linking = [f for f in linking if sum(f in v["linking"] for v in cls["volumes"]) > 1]
    check(sum(surfaces[faces[f]] for f in linking) + sum(surfaces[faces[f]] for f in shared_linking) == side_total,
          f"{stem}: the linking faces' groups do not make up the side groups")
    hexes_in_groups = sum(c for (d, n), c in g.items() if d == 3)
    check(hexes_in_groups == H, f"{stem}: physical volumes hold {hexes_in_groups} hexes, the mesh {H}")
    if len(names) == 1:
        check(g.get((3, names[0])) == H, f"{stem}: physical volume named '{names[0]}' with {H} hexes: {g}")

    # meshio: the same counts, the groups as cell sets, block ids per volume, nothing inverted.
    m = read_meshio(out)
    hexes = np.concatenate([c.data for c in m.cells if c.type == "hexahedron"])
    check(len(hexes) == H and len(m.points) == N, f"{stem}: meshio reads {len(hexes)} hexes, {len(m.points)} nodes")
    check(want <= set(m.cell_sets), f"{stem}: meshio cell sets {sorted(m.cell_sets)}")
    mv = min_corner_volume(m.points, hexes)
    check(mv.min() > 0, f"{stem}: {int((mv <= 0).sum())} hexes with a non-positive corner tetrahedron")
    if len(names) > 1:
        blocks = np.concatenate([b for c, b in zip(m.cells, m.cell_data["block"]) if c.type == "hexahedron"])
        for i, v in enumerate(cls["volumes"]):
            n = next(r["hexes"] for r in vols if r["volume"] == v["volume"])
            check(int((blocks == i).sum()) == n, f"{stem}: block {i} ('{v['name']}') has {(blocks == i).sum()} hexes, not {n}")

    if stem in WITH_VTU:
        outv, rv = sweep_example(ctx, stem, "vtu")
        mv = read_meshio(outv)
        hv = np.concatenate([c.data for c in mv.cells if c.type == "hexahedron"])
        check(len(hv) == H and len(mv.points) == N, f"{stem}.vtu: meshio reads {len(hv)} hexes, {len(mv.points)} nodes")
        check(np.abs(mv.points - m.points).max() < 1e-12, f"{stem}.vtu: points differ from the .msh")
        check((hv == hexes).all(), f"{stem}.vtu: hexes differ from the .msh")
        layer = np.concatenate(mv.cell_data["layer"])
        check(int(layer.max()) == max(v["layers"] for v in vols) - 1, f"{stem}.vtu: layer data")
        # The face groups: quads after the hexes, named by face_group_names as the .msh's physical surfaces.
        raw = bytes(int(x) for x in mv.field_data.get("face_group_names", []))
        vnames = [n.decode() for n in raw.split(b"\0")[:-1]]
        check(sorted(vnames) == sorted(surfaces), f"{stem}.vtu: face_group_names {sorted(vnames)}, the .msh's "
              f"physical surfaces {sorted(surfaces)}")
        fg = [(c.type, g) for c, g in zip(mv.cells, mv.cell_data.get("face_group", []))]
        per = {}
        for t, g in fg:
            check(t == "quad" or (g == -1).all(), f"{stem}.vtu: {t} cells with a face_group")
            for k in (g if t == "quad" else []):
                per[vnames[int(k)]] = per.get(vnames[int(k)], 0) + 1
        check(per == {n: c for n, c in surfaces.items() if c},
              f"{stem}.vtu: quads per face group {per}, the .msh's {surfaces}")
        if len(names) > 1:
            b = np.concatenate([x for c, x in zip(mv.cells, mv.cell_data["block"]) if c.type == "hexahedron"])
            check(sorted(set(b.tolist())) == list(range(len(names))), f"{stem}.vtu: block ids {set(b.tolist())}")
            for i, v in enumerate(cls["volumes"]):
                n = next(r["hexes"] for r in vols if r["volume"] == v["volume"])
                check(int((b == i).sum()) == n, f"{stem}.vtu: block {i} has {(b == i).sum()} hexes, not {n}")
    return 0


def volume_groups(ctx, stem):
    """One physical volume per CAD volume, named by it, holding that volume's hexes (and the same
    in meshio's cell sets)."""
    if not have_gmsh_module(ctx):
        return SKIP
    out, report = sweep_example(ctx, stem)
    g = gmsh_groups(out)
    volumes = {n: c for (d, n), c in g.items() if d == 3}
    expected = {v["name"]: v["hexes"] for v in report["volumes"]}
    check(set(expected) == set(ASSEMBLIES[stem]), f"{stem}: volume names {sorted(expected)}")
    check(volumes == expected, f"{stem}: physical volumes {volumes}, expected {expected}")
    m = read_meshio(out)
    for n, count in expected.items():
        check(n in m.cell_sets, f"{stem}: meshio has no cell set '{n}'")
        got = sum(len(c) for c, cell in zip(m.cell_sets[n], m.cells) if cell.type == "hexahedron")
        check(got == count, f"{stem}: meshio cell set '{n}' has {got} hexes, not {count}")
    return 0


for _stem in EXAMPLES:
    CASES[f"readback_{_stem}"] = (lambda s: lambda ctx: readback(ctx, s))(_stem)
for _stem in ASSEMBLIES:
    CASES[f"volume_groups_{_stem}"] = (lambda s: lambda ctx: volume_groups(ctx, s))(_stem)


@case
def no_cad_names(ctx):
    """--no-cad-names (and "geometry": {"names": false}): the same classification and the same mesh,
    node for node and hex for hex, with the volumes named volume_<tag>; refused for a planar spec."""
    import numpy as np
    if not have_gmsh_module(ctx):
        return SKIP
    named, rn = sweep_example(ctx, "pin_array")
    os.rename(named, ctx.path("named.msh"))
    plain, rp = sweep_example(ctx, "pin_array", extra=("--no-cad-names",))
    ca, cb = rn["classification"], rp["classification"]
    check(len(ca["volumes"]) == len(cb["volumes"]) == 12, "pin_array: 12 volumes")
    for a, b in zip(ca["volumes"], cb["volumes"]):
        check(b["name"] == f"volume_{a['volume']}", f"without names, volume {a['volume']} is '{b['name']}'")
        check(not a["name"].startswith("volume_"), f"with names, volume {a['volume']} is '{a['name']}'")
        for k in ("volume", "source", "target", "linking", "layers"):
            check(a[k] == b[k], f"volume {a['volume']}: {k} {a[k]} with names, {b[k]} without")
    ma, mb = read_meshio(ctx.path("named.msh")), read_meshio(plain)
    check(np.array_equal(ma.points, mb.points), "the nodes differ without names")
    ha = np.concatenate([c.data for c in ma.cells if c.type == "hexahedron"])
    hb = np.concatenate([c.data for c in mb.cells if c.type == "hexahedron"])
    check(np.array_equal(ha, hb), "the hexes differ without names")
    names = {v["name"] for v in cb["volumes"]}
    check(names <= set(mb.cell_sets), f"meshio's cell sets {sorted(mb.cell_sets)} lack {sorted(names)}")
    # The spec's key does the same; a planar spec refuses the flag.
    ctx.write("spec.json", json.dumps({"geometry": {"file": ctx.cad("pin_array"), "names": False}}))
    rc, out, err = ctx.run("sweep", "spec.json", "--dry-run")
    check(rc == 0 and "'volume_1'" in out, f"spec with names false: exit {rc}: {out[:300]} {err}")
    ctx.write("bad.json", json.dumps({"geometry": {"file": ctx.cad("pin_array"), "names": "no"}}))
    rc, out, err = ctx.run("sweep", "bad.json", "--dry-run")
    check(rc == 1 and "geometry.names" in err, f"names: \"no\": exit {rc}: {err}")
    planar = os.path.join(ctx.examples, "sweep_circle_to_square.json")
    rc, out, err = ctx.run("sweep", planar, "-o", ctx.path("p.msh"), "--no-cad-names")
    check(rc == 1 and "--no-cad-names" in err, f"planar spec with --no-cad-names: exit {rc}: {err}")
    return 0


@case
def names_note(ctx):
    """The report's notes say where the volumes' names came from: the STEP file's product structure,
    or Gmsh's labels with the reason (a layer assignment the reader does not follow); the summary
    prints the same note."""
    if not have_gmsh_module(ctx):
        return SKIP
    _, r = sweep_example(ctx, "rod_in_tube")
    check(r["notes"][:1] == ["volume names: from the STEP file's product structure"], f"notes {r['notes']}")
    check([v["name"] for v in r["volumes"]] == ["rod", "tube"], f"names {[v['name'] for v in r['volumes']]}")
    text = open(ctx.cad("rod_in_tube")).read()
    end = "ENDSEC;\nEND-ISO-10303-21;"
    check(end in text, "rod_in_tube.step does not end as expected")
    ctx.write("layered.step", text.replace(end, "#900 = PRESENTATION_LAYER_ASSIGNMENT('layer','',(#37));\n" + end))
    rc, out, err = ctx.run("sweep", "layered.step", "-o", "layered.msh", "--report", "layered.json")
    check(rc == 0, f"layered: exit {rc}: {err}")
    notes = json.load(open(ctx.path("layered.json")))["notes"]
    check(notes and notes[0].startswith("volume names: from Gmsh's labels, not the product structure: ")
          and "PRESENTATION_LAYER_ASSIGNMENT" in notes[0], f"layered: notes {notes}")
    check(f"note          {notes[0]}" in out, f"the summary lacks the note: {out}")
    return 0


# ---- bad input ----------------------------------------------------------------------------------
def expect_failure(ctx, args, code, *messages):
    """Runs into the empty folder out/; checks the exit code, that stderr names each message part
    and that out/ stays empty."""
    os.makedirs(ctx.path("out"), exist_ok=True)
    rc, out, err = ctx.run(*args)
    check(rc == code, f"exit code {rc}, expected {code}; stderr: {err!r}")
    check(err.startswith("rigidsweep: "), f"stderr does not start with 'rigidsweep: ': {err!r}")
    for m in messages:
        check(m in err, f"stderr lacks {m!r}: {err!r}")
    check("internal error" not in err, f"an internal error: {err!r}")
    left = os.listdir(ctx.path("out"))
    check(left == [], f"files left behind after a failure: {left}")
    return err


OUT = ["-o", "out/part.msh", "--report", "out/part.json"]


@case
def missing_step(ctx):
    if not have_gmsh_module(ctx):
        return SKIP
    expect_failure(ctx, ["sweep", "no_such_part.step", *OUT], 3, "no_such_part.step")
    ctx.write("spec.json", json.dumps({"geometry": {"file": "gone.step"}}))
    expect_failure(ctx, ["sweep", "spec.json", *OUT], 3, "gone.step")


@case
def corrupt_step(ctx):
    if not have_gmsh_module(ctx):
        return SKIP
    ctx.write("garbage.step", bytes(range(256)) * 20 + b"\x00\xff not a STEP file", "wb")
    expect_failure(ctx, ["sweep", "garbage.step", *OUT], 1, "garbage.step")
    ctx.write("truncated.step", open(ctx.cad("cylinder")).read()[:1500])
    expect_failure(ctx, ["sweep", "truncated.step", *OUT], 1, "truncated.step")
    ctx.write("empty.step", "")
    expect_failure(ctx, ["sweep", "empty.step", *OUT], 1, "empty.step")


@case
def empty_model(ctx):
    """A STEP file with a surface and no solid (written by Gmsh's Python API)."""
    if not have_gmsh_module(ctx):
        return SKIP
    script = ("import gmsh, sys\n"
              "gmsh.initialize()\n"
              "gmsh.option.setNumber('General.Terminal', 0)\n"
              "gmsh.model.occ.addRectangle(0, 0, 0, 1, 1)\n"
              "gmsh.model.occ.synchronize()\n"
              "gmsh.write(sys.argv[1])\n"
              "gmsh.finalize()\n")
    p = subprocess.run([sys.executable, "-c", script, ctx.path("flat.step")], capture_output=True, text=True)
    check(p.returncode == 0 and os.path.exists(ctx.path("flat.step")), f"making flat.step: {p.stderr}")
    expect_failure(ctx, ["sweep", "flat.step", *OUT], 1, "flat.step", "no solid")
    expect_failure(ctx, ["sweep", "flat.step", "--dry-run", "--report", "out/c.json"], 1, "flat.step")


@case
def box_boss(ctx):
    """Not sweepable: the message names the volume and the face with two loops (face 2, y = 0)."""
    if not have_gmsh_module(ctx):
        return SKIP
    err = expect_failure(ctx, ["sweep", ctx.cad("box_boss"), *OUT], 1, "box_boss.step", "'box_boss'",
                         "cannot be swept", "face 2 ")
    # The pair a person would try (the ends x = 0 and x = 2) fails on the same face.
    ctx.write("spec.json", json.dumps({"geometry": {"file": ctx.cad("box_boss")},
                                       "volumes": {"box_boss": {"source": 1, "target": 6}}}))
    err = expect_failure(ctx, ["sweep", "spec.json", *OUT], 1, "'box_boss'", "face 2 ", "2 boundary loops")
    rc, out, err = ctx.run("sweep", ctx.cad("box_boss"), "--dry-run")
    check(rc == 1 and "box_boss" in out + err, f"--dry-run: exit {rc}: {err}")


@case
def missing_face(ctx):
    if not have_gmsh_module(ctx):
        return SKIP
    ctx.write("spec.json", json.dumps({"geometry": {"file": ctx.cad("cylinder")},
                                       "volumes": {"cylinder": {"source": 42}}}))
    expect_failure(ctx, ["sweep", "spec.json", *OUT], 1, "'42'", "cylinder")
    ctx.write("spec.json", json.dumps({"geometry": {"file": ctx.cad("cylinder")},
                                       "volumes": {"cylinder": {"source": 3, "target": "lid"}}}))
    expect_failure(ctx, ["sweep", "spec.json", *OUT], 1, "'lid'")
    ctx.write("spec.json", json.dumps({"geometry": {"file": ctx.cad("rod_in_tube")},
                                       "volumes": {"shaft": {"layers": 4}}}))
    expect_failure(ctx, ["sweep", "spec.json", *OUT], 1, "'shaft'")


@case
def layer_conflict(ctx):
    """rod_in_tube: 10 layers for the rod and 20 for the tube cannot agree (shared side face)."""
    if not have_gmsh_module(ctx):
        return SKIP
    ctx.write("spec.json", json.dumps({"geometry": {"file": ctx.cad("rod_in_tube")},
                                       "volumes": {"rod": {"layers": 10}, "tube": {"layers": 20}}}))
    expect_failure(ctx, ["sweep", "spec.json", *OUT], 1, "'rod'", "'tube'", "10", "20", "face 1")
    # Agreeing counts and faces by tag are honoured.
    ctx.write("ok.json", json.dumps({"geometry": {"file": ctx.cad("rod_in_tube")}, "size": 0.1,
                                     "volumes": {"rod": {"source": 3, "target": 2, "layers": 12},
                                                 "2": {"layers": 12}}}))
    rc, out, err = ctx.run("sweep", "ok.json", "-o", "ok.msh", "--report", "ok.json.out", "-q")
    check(rc == 0, f"agreeing layers: exit {rc}: {err}")
    r = json.load(open(ctx.path("ok.json.out")))
    check([v["layers"] for v in r["volumes"]] == [12, 12], f"layers {[v['layers'] for v in r['volumes']]}")
    rod = next(v for v in r["volumes"] if v["name"] == "rod")
    check((rod["source"], rod["target"]) == (3, 2), f"rod swept {rod['source']} -> {rod['target']}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--examples", required=True)
    ap.add_argument("case", nargs="?")
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args()
    if a.list or not a.case:
        print("\n".join(CASES))
        return 0
    tmp = tempfile.mkdtemp(prefix=f"rigidsweep_cad_{a.case}_")
    try:
        rc = CASES[a.case](Ctx(os.path.abspath(a.cli), os.path.abspath(a.examples), tmp)) or 0
    except AssertionError as e:
        print(f"FAIL {a.case}: {e}")
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{'SKIP' if rc == SKIP else 'ok'} {a.case}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
