#!/usr/bin/python3
"""Reads rigidsweep's partitioned output (written by io_write_parts) with other projects' readers.

    readback_parts.py vtk|gmsh|meshio|netcdf FOLDER

FOLDER holds parts.json (split_mesh's view of every part: counts, global ids, shared nodes), the
unpartitioned full.msh and the pieces. Each mode checks what that reader sees against parts.json:
  vtk     VTK's vtkXMLPUnstructuredGridReader opens parts.pvtu (ASCII and appended+zlib): points,
          cells, every array the master lists, GlobalNodeId / GlobalElementId covering the mesh.
  gmsh    Gmsh merges every piece of parts_*.msh (ASCII and binary) into one model: the unique node
          and hexahedron tags are those of full.msh, with the same coordinates and nodes, the
          physical groups keep their names, every piece is a partition entity of its parent.
  meshio  meshio reads every .vtu and ASCII .msh piece (and every Exodus piece when built) with
          the part's counts and groups.
  netcdf  the Nemesis variables of every parts.exo.3.r: global counts, the global block / node-set /
          side-set tables (against the pieces' own blocks and sets added up), node / element number
          maps (global id + 1), internal / border maps and the node communication maps (shared nodes).
Exit 77 (skipped) when the reader's module is missing.
"""
import json
import os
import sys

SKIP = 77


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


def load(folder):
    with open(os.path.join(folder, "parts.json")) as f:
        return json.load(f)


def piece_names(spec, kind, prefix):
    out = []
    for p in spec["parts"]:
        name = p["files"][kind]
        out.append(name.replace("parts", prefix, 1))
    return out


def run_vtk(folder, spec):
    try:
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
    except ImportError:
        print("python3-vtk9 missing: skipped")
        return SKIP
    for master in ("parts.pvtu", "parts_appended.pvtu"):
        r = vtk.vtkXMLPUnstructuredGridReader()
        r.SetFileName(os.path.join(folder, master))
        r.Update()
        g = r.GetOutput()
        n_quads = sum(sum(p["quads"]) for p in spec["parts"])
        n_points = sum(p["nodes"] for p in spec["parts"])
        check(g.GetNumberOfPoints() == n_points, f"{master}: {g.GetNumberOfPoints()} points, want {n_points}")
        check(g.GetNumberOfCells() == spec["n_hexes"] + n_quads,
              f"{master}: {g.GetNumberOfCells()} cells, want {spec['n_hexes']} hexes + {n_quads} quads")
        types = vtk_to_numpy(g.GetCellTypesArray())
        check((types == 12).sum() == spec["n_hexes"], f"{master}: hexahedra {(types == 12).sum()}")
        nid = g.GetPointData().GetArray("GlobalNodeId")
        check(nid is not None, f"{master}: no GlobalNodeId point array")
        nid = vtk_to_numpy(nid)
        check(set(nid.tolist()) == set(range(spec["n_nodes"])), f"{master}: GlobalNodeId does not cover 0..n-1")
        want = [x for p in spec["parts"] for x in p["global_node"]]
        check(nid.tolist() == want, f"{master}: GlobalNodeId differs from split_mesh's, piece by piece")
        cd = g.GetCellData()
        for name in ("GlobalElementId", "layer", "block", "quality", "face_group"):
            check(cd.GetArray(name) is not None, f"{master}: no cell array {name}")
        eid = vtk_to_numpy(cd.GetArray("GlobalElementId"))[types == 12]
        check(sorted(eid.tolist()) == list(range(spec["n_hexes"])), f"{master}: GlobalElementId of the hexes")
        # The same points under the same GlobalNodeId in every piece.
        pts = vtk_to_numpy(g.GetPoints().GetData())
        seen = {}
        for i, k in enumerate(nid.tolist()):
            if k in seen:
                check((pts[seen[k]] == pts[i]).all(), f"{master}: GlobalNodeId {k} at two places")
            seen[k] = i
        print(f"{master}: VTK reads {g.GetNumberOfPoints()} points, {g.GetNumberOfCells()} cells: ok")
    return 0


