#!/usr/bin/python3
"""Reads rigidsweep's output back with Gmsh's own reader (the gmsh Python module) and checks the
node/element counts and physical groups against expected.json. Gmsh reads .msh and legacy .vtk;
it has no mesh reader for .vtu, .inp, .exo, .obj or .off (those are left to readback_meshio.py)."""
import json
import os
import sys

SKIP = 77


def main(folder):
    try:
        import gmsh
    except ImportError:
        print("python3-gmsh is not installed: skipped")
        return SKIP
    with open(os.path.join(folder, "expected.json")) as f:
        exp = json.load(f)
    failures = []

    def check(what, got, want):
        if got != want:
            failures.append(f"{what}: got {got}, expected {want}")

    gmsh.initialize(["gmsh", "-v", "0"])
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.Verbosity", 0)
    try:
        def elements_by_type(dim=-1, tag=-1):
            counts = {}
            types, tags, _ = gmsh.model.mesh.getElements(dim, tag)
            for t, e in zip(types, tags):
                counts[int(t)] = counts.get(int(t), 0) + len(e)
            return counts

        def groups():
            out = {}
            for dim, ptag in gmsh.model.getPhysicalGroups():
                name = gmsh.model.getPhysicalName(dim, ptag)
                n = 0
                for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, ptag):
                    n += sum(elements_by_type(dim, int(ent)).values())
                out[(dim, name)] = n
            return out

        hex_exp = exp["hex"]
        for name in exp["hex_files"]:
            if not (name.endswith(".msh") or name.endswith(".vtk")):
                continue
            gmsh.clear()
            gmsh.open(os.path.join(folder, name))
            tags, _, _ = gmsh.model.mesh.getNodes()
            check(f"{name} nodes", len(tags), hex_exp["nodes"])
            counts = elements_by_type()
            check(f"{name} hexahedra", counts.get(5, 0), hex_exp["hexes"])
            if name.endswith(".msh"):
                g = groups()
                want = {(2, k): v for k, v in hex_exp["surfaces"].items()}
                # hex_box has two unnamed blocks: a physical volume block_<b> each, no volume group
                want.update({(3, k): v for k, v in hex_exp["block_hexes"].items()})
                check(f"{name} physical groups", g, want)
                check(f"{name} quads", counts.get(3, 0), sum(hex_exp["surfaces"].values()))
            print(f"gmsh read {name}: {len(tags)} nodes, {counts}")

        # Named blocks: one physical volume per block, on one elementary volume of its own, with the
        # block's name and exactly its hexes (element tag = hex index + 1).
        bx = exp["blocks"]
        for name in bx["files"]:
            if not (name.endswith(".msh") or name.endswith(".vtk")):
                continue
            gmsh.clear()
            gmsh.open(os.path.join(folder, name))
            tags, _, _ = gmsh.model.mesh.getNodes()
            check(f"{name} nodes", len(tags), bx["nodes"])
            counts = elements_by_type()
            check(f"{name} hexahedra", counts.get(5, 0), bx["hexes"])
            if name.endswith(".msh"):
                want = {(2, k): v for k, v in bx["surfaces"].items()}
                want.update({(3, k): len(v["hexes"]) for k, v in bx["names"].items()})
                check(f"{name} physical groups", groups(), want)
                check(f"{name} volume entities", len(gmsh.model.getEntities(3)), len(bx["names"]))
                for dim, ptag in gmsh.model.getPhysicalGroups(3):
                    pname = gmsh.model.getPhysicalName(dim, ptag)
                    ents = gmsh.model.getEntitiesForPhysicalGroup(dim, ptag)
                    check(f"{name} entities of physical volume {pname}", len(ents), 1)
                    elems = []
                    for ent in ents:
                        _, etags, _ = gmsh.model.mesh.getElements(3, int(ent))
                        for e in etags:
                            elems += [int(t) for t in e]
                    check(f"{name} element tags of {pname}", sorted(elems),
                          bx["names"].get(pname, {}).get("hexes"))
            print(f"gmsh read {name}: {len(tags)} nodes, {counts}")

        for name, want in exp["planar"].items():
            if not (name.endswith(".msh") or name.endswith(".vtk")):
                continue  # Gmsh has no OBJ, OFF or VTU mesh reader
            gmsh.clear()
            gmsh.open(os.path.join(folder, name))
            tags, _, _ = gmsh.model.mesh.getNodes()
            counts = elements_by_type()
            check(f"{name} nodes", len(tags), want["points"])
            check(f"{name} triangles", counts.get(2, 0), want["triangles"])
            check(f"{name} quads", counts.get(3, 0), want["quads"])
            print(f"gmsh read {name}: {len(tags)} nodes, {counts}")
    finally:
        gmsh.finalize()
    for f in failures:
        print("FAIL", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
