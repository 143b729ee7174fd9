#!/usr/bin/python3
"""The peer a Gmsh user reaches for: a disc meshed with quads (the same options as the CAD sweep:
algorithm 6, Blossom, one subdivision) and extruded into hexes with Gmsh's own structured extrusion
(occ.extrude with Layers and Recombine), written as binary MSH 4.1.

    bench/gmsh_extrude.py RADIUS HEIGHT SIZE LAYERS OUT.msh

Used by bench/cad_sweep.sh beside `rigidsweep sweep examples/cad/cylinder.step` at the same size
and layer count. Prints the hex count and the seconds of meshing and writing."""
import sys
import time

import gmsh

r, h, size, layers, out = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
t0 = time.time()
gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
occ = gmsh.model.occ
disc = occ.addDisk(0, 0, 0, r, r)
occ.extrude([(2, disc)], 0, 0, h, numElements=[layers], recombine=True)
occ.synchronize()
for k, v in {"Mesh.Algorithm": 6, "Mesh.RecombineAll": 1, "Mesh.RecombinationAlgorithm": 1,
             "Mesh.SubdivisionAlgorithm": 0, "Mesh.MeshSizeMax": size, "Mesh.Binary": 1}.items():
    gmsh.option.setNumber(k, v)
gmsh.model.mesh.generate(3)
t1 = time.time()
gmsh.write(out)
t2 = time.time()
n_hex = len(gmsh.model.mesh.getElementsByType(5)[0])
n_prism = len(gmsh.model.mesh.getElementsByType(6)[0])
print(f"{n_hex} hexes, {n_prism} prisms, mesh {t1 - t0:.2f} s, write {t2 - t1:.2f} s")
gmsh.finalize()
