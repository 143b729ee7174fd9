#!/usr/bin/python3
"""Sweep a ring (an O-grid with a hole) onto a square with a hole, write the hexes to .msh, and read
the file back with Gmsh's and meshio's own Python modules.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/sweep_to_msh.py [OUT_DIR]

Uses examples/sweep_ring_to_square.json; writes OUT_DIR/ring.msh (MSH 4.1, default: a temporary
folder). Exits 77 (skipped) when python3-gmsh or python3-meshio is missing.
"""
import os
import sys
import tempfile

import numpy as np

import rigidsweep as rs

HERE = os.path.dirname(os.path.abspath(__file__))
SKIP = 77


def main(out_dir):
    try:
        import gmsh
        import meshio
    except ImportError as e:
        print(f"{e.name} is not installed: skipped")
        return SKIP

    result = rs.sweep(os.path.join(HERE, "..", "sweep_ring_to_square.json"))
    nodes, hexes, report = result
    print(f"swept: {len(nodes)} nodes, {len(hexes)} hexes, layers placed by {report['layers']['method']}")
    print(f"  min scaled Jacobian {report['hexes']['min_scaled_jacobian']:.3f}, "
          f"surfaces: {', '.join(result.mesh.surfaces)}")
    path = os.path.join(out_dir, "ring.msh")
    result.mesh.write(path)
    print(f"  wrote {path}")

    # ---- Gmsh's reader ----
    gmsh.initialize(["gmsh", "-v", "0"])
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        gmsh.open(path)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        coords = np.asarray(coords).reshape(-1, 3)[np.argsort(tags)]
        types, _, _ = gmsh.model.mesh.getElements(3)
        hex_type = 5
        assert list(types) == [hex_type], f"volume element types {list(types)}"
        _, hex_nodes = gmsh.model.mesh.getElementsByType(hex_type)
        gmsh_hexes = np.asarray(hex_nodes, dtype=np.int64).reshape(-1, 8)
        groups = {gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups(2)}
    finally:
        gmsh.finalize()
    assert len(coords) == len(nodes) and np.abs(coords - nodes).max() < 1e-12
    # Gmsh tags are 1-based; rigidsweep numbers the nodes 1..n in order.
    assert len(gmsh_hexes) == len(hexes) and (np.sort(gmsh_hexes - 1, axis=0) == np.sort(hexes, axis=0)).all()
    assert groups == set(result.mesh.surfaces), f"gmsh groups {groups}"
    print(f"  gmsh:   {len(coords)} nodes, {len(gmsh_hexes)} hexahedra, groups {sorted(groups)}")

    # ---- meshio's reader ----
    m = meshio.read(path)
    hex_blocks = [c.data for c in m.cells if c.type == "hexahedron"]
    mhexes = np.vstack(hex_blocks)
    assert np.abs(m.points - nodes).max() < 1e-12
    assert (np.sort(mhexes, axis=0) == np.sort(hexes, axis=0)).all()
    print(f"  meshio: {len(m.points)} points, {len(mhexes)} hexahedra")

    q = rs.quality(path)
    assert q["inverted_count"] == 0
    print(f"  quality of the file: min SJ {q['metrics']['scaled_jacobian']['min']:.3f}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) > 1:
        sys.exit(main(sys.argv[1]))
    with tempfile.TemporaryDirectory() as tmp:
        sys.exit(main(tmp))
