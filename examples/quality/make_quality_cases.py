#!/usr/bin/python3
"""Writes the sweep quality cases of issue 15 (examples/quality/README.md) into a folder.

    /usr/bin/python3 examples/quality/make_quality_cases.py [OUTDIR]   (default: this folder)

Each case is a sweep spec NAME.json; the unstructured sources are `source.loops` outlines that the
sweep meshes itself with Gmsh (algorithm 6 + Blossom + one subdivision: every boundary node of a
smooth outline then has k = 2 elements). The structured rectangle is written as rect_40x20.msh
(MSH 2.2 ASCII, a given mesh: its corners have k = 1). CASES below is also read by the tests
(tests/sweep/quality_cases_test.py) and the benchmark (bench/shape_opt.sh): each entry carries the
issue's threshold and the corner ceiling sin(theta / k) expected for it.
Only the standard library: any Python 3 runs it.
"""
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

# 64 points per unit circle (every loop point becomes a Gmsh geometry point) and size 0.05: about
# 6k quads on the unit disk.
CIRCLE_POINTS = 64
SIZE = 0.05
LAYERS = 10
RECT_NX, RECT_NY = 40, 20
RECT_MSH = "rect_40x20.msh"


def circle(r, n, cx=0.0, cy=0.0):
    return [[cx + r * math.cos(2 * math.pi * i / n), cy + r * math.sin(2 * math.pi * i / n)] for i in range(n)]


def rounded_square(half, radius, arc_segments):
    """CCW square of half side `half` whose corners are quarter circles of `radius` (arc_segments
    segments each, so each vertex turns 90/arc_segments degrees: no corner for the sweep)."""
    pts = []
    c = half - radius
    for q, (sx, sy) in enumerate([(1, -1), (1, 1), (-1, 1), (-1, -1)]):
        a0 = -math.pi / 2 + q * math.pi / 2
        for i in range(arc_segments + 1):
            a = a0 + (math.pi / 2) * i / arc_segments
            pts.append([sx * c + radius * math.cos(a), sy * c + radius * math.sin(a)])
    return pts


def star(points, r_outer, r_inner):
    """CCW star, first tip on +y."""
    out = []
    for i in range(2 * points):
        r = r_outer if i % 2 == 0 else r_inner
        a = math.pi / 2 + math.pi * i / points
        out.append([r * math.cos(a), r * math.sin(a)])
    return out


def trapezoid(bottom_half, height, base_angle_deg, y0):
    inset = height / math.tan(math.radians(base_angle_deg))
    return [[-bottom_half, y0], [bottom_half, y0], [bottom_half - inset, y0 + height],
            [-bottom_half + inset, y0 + height]]


def extrude():
    return {"type": "extrude", "direction": [0, 0, 1], "length": 1.0, "layers": LAYERS}


def disk_source():
    return {"loops": [circle(1.0, CIRCLE_POINTS)], "size": SIZE}


SQUARE = [[-1, -1], [1, -1], [1, 1], [-1, 1]]
# The hole of the ring: shrunk (0.6 wide against the source's 0.8) and moved off centre.
OFFSET_HOLE = [[-0.5, -0.3], [-0.5, 0.3], [0.1, 0.3], [0.1, -0.3]]
S45 = math.sin(math.radians(45))
STAR_TIP = 52.535  # five points, inner radius half the outer: the tip's interior angle in degrees

