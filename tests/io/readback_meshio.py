#!/usr/bin/python3
"""Reads rigidsweep's output back with meshio (and Exodus side sets with netCDF4) and checks
counts, physical groups, node/element sets and cell data against expected.json."""
import json
import os
import sys
import warnings

SKIP = 77


def vtu_group_names(m):
    """The VTU field data face_group_names: each name's bytes and a 0."""
    raw = bytes(int(b) for b in m.field_data.get("face_group_names", []))
    return [n.decode() for n in raw.split(b"\0")[:-1]]


def check_vtu_groups(name, m, surfaces):
    """A rigidsweep VTU: hexahedra then quads (the face groups'), face_group -1 on the hexes and the
    group's index (into face_group_names) on its quads, as many quads per group as written."""
    import numpy as np

    failures = []
    types = [c.type for c in m.cells]
    if set(types) != {"hexahedron", "quad"} or types.index("quad") < len(types) - types[::-1].index("hexahedron"):
        failures.append(f"{name}: cell blocks {types}, expected hexahedra then quads")
    if "face_group" not in m.cell_data:
        return failures + [f"{name}: no face_group cell data"]
    names = vtu_group_names(m)
    if names != list(surfaces):
        failures.append(f"{name}: face_group_names {names}, expected {list(surfaces)}")
    per = {}
    for c, g in zip(m.cells, m.cell_data["face_group"]):
        g = np.asarray(g)
        if c.type == "hexahedron" and (g != -1).any():
            failures.append(f"{name}: hexahedra with a face_group other than -1")
        if c.type == "quad":
            for k in g:
                per[int(k)] = per.get(int(k), 0) + 1
    got = {names[k] if 0 <= k < len(names) else k: v for k, v in per.items()}
    want = {k: v for k, v in surfaces.items() if v}
    if got != want:
        failures.append(f"{name}: quads per face group {got}, expected {want}")
    return failures