def run_gmsh(folder, spec):
    try:
        import gmsh
    except ImportError:
        print("python3-gmsh missing: skipped")
        return SKIP
    import numpy as np

    def model_of(files):
        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        for f in files:
            gmsh.merge(os.path.join(folder, f))
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        nodes = {}
        for t, p in zip(tags.tolist(), xyz.reshape(-1, 3).tolist()):
            nodes[t] = tuple(p)
        hexes = {}
        etypes, etags, enodes = gmsh.model.mesh.getElements(3)
        for ty, tg, nd in zip(etypes, etags, enodes):
            check(ty == 5, f"element type {ty} in dimension 3")
            for t, n in zip(tg.tolist(), nd.reshape(-1, 8).tolist()):
                hexes[t] = tuple(n)
        quads = set()
        for ty, tg, nd in zip(*gmsh.model.mesh.getElements(2)):
            quads.update(tuple(sorted(q)) for q in nd.reshape(-1, 4).tolist())
        groups = {}
        for dim, tag in gmsh.model.getPhysicalGroups():
            groups[(dim, gmsh.model.getPhysicalName(dim, tag))] = tag
        kinds = {}
        for dim, tag in gmsh.model.getEntities(3):
            kinds[tag] = (gmsh.model.getType(dim, tag), gmsh.model.getParent(dim, tag))
        gmsh.finalize()
        return nodes, hexes, quads, groups, kinds

    full = model_of(["full.msh"])
    for prefix in ("parts", "parts_binary"):
        files = piece_names(spec, "msh", prefix)
        nodes, hexes, quads, groups, kinds = model_of(files)
        check(len(nodes) == spec["n_nodes"], f"{prefix}: {len(nodes)} unique node tags, want {spec['n_nodes']}")
        check(nodes == full[0], f"{prefix}: node tags or coordinates differ from full.msh")
        check(len(hexes) == spec["n_hexes"], f"{prefix}: {len(hexes)} unique hexahedron tags")
        check(hexes == full[1], f"{prefix}: hexahedra (tag -> nodes) differ from full.msh")
        check(quads == full[2], f"{prefix}: the group quads differ from full.msh")
        check(groups == full[3], f"{prefix}: physical groups {groups} differ from full.msh's {full[3]}")
        partitions = [t for t, (kind, parent) in kinds.items() if kind == "Partition volume"]
        check(len(partitions) == 2 * spec["n_parts"], f"{prefix}: partition volumes {kinds}")
        check(all(kinds[t][1][0] == 3 and kinds[t][1][1] in (1, 2) for t in partitions),
              f"{prefix}: a partition volume without its parent volume: {kinds}")
        # Each piece alone: the part's node and hex counts.
        for p, f in zip(spec["parts"], files):
            n, h, q, _, _ = model_of([f])
            check(len(n) == p["nodes"] and len(h) == p["hexes"], f"{f}: {len(n)} nodes, {len(h)} hexes")
            check(sorted(n) == [g + 1 for g in p["global_node"]], f"{f}: node tags are not the global ids + 1")
            check(sorted(h) == [g + 1 for g in p["global_hex"]], f"{f}: hexahedron tags are not the global ids + 1")
        print(f"{prefix}_*.msh: Gmsh merges {len(files)} pieces into {len(nodes)} nodes, {len(hexes)} hexes: ok")
    return 0


def run_meshio(folder, spec):
    try:
        import meshio
    except ImportError:
        print("python3-meshio missing: skipped")
        return SKIP
    # Not the binary MSH pieces: meshio 5.0's binary $ElementData reader insists on element tags
    # 1..n, and a piece's tags are global ids (Gmsh reads them: run_gmsh).
    kinds = [("pvtu", "parts"), ("pvtu", "parts_appended"), ("msh", "parts")]
    if spec["exodus"]:
        kinds.append(("exo", "parts"))
    for kind, prefix in kinds:
        for p, f in zip(spec["parts"], piece_names(spec, kind, prefix)):
            m = meshio.read(os.path.join(folder, f), file_format="exodus" if kind == "exo" else None)
            check(len(m.points) == p["nodes"], f"{f}: meshio sees {len(m.points)} points, want {p['nodes']}")
            hexes = sum(len(c.data) for c in m.cells if c.type == "hexahedron")
            check(hexes == p["hexes"], f"{f}: meshio sees {hexes} hexahedra, want {p['hexes']}")
            if kind == "pvtu":
                check("GlobalNodeId" in m.point_data, f"{f}: no GlobalNodeId")
                check(m.point_data["GlobalNodeId"].tolist() == p["global_node"], f"{f}: GlobalNodeId")
                quads = sum(len(c.data) for c in m.cells if c.type == "quad")
                check(quads == sum(p["quads"]), f"{f}: {quads} quads, want {sum(p['quads'])}")
            if kind == "msh":
                quads = sum(len(c.data) for c in m.cells if c.type == "quad")
                check(quads == sum(p["quads"]), f"{f}: {quads} quads, want {sum(p['quads'])}")
                # the physical groups reach meshio through the second $Entities
                for name, count in zip(spec["blocks"], p["block_hexes"]):
                    got = sum(len(x) for x in m.cell_sets.get(name, []) if x is not None)
                    check(got == count, f"{f}: cell set {name} has {got} cells, want {count}")
                for (name, _), count in zip(spec["groups"], p["quads"]):
                    got = sum(len(x) for x in m.cell_sets.get(name, []) if x is not None)
                    check(got == count, f"{f}: cell set {name} has {got} cells, want {count}")
        print(f"{prefix} .{kind} pieces: meshio reads each with the part's counts: ok")
    return 0


