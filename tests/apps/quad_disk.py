"""Test cases of `rigidsweep deform`'s valid results (docs/DEFORM.md "Valid results"), made with Gmsh at
test time and checked independently of the library: an unstructured quad disk (algorithm 6 + Blossom
recombination), region handle files that hold the left cap and turn the right cap, and read-back
checks with meshio (signed corner crosses, handle positions).

Used by tests/apps/deform_valid_test.py, tests/python/test_deform_valid.py and
tests/serve/settle_untangle_test.py (all run with /usr/bin/python3: Debian's python3-gmsh, meshio).
"""
import contextlib
import io
import json
import math

R = 1.0
# Gmsh's mesh size: 0.04 on the unit disk gives about 2300 quads (Gmsh 4.8.4, RandomSeed 1).
SIZE = 0.04
# The cases. `a`: the held region is x < -a·R, the turned one x > a·R; `about`: the centre of the turn.
# "turn120": the right cap turned by 120° about (1.4, 0), the middle of its box; today's paper method leaves
#   inverted quads there, and a valid mesh exists (untangling finds it).
# "overlap": the right half (x > 0.1 R) turned by 120° about the disk's centre, the left half held:
#   the turned half lands on the held one, so the fixed boundary crosses itself: no valid result.
CASES = {
    "turn120": {"a": 0.8, "angle": 120.0, "about": (1.4, 0.0)},
    "overlap120": {"a": 0.1, "angle": 120.0, "about": (0.0, 0.0)},
    "overlap180": {"a": 0.1, "angle": 180.0, "about": (0.0, 0.0)},
}


def make_disk(path, size=SIZE):
    """Writes an unstructured quad disk of radius R (MSH 4.1); returns its quad count."""
    import gmsh
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("disk")
        gmsh.model.occ.addDisk(0, 0, 0, R, R)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)  # Blossom
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.model.mesh.generate(2)
        gmsh.write(path)
        _, tags, _ = gmsh.model.mesh.getElements(2)
        return sum(len(t) for t in tags)
    finally:
        gmsh.finalize()


def handles_json(case):
    c = CASES[case]
    a = c["a"] * R
    return {"handles": [
        {"name": "held", "region": {"box": [-2 * R, -2 * R, -a, 2 * R]}},
        {"name": "turned", "region": {"box": [a, -2 * R, 2 * R, 2 * R]}, "rotate_deg": c["angle"],
         "about": list(c["about"])},
    ]}


def write_handles(path, case):
    with open(path, "w") as f:
        json.dump(handles_json(case), f, indent=1)


def read_mesh(path):
    """(points [(x, y)], faces [tuple]) of a mesh file, read with meshio (triangles and quads)."""
    import meshio
    with contextlib.redirect_stdout(io.StringIO()):  # meshio prints a blank line
        m = meshio.read(path)
    pts = [(float(p[0]), float(p[1])) for p in m.points]
    faces = []
    for block in m.cells:
        if block.type in ("triangle", "quad"):
            faces.extend(tuple(int(v) for v in c) for c in block.data)
    return pts, faces


def signed_area(face, pts):
    s = 0.0
    for k in range(len(face)):
        (x0, y0), (x1, y1) = pts[face[k]], pts[face[(k + 1) % len(face)]]
        s += x0 * y1 - x1 * y0
    return 0.5 * s


def corner_crosses(face, pts):
    out = []
    n = len(face)
    for k in range(n):
        (xa, ya), (xb, yb), (xc, yc) = pts[face[k - 1]], pts[face[k]], pts[face[(k + 1) % n]]
        out.append((xb - xa) * (yc - yb) - (yb - ya) * (xc - xb))
    return out


def inverted(rest, faces, pts):
    """Ids of the faces whose orientation at pts is not that at rest: a triangle's signed area, a
    quad's four corner crosses (each must have the sign of the face's rest area and be nonzero)."""
    bad = []
    for i, f in enumerate(faces):
        s = 1.0 if signed_area(f, rest) > 0 else -1.0
        if any(s * c <= 0 for c in corner_crosses(f, pts)):
            bad.append(i)
    return bad


def min_scaled_corner(rest, faces, pts):
    """Smallest corner cross / (|a||b|) with the rest orientation (< 0 when inverted)."""
    q = math.inf
    for f in faces:
        s = 1.0 if signed_area(f, rest) > 0 else -1.0
        n = len(f)
        for k in range(n):
            (xa, ya), (xb, yb), (xc, yc) = pts[f[k - 1]], pts[f[k]], pts[f[(k + 1) % n]]
            ax, ay, bx, by = xb - xa, yb - ya, xc - xb, yc - yb
            la, lb = math.hypot(ax, ay), math.hypot(bx, by)
            q = min(q, s * (ax * by - ay * bx) / max(la * lb, 1e-300))
    return q


def handle_targets(case, rest):
    """{vertex: target} of the case's handles, computed here from the rest positions (vertices within
    1e-6 of a region's edge are left out: the CLI includes its edge with a tolerance of its own)."""
    c = CASES[case]
    a, (cx, cy) = c["a"] * R, c["about"]
    t = math.radians(c["angle"])
    co, si = math.cos(t), math.sin(t)
    if c["angle"] % 90 == 0:  # the CLI uses exact cosines and sines there
        co, si = round(co), round(si)
    out = {}
    for v, (x, y) in enumerate(rest):
        if x < -a - 1e-6:
            out[v] = (x, y)
        elif x > a + 1e-6:
            dx, dy = x - cx, y - cy
            out[v] = (cx + co * dx - si * dy, cy + si * dx + co * dy)
    return out


def max_handle_error(case, rest, pts):
    return max(math.hypot(pts[v][0] - p[0], pts[v][1] - p[1]) for v, p in handle_targets(case, rest).items())


def bbox_diagonal(pts):
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return math.hypot(max(xs) - min(xs), max(ys) - min(ys))