def check_blocks(meshio, folder, bx, have_netcdf):
    """The blocks samples: two named blocks interleaved in hex order, an internal interface group."""
    import numpy as np

    failures = []

    def check(what, got, want):
        if got != want:
            failures.append(f"{what}: got {got}, expected {want}")

    names = bx["names"]
    hex_block = {}  # 1-based hex number -> block id
    for v in names.values():
        for h in v["hexes"]:
            hex_block[h] = v["id"]
    by_id = [n for n, _ in sorted(names.items(), key=lambda kv: kv[1]["id"])]
    for name in bx["files"]:
        path = os.path.join(folder, name)
        if name.endswith(".exo") and not have_netcdf:
            continue
        m = meshio.read(path)
        hexes = [b for b in m.cells if b.type == "hexahedron"]
        check(f"{name} points", len(m.points), bx["nodes"])
        check(f"{name} hexahedra", sum(len(b.data) for b in hexes), bx["hexes"])
        if name.endswith(".msh"):
            fd = {k: (int(v[0]), int(v[1])) for k, v in m.field_data.items()}
            want = {k: (i + 1, 2) for i, k in enumerate(bx["surfaces"])}
            want.update({k: (len(bx["surfaces"]) + 1 + v["id"], 3) for k, v in names.items()})
            check(f"{name} physical names (tag, dim)", fd, want)
            per_tag = {}
            for arr in m.cell_data["gmsh:physical"]:
                for t in arr:
                    per_tag[int(t)] = per_tag.get(int(t), 0) + 1
            got = {n: per_tag.get(tag, 0) for n, (tag, dim) in fd.items()}
            want = dict(bx["surfaces"])
            want.update({k: len(v["hexes"]) for k, v in names.items()})
            check(f"{name} elements per physical group", got, want)
            if name.startswith("blocks41"):
                # cell sets per physical name, and the block data agrees with each cell's volume
                sets = {k: int(sum(len(a) for a in v if a is not None)) for k, v in m.cell_sets.items()
                        if k in names}
                check(f"{name} cell sets", sets, {k: len(v["hexes"]) for k, v in names.items()})
                tag_to_id = {len(bx["surfaces"]) + 1 + v["id"]: v["id"] for v in names.values()}
                bad = 0
                for block, phys, bdata in zip(m.cells, m.cell_data["gmsh:physical"], m.cell_data["block"]):
                    if block.type == "hexahedron":
                        bad += int((np.array([tag_to_id.get(int(t), -1) for t in phys]) != bdata).sum())
                check(f"{name} hexes whose block data is not their volume's", bad, 0)
                for field in ("layer", "block", "quality"):
                    n = sum(len(a) for a in m.cell_data.get(field, []))
                    check(f"{name} cell data {field} entries", n, bx["hexes"] + sum(bx["surfaces"].values()))
        elif name.endswith(".vtu") or name.endswith(".vtk"):
            blk = np.concatenate([b for c, b in zip(m.cells, m.cell_data["block"]) if c.type == "hexahedron"])
            check(f"{name} hexes per block id", {int(b): int((blk == b).sum()) for b in np.unique(blk)},
                  {v["id"]: len(v["hexes"]) for v in names.values()})
            want_order = [hex_block[h + 1] for h in range(bx["hexes"])]
            check(f"{name} block of each hex", [int(b) for b in blk], want_order)
            if name.endswith(".vtu"):
                raw = bytes(int(b) for b in m.field_data.get("block_names", []))
                check(f"{name} field data block_names", raw.split(b"\0")[:-1], [n.encode() for n in by_id])
                failures.extend(check_vtu_groups(name, m, bx["surfaces"]))
                # the interface group's quads carry the block of the (rod) hex they bound
                names_vtu = vtu_group_names(m)
                fg = np.concatenate([g for c, g in zip(m.cells, m.cell_data["face_group"]) if c.type == "quad"])
                qb = np.concatenate([b for c, b in zip(m.cells, m.cell_data["block"]) if c.type == "quad"])
                iface = [k for k, n in enumerate(names_vtu) if n == "rod_tube"]
                check(f"{name} block of the rod_tube quads", sorted({int(b) for b in qb[fg == iface[0]]}) if iface else None,
                      [names["rod"]["id"]])
        elif name.endswith(".inp"):
            sets = {k: sorted(int(i) + 1 for a in v for i in a) for k, v in m.cell_sets.items()}
            for n, v in names.items():
                check(f"{name} element set {n}", sets.get(n), v["hexes"])
            check(f"{name} element set volume", len(sets.get("volume", [])), bx["hexes"])
        elif name.endswith(".exo"):
            check(f"{name} element blocks", [len(b.data) for b in hexes], [len(names[n]["hexes"]) for n in by_id])
            check(f"{name} block data per element block",
                  [sorted({int(x) for x in a}) for a in m.cell_data["block"]], [[i] for i in range(len(by_id))])
            import netCDF4

            # Exodus HEX8 sides 1..6 (1-based corners), as hex_local_faces in docs/FORMATS.md
            sides = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [0, 4, 7, 3], [0, 3, 2, 1], [4, 5, 6, 7]]
            with netCDF4.Dataset(path) as nc:
                eb = [b"".join(n).decode().strip("\0") for n in nc.variables["eb_names"][:].data]
                check(f"{name} element block names", eb, by_id)
                conn = np.concatenate([np.array(nc.variables[f"connect{k + 1}"][:]) for k in range(len(eb))])
                idmap = [int(x) for x in nc.variables["elem_num_map"][:]]
                check(f"{name} element id map", idmap, [h for n in by_id for h in names[n]["hexes"]])
                ss = [b"".join(n).decode().strip("\0") for n in nc.variables["ss_names"][:].data]
                for k, n in enumerate(ss):
                    elems = np.array(nc.variables[f"elem_ss{k + 1}"][:])
                    side = np.array(nc.variables[f"side_ss{k + 1}"][:])
                    faces = sorted(sorted(int(conn[e - 1][c]) for c in sides[s - 1]) for e, s in zip(elems, side))
                    check(f"{name} side set {n}: faces of its (element, side) pairs", faces, sorted(bx["quads"][n]))
                check(f"{name} side sets", sorted(ss), sorted(bx["surfaces"]))
        print(f"meshio read {name}: {len(m.points)} points, {len(hexes)} hexahedron blocks")
    return failures