# name -> spec, the threshold on the hex min SJ (None: must fail), the expected worst
# corner ceiling sin(theta / k), and a one-line description.
CASES = {
    "disk_square": dict(
        spec={"source": disk_source(), "target": {"loops": [SQUARE]}, "path": extrude()},
        threshold=0.65, ceiling=S45, what="unstructured disk -> square (4 corners of 90 deg, k = 2)"),
    "disk_rectangle": dict(
        spec={"source": disk_source(), "target": {"loops": [[[-1.25, -0.625], [1.25, -0.625], [1.25, 0.625],
                                                              [-1.25, 0.625]]]}, "path": extrude()},
        threshold=0.65, ceiling=S45, what="unstructured disk -> rectangle 2:1 of about the disk's area (2.5 x 1.25; 90 deg, k = 2)"),
    "disk_rounded_square": dict(
        spec={"source": disk_source(), "target": {"loops": [rounded_square(1.0, 0.3, 8)]}, "path": extrude()},
        threshold=0.65, ceiling=1.0,
        what="unstructured disk -> square with corners rounded at 0.3 of the half side (8 segments "
             "per arc, 11.25 deg turns: no corner)"),
    "ring_square": dict(
        spec={"source": {"loops": [circle(1.0, CIRCLE_POINTS), circle(0.4, CIRCLE_POINTS // 2)], "size": SIZE},
              "target": {"loops": [SQUARE, OFFSET_HOLE]}, "path": extrude()},
        threshold=0.6, ceiling=S45,
        what="unstructured ring (r 0.4 .. 1) -> square with a shrunk, offset square hole (4 corners of "
             "90 deg and 4 reflex of 270 deg, k = 2)"),
    "disk_star": dict(
        spec={"source": disk_source(), "target": {"loops": [star(5, 1.0, 0.5)]}, "path": extrude()},
        threshold=0.4, ceiling=math.sin(math.radians(STAR_TIP / 2)),
        what="unstructured disk -> five-point star, inner radius half the outer (tips 52.54 deg, k = 2)"),
    "rect_trapezoid_revolve": dict(
        spec={"source": {"mesh": RECT_MSH}, "target": {"loops": [trapezoid(1.2, 1.0, 68.0, -0.5)]},
              "path": {"type": "revolve", "axis_point": [-3, 0, 0], "axis_direction": [0, 1, 0],
                       "angle_deg": 90, "layers": LAYERS}},
        threshold=0.7, ceiling=math.sin(math.radians(68)),
        what="structured 40 x 20 rectangle -> trapezoid with base angles 68 deg (k = 1), revolved 90 deg"),
    # Impossible boundaries: the sweep must exit 2 naming an element, and write nothing.
    "impossible_reflex_k1": dict(
        spec={"source": {"mesh": RECT_MSH},
              "target": {"loops": [[[-1, -0.6], [0, -0.2], [1, -0.6], [0, 0.6]]]}, "path": extrude()},
        threshold=None, ceiling=None,
        what="structured rectangle (4 corners with k = 1) -> an arrowhead (3 convex corners and a reflex "
             "one of 233 deg): one corner with a single element is left for the reflex corner"),
    "impossible_hole_outside": dict(
        spec={"source": {"loops": [circle(1.0, CIRCLE_POINTS), circle(0.4, CIRCLE_POINTS // 2)], "size": SIZE},
              "target": {"loops": [SQUARE, [[1.5, -0.3], [1.5, 0.3], [2.1, 0.3], [2.1, -0.3]]]},
              "path": extrude()},
        threshold=None, ceiling=None,
        what="unstructured ring -> square whose hole lies outside the outer outline"),
}


def write_rect_msh(path, nx, ny, lo=(-1.0, -0.5), hi=(1.0, 0.5)):
    """A structured nx x ny quad grid as MSH 2.2 ASCII (one physical surface), CCW quads."""
    nodes = [(lo[0] + (hi[0] - lo[0]) * i / nx, lo[1] + (hi[1] - lo[1]) * j / ny)
             for j in range(ny + 1) for i in range(nx + 1)]
    quads = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            quads.append((a, a + 1, a + nx + 2, a + nx + 1))
    with open(path, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n")
        f.write('$PhysicalNames\n1\n2 1 "source"\n$EndPhysicalNames\n')
        f.write(f"$Nodes\n{len(nodes)}\n")
        for k, (x, y) in enumerate(nodes):
            f.write(f"{k + 1} {x!r} {y!r} 0\n")
        f.write(f"$EndNodes\n$Elements\n{len(quads)}\n")
        for k, q in enumerate(quads):
            f.write(f"{k + 1} 3 2 1 1 {' '.join(str(v + 1) for v in q)}\n")
        f.write("$EndElements\n")


def write_spec(path, name, case):
    spec = {"description": f"issue 15 quality case {name}: {case['what']}", **case["spec"]}
    with open(path, "w") as f:
        json.dump(spec, f, indent=1)
        f.write("\n")


def main(out):
    out = os.path.abspath(out)
    os.makedirs(out, exist_ok=True)
    write_rect_msh(os.path.join(out, RECT_MSH), RECT_NX, RECT_NY)
    for name, case in CASES.items():
        write_spec(os.path.join(out, name + ".json"), name, case)
    print(f"wrote {len(CASES)} specs and {RECT_MSH} to {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else HERE)
