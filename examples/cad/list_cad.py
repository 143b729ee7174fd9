#!/usr/bin/python3
"""List the volumes and faces of a STEP file as Gmsh (OCC) imports them.

    /usr/bin/python3 examples/cad/list_cad.py FILE.step

Imports FILE with gmsh.model.occ.importShapes, synchronizes and, when there are several volumes,
fragments them all (and synchronizes again; a face whose tag the fragment changed is listed with
its tag at import in brackets, matched by centre of mass and bounding box within its volume). Then
prints per volume: tag, name (getEntityName), and per face: tag, type (getType), the number of
centre of mass, boundary loops and the curves of each loop (signed tags, as getBoundary(oriented=True) gives them).

Loops are found by chaining the face's curves by their end points (getValue at the ends of each
curve's parametrisation, swapped for a negative sign). A curve listed twice with opposite signs is
a seam of a periodic face (cylinder side): it is listed as a seam and left out of the loops. A
closed curve (full circle) is a loop of its own; a curve of zero length (a sphere's pole) is marked
"degenerate".
"""
import math
import sys

import gmsh


def ends(c):
    lo, hi = gmsh.model.getParametrizationBounds(1, abs(c))
    p0 = gmsh.model.getValue(1, abs(c), [lo[0]])
    p1 = gmsh.model.getValue(1, abs(c), [hi[0]])
    pm = gmsh.model.getValue(1, abs(c), [(lo[0] + hi[0]) / 2])
    degenerate = math.dist(p0, pm) < 1e-12 and math.dist(p0, p1) < 1e-12
    return (p0, p1, degenerate) if c > 0 else (p1, p0, degenerate)


def loops(face, tol):
    """(loops, seams, degenerate curves) of a face; each loop a list of signed curve tags."""
    curves = [c for _, c in gmsh.model.getBoundary([(2, face)], combined=False, oriented=True)]
    seams = sorted({abs(c) for c in curves if -c in curves})
    todo = [c for c in curves if abs(c) not in seams]
    info = {c: ends(c) for c in todo}
    out = []
    while todo:
        loop = [todo.pop(0)]
        start, end = info[loop[0]][0], info[loop[0]][1]
        while math.dist(start, end) > tol:
            nxt = [c for c in todo if math.dist(info[c][0], end) <= tol]
            if not nxt:  # open chain: should not happen on a valid face
                loop.append("open")
                break
            todo.remove(nxt[0])
            loop.append(nxt[0])
            end = info[nxt[0]][1]
        out.append(loop)
    return out, seams, [c for c in info if info[c][2]]


def volume_faces():
    return {v: sorted(abs(f) for _, f in gmsh.model.getBoundary([(3, v)], combined=False, oriented=False))
            for _, v in gmsh.model.getEntities(3)}


def main(path):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    occ = gmsh.model.occ
    occ.importShapes(path)
    occ.synchronize()
    before = volume_faces()
    names = {v: gmsh.model.getEntityName(3, v) for v in before}
    print(f"{path}: {len(before)} volume(s), {len(gmsh.model.getEntities(2))} face(s) after import")
    old_tag = {}  # (volume, face) -> the face's tag at import, when the fragment changed it
    if len(before) > 1:
        key = lambda f: list(occ.getCenterOfMass(2, f)) + list(gmsh.model.getBoundingBox(2, f))
        com = {f: key(f) for fs in before.values() for f in fs}
        occ.fragment(occ.getEntities(3), [])
        occ.synchronize()
        after = volume_faces()
        for v, fs in after.items():
            for f in fs:
                c = key(f)
                old_tag[v, f] = min(before.get(v, []), key=lambda g: math.dist(c, com[g]), default=None)
        same = after == before
        print(f"after fragment: {len(after)} volume(s), {len(gmsh.model.getEntities(2))} face(s); "
              + ("volume and face tags unchanged" if same else "face tags changed: [tag at import] below"))
    tol = 1e-6 * max(1.0, max(abs(x) for x in gmsh.model.getBoundingBox(-1, -1)))
    for v, faces in volume_faces().items():
        print(f"volume {v} name {gmsh.model.getEntityName(3, v)!r} (at import: {names.get(v)!r}), {len(faces)} faces")
        for f in faces:
            lp, seams, degen = loops(f, tol)
            shared = list(gmsh.model.getAdjacencies(2, f)[0])
            desc = "; ".join(" ".join(f"{c:+d}" if isinstance(c, int) else c for c in loop) for loop in lp)
            extra = (f" seam {seams}" if seams else "") + (f" degenerate {degen}" if degen else "")
            extra += f" shared by volumes {shared}" if len(shared) > 1 else ""
            at = ", ".join(f"{x:.3g}" for x in gmsh.model.occ.getCenterOfMass(2, f))
            was = old_tag.get((v, f), f)
            print(f"  face {f:3d}{'' if was == f else f' [{was}]'} {gmsh.model.getType(2, f):15s} at ({at}) {len(lp)} loop(s): {desc}{extra}")
    gmsh.finalize()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