def main(folder):
    try:
        import meshio
    except ImportError:
        print("python3-meshio is not installed: skipped")
        return SKIP
    warnings.simplefilter("ignore")
    with open(os.path.join(folder, "expected.json")) as f:
        exp = json.load(f)
    hx = exp["hex"]
    failures = []

    def check(what, got, want):
        if got != want:
            failures.append(f"{what}: got {got}, expected {want}")

    def cells(m):
        out = {}
        for block in m.cells:
            out[block.type] = out.get(block.type, 0) + len(block.data)
        return out

    def set_sizes(sets):
        return {k: int(sum(len(a) for a in v)) if isinstance(v, list) else int(len(v)) for k, v in sets.items()}

    try:
        import netCDF4  # noqa: F401  (meshio's Exodus reader needs it too)
        have_netcdf = True
    except ImportError:
        have_netcdf = False
    for name in exp["hex_files"]:
        path = os.path.join(folder, name)
        if name.endswith(".exo") and not have_netcdf:
            print(f"python3-netcdf4 is not installed: {name} not checked")
            continue
        m = meshio.read(path)
        c = cells(m)
        check(f"{name} points", len(m.points), hx["nodes"])
        check(f"{name} hexahedra", c.get("hexahedron", 0), hx["hexes"])
        if name.endswith(".msh"):
            names = {k: (int(v[0]), int(v[1])) for k, v in m.field_data.items()}
            # hex_box has two unnamed blocks: physical volumes block_0 and block_1, no volume group
            want_names = set(hx["surfaces"]) | set(hx["block_hexes"])
            check(f"{name} physical names", set(names), want_names)
            check(f"{name} volume dimensions", {names.get(b, (0, 0))[1] for b in hx["block_hexes"]}, {3})
            check(f"{name} quads", c.get("quad", 0), sum(hx["surfaces"].values()))
            phys = m.cell_data.get("gmsh:physical")
            if phys is None:
                failures.append(f"{name}: no gmsh:physical cell data")
            else:
                per_tag = {}
                for arr in phys:
                    for t in arr:
                        per_tag[int(t)] = per_tag.get(int(t), 0) + 1
                got = {n: per_tag.get(tag, 0) for n, (tag, dim) in names.items()}
                want = dict(hx["surfaces"])
                want.update(hx["block_hexes"])
                check(f"{name} elements per physical group", got, want)
            if name.startswith("hex41"):
                for field in hx["cell_data"]:
                    if field not in m.cell_data:
                        failures.append(f"{name}: no cell data '{field}' (from $ElementData)")
                    elif sum(len(a) for a in m.cell_data[field]) != hx["hexes"] + sum(hx["surfaces"].values()):
                        failures.append(f"{name}: cell data '{field}' does not cover every element")
            else:  # 2.2: blocks are the elementary volume tags
                geo = m.cell_data["gmsh:geometrical"]
                vols = {int(t) for block, arr in zip(m.cells, geo) if block.type == "hexahedron" for t in arr}
                check(f"{name} elementary volumes (blocks)", len(vols), hx["blocks"])
        elif name.endswith(".vtu") or name.endswith(".vtk"):
            vtu = name.endswith(".vtu")
            # VTU adds the face groups: their quads after the hexes, with a face_group cell array
            check(f"{name} cell data", sorted(m.cell_data), sorted(hx["cell_data"] + (["face_group"] if vtu else [])))
            layer = m.cell_data["layer"][0]
            check(f"{name} layers", int(layer.max()) + 1, 5)
            if vtu:
                failures.extend(check_vtu_groups(name, m, hx["surfaces"]))
        elif name.endswith(".inp"):
            want_ns = dict(hx["group_nodes"])
            want_ns.update(hx["node_sets"])
            check(f"{name} node sets", set_sizes(m.point_sets), want_ns)
            cs = set_sizes(m.cell_sets)
            check(f"{name} element set volume", cs.get(hx["volume"]), hx["hexes"])
            check(f"{name} element sets block_*", sum(v for k, v in cs.items() if k.startswith("block_")), hx["hexes"])
            surfaces = {}
            current = None
            with open(path) as f:
                for line in f:
                    if line.startswith("*"):
                        current = line.split("NAME=")[1].strip() if line.startswith("*SURFACE") else None
                        if current:
                            surfaces[current] = 0
                    elif current:
                        surfaces[current] += 1
            check(f"{name} surfaces", surfaces, hx["surfaces"])
        elif name.endswith(".exo"):
            want_ns = dict(hx["group_nodes"])
            want_ns.update(hx["node_sets"])
            check(f"{name} node sets", set_sizes(m.point_sets), want_ns)
            check(f"{name} cell data", sorted(m.cell_data), sorted(hx["cell_data"]))
            import netCDF4
            with netCDF4.Dataset(path) as nc:
                names = [b"".join(c).decode().strip("\0") for c in nc.variables["ss_names"][:].data]
                sides = {}
                for k, n in enumerate(names):
                    elems = nc.variables[f"elem_ss{k + 1}"][:]
                    side = nc.variables[f"side_ss{k + 1}"][:]
                    check(f"{name} side set {n} side numbers", bool(((side >= 1) & (side <= 6)).all()), True)
                    check(f"{name} side set {n} elements", bool(((elems >= 1) & (elems <= hx["hexes"])).all()), True)
                    sides[n] = len(elems)
                check(f"{name} side sets", sides, hx["surfaces"])
                eb = [b"".join(n).decode().strip("\0") for n in nc.variables["eb_names"][:].data]
                check(f"{name} block names", eb, sorted(hx["block_hexes"]))
        print(f"meshio read {name}: {len(m.points)} points, {c}")

    failures += check_blocks(meshio, folder, exp["blocks"], have_netcdf)

    for name, want in exp["planar"].items():
        if name.endswith(".off") and want["quads"] > 0:
            print(f"meshio's OFF reader takes triangles only: {name} not checked")
            continue
        m = meshio.read(os.path.join(folder, name))
        c = cells(m)
        check(f"{name} points", len(m.points), want["points"])
        check(f"{name} triangles", c.get("triangle", 0), want["triangles"])
        check(f"{name} quads", c.get("quad", 0), want["quads"])
        if abs(m.points[:, 2]).max() if m.points.shape[1] == 3 else 0:
            failures.append(f"{name}: z is not 0")
        print(f"meshio read {name}: {len(m.points)} points, {c}")

    for f in failures:
        print("FAIL", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