def run_netcdf(folder, spec):
    if not spec["exodus"]:
        print("this build has no Exodus support: skipped")
        return SKIP
    try:
        import netCDF4
    except ImportError:
        print("python3-netcdf4 missing: skipped")
        return SKIP
    n = spec["n_parts"]
    # The global tables, counted independently from what the pieces hold: block sizes and side-set
    # sizes summed over the pieces, node sets as the union of their global node ids.
    blk_count, ss_count, ns_nodes, tables = {}, {}, {}, []
    for p in spec["parts"]:
        d = netCDF4.Dataset(os.path.join(folder, p["files"]["exo"]))
        dims = {k: len(v) for k, v in d.dimensions.items()}
        var = lambda k: d.variables[k][:].tolist() if k in d.variables else []
        nmap = var("node_num_map")
        for k, b in enumerate(var("eb_prop1")):
            blk_count[b] = blk_count.get(b, 0) + dims.get(f"num_el_in_blk{k + 1}", 0)
        for k, sid in enumerate(var("ss_prop1")):
            ss_count[sid] = ss_count.get(sid, 0) + dims.get(f"num_side_ss{k + 1}", 0)
        for k, sid in enumerate(var("ns_prop1")):
            ns_nodes.setdefault(sid, set()).update(nmap[v - 1] for v in var(f"node_ns{k + 1}"))
        tables.append({key: var(key) for key in ("el_blk_ids_global", "el_blk_cnt_global", "ns_ids_global",
                                                 "ns_node_cnt_global", "ss_ids_global", "ss_side_cnt_global")})
        d.close()
    want = {"el_blk_ids_global": sorted(blk_count), "el_blk_cnt_global": [blk_count[b] for b in sorted(blk_count)],
            "ns_ids_global": sorted(ns_nodes), "ns_node_cnt_global": [len(ns_nodes[k]) for k in sorted(ns_nodes)],
            "ss_ids_global": sorted(ss_count), "ss_side_cnt_global": [ss_count[k] for k in sorted(ss_count)]}
    check(len(want["el_blk_ids_global"]) == len(spec["blocks"]), f"the pieces hold blocks {sorted(blk_count)}")
    check(sum(want["el_blk_cnt_global"]) == spec["n_hexes"], "the pieces' blocks do not hold every hex")
    for r, t in enumerate(tables):
        for key, value in want.items():
            check(t[key] == value, f"parts.exo.{n}.{r}: {key} {t[key]}, the pieces together give {value}")
    for r, p in enumerate(spec["parts"]):
        f = p["files"]["exo"]
        check(f == f"parts.exo.{n}.{r}", f"Nemesis name {f}")
        d = netCDF4.Dataset(os.path.join(folder, f))
        dims = {k: len(v) for k, v in d.dimensions.items()}
        var = lambda k: d.variables[k][:].tolist() if k in d.variables else []
        check(dims["num_processors"] == n and dims["num_procs_file"] == 1, f"{f}: processors {dims}")
        check(dims["num_nodes_global"] == spec["n_nodes"], f"{f}: num_nodes_global {dims['num_nodes_global']}")
        check(dims["num_elems_global"] == spec["n_hexes"], f"{f}: num_elems_global {dims['num_elems_global']}")
        check(dims["num_el_blk_global"] == len(spec["blocks"]), f"{f}: num_el_blk_global")
        check(var("node_num_map") == [g + 1 for g in p["global_node"]], f"{f}: node_num_map is not global id + 1")
        check(sorted(var("elem_num_map")) == [g + 1 for g in p["global_hex"]], f"{f}: elem_num_map")
        shared = {}
        for v, other in p["shared"]:
            shared.setdefault(other, set()).add(v + 1)
        border = set().union(*shared.values()) if shared else set()
        check(set(var("node_mapb")) == border, f"{f}: node_mapb is not the shared nodes")
        check(set(var("node_mapi")) == set(range(1, p["nodes"] + 1)) - border, f"{f}: node_mapi")
        check(len(var("elem_mapi")) + len(var("elem_mapb")) == p["hexes"], f"{f}: element maps")
        ids = var("n_comm_ids")
        check(sorted(ids) == sorted(shared), f"{f}: node communication maps {ids}, want {sorted(shared)}")
        nids, procs = var("n_comm_nids"), var("n_comm_proc")
        got = {}
        for v, q in zip(nids, procs):
            got.setdefault(q, set()).add(v)
        check(got == shared, f"{f}: node communication maps differ from split_mesh's shared nodes")
        d.close()
    # Symmetry: a node part r shares with q (by global id) is shared by q with r.
    glob = []
    for r, p in enumerate(spec["parts"]):
        for v, other in p["shared"]:
            glob.append((p["global_node"][v], r, other))
    check(all((g, o, r) in set(glob) for g, r, o in glob), "shared nodes are not symmetric")
    print(f"parts.exo.{n}.*: Nemesis global counts and tables, maps and communication maps agree with split_mesh: ok")
    return 0


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    mode, folder = sys.argv[1], sys.argv[2]
    spec = load(folder)
    return {"vtk": run_vtk, "gmsh": run_gmsh, "meshio": run_meshio, "netcdf": run_netcdf}[mode](folder, spec)


if __name__ == "__main__":
    sys.exit(main())
