#!/usr/bin/python3
"""Build the CAD example models for rigidsweep's CAD sweep with the Gmsh OCC API and write them as STEP.

    /usr/bin/python3 examples/cad/make_cad_examples.py OUTDIR [--pins N]
    /usr/bin/python3 examples/cad/make_cad_examples.py OUTDIR --grid NX NY   # pin_grid_NXxNY.step only

Needs Debian's python3-gmsh (4.8, OpenCASCADE kernel), not a pip/pyenv Python. Writes to OUTDIR
the 9 fixed examples (cylinder, loft_circle_square, revolve, bent_pipe, domed_cylinder,
plate_hole_loft, rod_in_tube, stacked, box_boss; see README.md) and, with --pins N, also
pins_block_N.step (a block with N pins through it: N+1 volumes).

Gmsh's STEP writer (AP214) does not write entity names: every part gets the product name
"Open CASCADE STEP translator 7.6 1.K". After writing, each file is read back, each imported
volume is matched to the volume it came from (mass, centre of mass, bounding box), and the file
is edited: the PRODUCT of each part and the id of its NEXT_ASSEMBLY_USAGE_OCCURRENCE become the
volume's name, the root PRODUCT the file's stem, so that gmsh.model.getEntityName(3, tag) after
importShapes returns "Shapes/<stem>/<name>/<name>" ("Shapes/<name>" for a single-volume file,
which has no assembly). The MANIFOLD_SOLID_BREP name, which Gmsh's importer does not read, is set
to the volume's name too, for other readers.
"""
import math
import os
import re
import sys
import time

import gmsh

occ = gmsh.model.occ


# ---------------------------------------------------------------- helpers

def arc_circle_wire(cx, cy, z, r, angles_deg):
    """A closed wire: a circle of centre (cx, cy, z), radius r, made of arcs between the given angles."""
    c = occ.addPoint(cx, cy, z)
    pts = [occ.addPoint(cx + r * math.cos(math.radians(a)), cy + r * math.sin(math.radians(a)), z)
           for a in angles_deg]
    arcs = [occ.addCircleArc(pts[i], c, pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    occ.remove([(0, c)])
    return occ.addWire(arcs, checkClosed=True)


def polygon_wire(xyz):
    """A closed wire through the given points (in order)."""
    pts = [occ.addPoint(*p) for p in xyz]
    lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    return occ.addWire(lines, checkClosed=True)


def square_xyz(cx, cy, z, side):
    """The 4 corners of an axis-aligned square, starting at the 45 degree corner, counter-clockwise."""
    h = side / 2
    return [(cx + h, cy + h, z), (cx - h, cy + h, z), (cx - h, cy - h, z), (cx + h, cy - h, z)]


CORNERS = [45, 135, 225, 315]


def volumes():
    return [t for _, t in occ.getEntities(3)]


# ---------------------------------------------------------------- the models
# Each builder adds its shapes to the current model and returns {volume tag: name}.

def cylinder():
    return {occ.addCylinder(0, 0, 0, 0, 0, 2, 0.5): "cylinder"}


def loft_circle_square():
    w0 = arc_circle_wire(0, 0, 0, 0.5, CORNERS)
    w1 = polygon_wire(square_xyz(0, 0, 1.5, 1.2))
    v = occ.addThruSections([w0, w1], makeSolid=True, makeRuled=True)
    return {v[0][1]: "loft"}


def twisted_loft(twist_deg=75.0, n=4):
    """A square section turned by twist_deg along z in [0, 2], lofted smoothly through n + 1 sections."""
    wires = []
    for k in range(n + 1):
        a = math.radians(twist_deg * k / n)
        z = 2.0 * k / n
        pts = [(0.5 * math.cos(a + math.radians(c)) * math.sqrt(2), 0.5 * math.sin(a + math.radians(c)) * math.sqrt(2), z)
               for c in CORNERS]
        wires.append(polygon_wire(pts))
    v = occ.addThruSections(wires, makeSolid=True, makeRuled=False)
    return {v[0][1]: "twisted"}


def revolve():
    pts = [occ.addPoint(*p) for p in [(1, 0, 0), (1.6, 0, 0), (1.6, 0, 0.4), (1, 0, 0.4)]]
    lines = [occ.addLine(pts[i], pts[(i + 1) % 4]) for i in range(4)]
    s = occ.addPlaneSurface([occ.addCurveLoop(lines)])
    out = occ.revolve([(2, s)], 0, 0, 0, 0, 0, 1, math.pi / 2)
    return {[t for d, t in out if d == 3][0]: "revolved"}


def bent_pipe(n=5):
    """Circles along a quarter arc of radius 3 (centre (3,0,0), in the x-z plane), perpendicular to it."""
    wires = []
    for i in range(n):
        th = (math.pi / 2) * i / (n - 1)
        r = 0.5 - 0.2 * i / (n - 1)
        c = occ.addCircle(0, 0, 0, r)
        occ.rotate([(1, c)], 0, 0, 0, 0, 1, 0, th)  # z axis -> arc tangent (sin th, 0, cos th)
        occ.translate([(1, c)], 3 - 3 * math.cos(th), 0, 3 * math.sin(th))
        wires.append(occ.addWire([c]))
    v = occ.addThruSections(wires, makeSolid=True, makeRuled=False)
    return {v[0][1]: "pipe"}


def pipe_line_arc_line():
    """A disc r 0.3 swept along a line (z 0..1), a quarter arc of radius 1 and a line (x 1..2.5 at z 2):
    occ.addPipe makes three side faces stacked along the path (three bands of linking faces)."""
    p = [occ.addPoint(*q) for q in [(0, 0, 0), (0, 0, 1), (1, 0, 1), (1, 0, 2), (2.5, 0, 2)]]
    wire = occ.addWire([occ.addLine(p[0], p[1]), occ.addCircleArc(p[1], p[2], p[3]), occ.addLine(p[3], p[4])])
    out = occ.addPipe([(2, occ.addDisk(0, 0, 0, 0.3, 0.3))], wire)
    return {out[0][1]: "elbow"}


def domed_cylinder():
    """Cylinder r 0.5, z in [0, 1.5], and the cap of a sphere r 0.8 meeting it along the top circle.

    The sphere is turned so that its poles lie on the y axis and its seam meridian points down:
    the cap (around +z) then contains neither a pole nor the seam."""
    zc = 1.5 - math.sqrt(0.8 ** 2 - 0.5 ** 2)
    sph = occ.addSphere(0, 0, 0, 0.8)
    occ.rotate([(3, sph)], 0, 0, 0, 1, 0, 0, math.pi / 2)  # axis z -> -y
    occ.rotate([(3, sph)], 0, 0, 0, 0, 1, 0, math.pi / 2)  # seam (+x) -> -z
    occ.translate([(3, sph)], 0, 0, zc)
    # (sphere + everything below z = 1.5) cut down to a cylinder; fusing the cylinder with the
    # cap (sphere above z = 1.5) instead gives a broken solid with this turned sphere in OCC 7.6.
    below = occ.addBox(-1, -1, -1, 2, 2, 2.5)
    body, _ = occ.fuse([(3, sph)], [(3, below)])
    tall = occ.addCylinder(0, 0, 0, 0, 0, 2.5, 0.5)
    occ.rotate([(3, tall)], 0, 0, 0, 0, 0, 1, -math.pi / 2)  # its seam at -y, where the cap circle's vertex is
    out, _ = occ.intersect([(3, tall)], body)
    return {out[0][1]: "domed"}


def plate_hole_loft():
    outer = occ.addThruSections([polygon_wire(square_xyz(0, 0, 0, 2)), polygon_wire(square_xyz(0, 0, 0.8, 2))],
                                makeSolid=True, makeRuled=True)
    hole = occ.addThruSections([arc_circle_wire(0, 0, 0, 0.3, CORNERS), polygon_wire(square_xyz(0.3, 0.2, 0.8, 0.6))],
                               makeSolid=True, makeRuled=True)
    out, _ = occ.cut(outer, hole)
    return {out[0][1]: "plate"}


def rod_in_tube():
    rod = occ.addCylinder(0, 0, 0, 0, 0, 2, 0.4)
    outer = occ.addCylinder(0, 0, 0, 0, 0, 2, 0.8)
    occ.fragment([(3, rod)], [(3, outer)])
    occ.synchronize()
    return {t: ("rod" if gmsh.model.getBoundingBox(3, t)[3] < 0.6 else "tube") for t in volumes()}


def l_shape():
    """An L-shaped part cut into two sweepable blocks: a foot 2 x 1 x 1 and a leg 1 x 1 x 1 on it."""
    foot = occ.addBox(0, 0, 0, 2, 1, 1)
    leg = occ.addBox(0, 0, 1, 1, 1, 1)
    occ.fragment([(3, foot)], [(3, leg)])
    occ.synchronize()
    return {t: ("leg" if gmsh.model.getBoundingBox(3, t)[2] > 0.5 else "foot") for t in volumes()}


def stacked():
    cyl = occ.addCylinder(0, 0, 0, 0, 0, 1, 0.5)
    occ.rotate([(3, cyl)], 0, 0, 0, 0, 0, 1, math.pi / 4)  # its seam at 45 degrees, on an arc end
    loft = occ.addThruSections([arc_circle_wire(0, 0, 1, 0.5, CORNERS), polygon_wire(square_xyz(0, 0, 1.8, 0.9))],
                               makeSolid=True, makeRuled=True)
    block = occ.addBox(-0.45, -0.45, 1.8, 0.9, 0.9, 0.7)
    occ.fragment([(3, cyl)], loft + [(3, block)])
    occ.synchronize()
    names = {}
    for t in volumes():
        z = occ.getCenterOfMass(3, t)[2]
        names[t] = "cylinder" if z < 1 else ("loft" if z < 1.8 else "block")
    return names


def box_boss():
    box = occ.addBox(0, 0, 0, 2, 1, 1)
    boss = occ.addCylinder(1, 0, 0.5, 0, -0.3, 0, 0.2)  # on the long side face y = 0
    out, _ = occ.fuse([(3, box)], [(3, boss)])
    return {out[0][1]: "box_boss"}


def pin_array(pitch=1.6):
    """Six groups of touching volumes that touch no other group (docs/MPI.md): a 2 x 2 array of
    rod-in-tube pairs (rod r 0.3, tube r 0.3..0.6, z 0..1.5) and 2 columns of two stacked
    cylinders (r 0.5, z 0..0.75 and 0.75..1.5), in a row beside them: 12 volumes."""
    names = {}
    for i in range(2):
        for j in range(2):
            x, y = i * pitch, j * pitch
            rod = occ.addCylinder(x, y, 0, 0, 0, 1.5, 0.3)
            tube = occ.addCylinder(x, y, 0, 0, 0, 1.5, 0.6)
            out, m = occ.fragment([(3, rod)], [(3, tube)])
            occ.synchronize()
            for d, t in out:
                names[t] = f"rod_{i}_{j}" if occ.getMass(3, t) < math.pi * 0.3 ** 2 * 1.5 * 1.01 else f"tube_{i}_{j}"
    for k in range(2):
        x, y = 2 * pitch, k * pitch
        lower = occ.addCylinder(x, y, 0, 0, 0, 0.75, 0.5)
        upper = occ.addCylinder(x, y, 0.75, 0, 0, 0.75, 0.5)
        out, m = occ.fragment([(3, lower)], [(3, upper)])
        occ.synchronize()
        for d, t in out:
            names[t] = f"column_{k}_{'lower' if occ.getCenterOfMass(3, t)[2] < 0.75 else 'upper'}"
    return names


def pin_array_bad(pitch=1.6):
    """Two rod-in-tube pairs and, apart from them, the box with a boss (not sweepable): 5 volumes in
    3 groups, for the failure across MPI ranks (docs/MPI.md)."""
    names = {}
    for i in range(2):
        rod = occ.addCylinder(i * pitch, 0, 0, 0, 0, 1.5, 0.3)
        tube = occ.addCylinder(i * pitch, 0, 0, 0, 0, 1.5, 0.6)
        out, m = occ.fragment([(3, rod)], [(3, tube)])
        occ.synchronize()
        for d, t in out:
            names[t] = f"rod_{i}" if occ.getMass(3, t) < math.pi * 0.3 ** 2 * 1.5 * 1.01 else f"tube_{i}"
    box = occ.addBox(2 * pitch - 1, 0, 0, 2, 1, 1)
    boss = occ.addCylinder(2 * pitch, 0, 0.5, 0, -0.3, 0, 0.2)
    out, _ = occ.fuse([(3, box)], [(3, boss)])
    occ.synchronize()
    names[out[0][1]] = "box_boss"
    return names


def pin_grid(nx, ny, pitch=1.0, r=0.3, height=1.0):
    """nx x ny separate pins (cylinders r, full height, pitch apart): nx * ny volumes, each its own
    group (the MPI benchmark, bench/mpi_assembly.sh; not committed)."""
    names = {}
    for i in range(nx):
        for j in range(ny):
            names[occ.addCylinder(i * pitch, j * pitch, 0, 0, 0, height, r)] = f"pin_{i}_{j}"
    return names


def pins_block(n, pitch=1.2, r=0.3, height=2.0):
    """A block with n pins (radius r, full height) on a square-ish grid; fragmented: n + 1 volumes."""
    nx = math.ceil(math.sqrt(n))
    ny = math.ceil(n / nx)
    block = occ.addBox(0, 0, 0, nx * pitch, ny * pitch, height)
    pins = []
    for k in range(n):
        i, j = k % nx, k // nx
        p = occ.addCylinder((i + 0.5) * pitch, (j + 0.5) * pitch, 0, 0, 0, height, r)
        pins.append((3, p))
    t0 = time.time()
    occ.fragment([(3, block)], pins)
    occ.synchronize()
    dt = time.time() - t0
    print(f"pins_block_{n}: {nx} x {ny} grid, block {nx * pitch:g} x {ny * pitch:g} x {height:g}, "
          f"fragment + synchronize {dt:.2f} s")
    names = {}
    for t in volumes():
        x, y, _ = occ.getCenterOfMass(3, t)
        i, j = int(x // pitch), int(y // pitch)
        names[t] = "block" if occ.getMass(3, t) > 2 * math.pi * r * r * height else f"pin_{i}_{j}"
    return names


# ---------------------------------------------------------------- writing and naming

ENTITY_RE = re.compile(r"^#(\d+) = (\w+)\((.*?)\);\s*$", re.M | re.S)


def step_entities(text):
    """{id: (type, argument text)} of the simple entities of a STEP file."""
    return {int(m.group(1)): (m.group(2), m.group(3)) for m in ENTITY_RE.finditer(text)}


def refs(args):
    return [int(r) for r in re.findall(r"#(\d+)", args)]


def volume_key(tag):
    return [occ.getMass(3, tag)] + list(occ.getCenterOfMass(3, tag)) + list(gmsh.model.getBoundingBox(3, tag))


def write_named(path, names):
    """Write the current model to path, then put the volume names into the STEP file.

    PRODUCT (id and name) of each part: the volume's name; of the root (assembly): the file's stem;
    NEXT_ASSEMBLY_USAGE_OCCURRENCE id: the part's name; MANIFOLD_SOLID_BREP: the part's name."""
    occ.synchronize()
    keys = {t: volume_key(t) for t in names}
    gmsh.write(path)

    # Read it back: which imported part (by its default product name) is which volume?
    current = gmsh.model.getCurrent()
    gmsh.model.add("readback")
    occ.importShapes(path)
    occ.synchronize()
    part_name = {}  # default product name -> volume name
    for _, t in occ.getEntities(3):
        k = volume_key(t)
        best = min(keys, key=lambda s: math.dist(k, keys[s]))
        assert math.dist(k, keys[best]) < 1e-4 * max(1.0, max(map(abs, k))), (path, t, best)
        part_name[gmsh.model.getEntityName(3, t).split("/")[-1]] = names[best]
    gmsh.model.remove()
    gmsh.model.setCurrent(current)
    assert sorted(part_name.values()) == sorted(names.values()), (path, part_name)

    text = open(path).read()
    ent = step_entities(text)
    product = {i: re.match(r"'([^']*)'", a).group(1) for i, (ty, a) in ent.items() if ty == "PRODUCT"}
    roots = {refs(a)[0] for ty, a in ent.values() if ty == "NEXT_ASSEMBLY_USAGE_OCCURRENCE"}
    pd_name = {}  # PRODUCT_DEFINITION id -> new name (a part's: its volume's; the assembly's: the stem)
    for i, (ty, a) in ent.items():
        if ty == "PRODUCT_DEFINITION":
            prod = refs(ent[refs(a)[0]][1])[0]
            pd_name[i] = os.path.splitext(os.path.basename(path))[0] if i in roots else part_name[product[prod]]
    new = {}  # entity id -> new first string argument (and second, for PRODUCT)
    for pd, name in pd_name.items():
        new[refs(ent[refs(ent[pd][1])[0]][1])[0]] = name  # PRODUCT_DEFINITION -> FORMATION -> PRODUCT
    for i, (ty, a) in ent.items():
        if ty == "NEXT_ASSEMBLY_USAGE_OCCURRENCE":
            new[i] = pd_name[refs(a)[1]]
        elif ty == "SHAPE_DEFINITION_REPRESENTATION":
            pds, rep = refs(a)
            for item in refs(ent[rep][1]):
                if ent.get(item, ("",))[0] == "MANIFOLD_SOLID_BREP":
                    new[item] = pd_name[refs(ent[pds][1])[0]]

    def rename(m):
        i, ty, a = int(m.group(1)), m.group(2), m.group(3)
        if i not in new:
            return m.group(0)
        n = 2 if ty == "PRODUCT" else 1
        rest = re.sub(r"^'[^']*'" + r",\s*'[^']*'" * (n - 1), "", a, flags=re.S)
        return "#%d = %s(%s%s);" % (i, ty, ",".join(["'%s'" % new[i]] * n), rest)

    open(path, "w").write(ENTITY_RE.sub(rename, text))


def build(outdir, name, builder, *args):
    gmsh.model.add(name)
    names = builder(*args)
    occ.synchronize()
    for dim in (2, 1, 0):  # drop leftover construction entities (the writer would write them as parts)
        occ.remove([(dim, t) for _, t in gmsh.model.getEntities(dim) if len(gmsh.model.getAdjacencies(dim, t)[0]) == 0])
        occ.synchronize()
    assert sorted(names) == sorted(volumes()), (name, names, volumes())
    path = os.path.join(outdir, name + ".step")
    write_named(path, names)
    gmsh.model.remove()
    print(f"{path}: {len(names)} volume(s): {', '.join(sorted(names.values()))[:200]}")


EXAMPLES = [
    ("cylinder", cylinder), ("loft_circle_square", loft_circle_square), ("revolve", revolve),
    ("bent_pipe", bent_pipe), ("domed_cylinder", domed_cylinder), ("plate_hole_loft", plate_hole_loft),
    ("rod_in_tube", rod_in_tube), ("stacked", stacked), ("box_boss", box_boss), ("twisted_loft", twisted_loft),
    ("l_shape", l_shape), ("pipe_line_arc_line", pipe_line_arc_line), ("pin_array", pin_array),
    ("pin_array_bad", pin_array_bad),
]


def main(argv):
    if not argv or argv[0].startswith("-"):
        sys.exit(__doc__)
    outdir = argv[0]
    pins = [int(a) for a in argv[argv.index("--pins") + 1:argv.index("--pins") + 2]] if "--pins" in argv else []
    grid = [int(a) for a in argv[argv.index("--grid") + 1:argv.index("--grid") + 3]] if "--grid" in argv else []
    only = "--grid" in argv  # the benchmark's model alone
    os.makedirs(outdir, exist_ok=True)
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    for name, builder in ([] if only else EXAMPLES):
        build(outdir, name, builder)
    if grid:
        build(outdir, f"pin_grid_{grid[0]}x{grid[1]}", pin_grid, grid[0], grid[1])
    for n in pins:
        build(outdir, f"pins_block_{n}", pins_block, n)
    gmsh.finalize()


if __name__ == "__main__":
    main(sys.argv[1:])
