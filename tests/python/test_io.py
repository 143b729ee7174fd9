#!/usr/bin/python3
"""Mesh reading and writing from Python: round trips through every planar and hex format, tags,
mixed meshes, zero-copy views, the exception classes and the module's documentation."""
import os
import pydoc
import unittest

import numpy as np

import rigidsweep as rs
from support import TempDirTest, example, grid_mesh, run_cli


class PlanarIo(TempDirTest):
    def test_round_trip_every_format(self):
        V, F = rs.read_mesh(example("plate_holes.msh"))
        for ext in ("obj", "off", "msh", "vtk", "vtu"):
            with self.subTest(ext=ext):
                path = self.path("m." + ext)
                rs.write_mesh(path, V, F)
                V2, F2 = rs.read_mesh(path)
                np.testing.assert_array_equal(V2, V)
                np.testing.assert_array_equal(F2, F)

    def test_shapes_and_dtypes(self):
        V, F = rs.read_mesh(example("bar.obj"))
        self.assertEqual((V.dtype, V.shape[1]), (np.float64, 2))
        self.assertEqual((F.dtype, F.shape[1]), (np.int32, 3))
        V, F = rs.read_mesh(example("disk_quads.msh"))
        self.assertEqual(F.shape[1], 4)
        self.assertTrue((F >= 0).all())

    def test_mixed_mesh(self):
        V, F = grid_mesh(3, 1, quads=True)
        a, b, c, d = F[0]
        mixed = [[a, b, c], [a, c, d]] + F[1:].tolist()
        path = self.path("mixed.msh")
        rs.write_mesh(path, V, mixed)
        V2, F2 = rs.read_mesh(path)
        self.assertEqual(F2.shape, (len(mixed), 4))
        self.assertEqual((F2[:, 3] == -1).sum(), 2)
        self.assertEqual([f[:3].tolist() if f[3] == -1 else f.tolist() for f in F2], mixed)
        # The (m, 4) layout with -1 is accepted back as it is.
        rs.write_mesh(self.path("again.obj"), V2, F2)
        _, F3 = rs.read_mesh(self.path("again.obj"))
        np.testing.assert_array_equal(F3, F2)

    def test_tags_are_kept(self):
        V, F = grid_mesh(2, 1)
        path = self.path("tags.msh")
        rs.write_mesh(path, V, F, point_ids=np.arange(len(V)) * 10 + 7, face_ids=[100, 200, 300, 400])
        V2, F2, pid, fid = rs.read_mesh(path, ids=True)
        np.testing.assert_array_equal(pid, np.arange(len(V)) * 10 + 7)
        np.testing.assert_array_equal(fid, [100, 200, 300, 400])
        np.testing.assert_array_equal(F2, F)

    def test_write_options(self):
        V, F = grid_mesh(2, 1)
        rs.write_mesh(self.path("v22.msh"), V, F, msh_version=22)
        with open(self.path("v22.msh")) as f:
            self.assertIn("2.2", f.read(200))
        rs.write_mesh(self.path("bin.msh"), V, F, binary=True)
        np.testing.assert_array_equal(rs.read_mesh(self.path("bin.msh"))[0], V)
        with self.assertRaises(rs.InvalidInputError) as cm:
            rs.write_mesh(self.path("x.msh"), V, F, msh_version=3)
        self.assertIn("msh_version", str(cm.exception))
        self.assertFalse(os.path.exists(self.path("x.msh")))

    def test_output_arrays_are_not_copies(self):
        V, F = rs.read_mesh(example("disk_quads.msh"))
        # numpy owns neither buffer: they are the library's vectors, kept alive by a capsule.
        self.assertFalse(V.flags["OWNDATA"])
        self.assertFalse(F.flags["OWNDATA"])
        self.assertTrue(V.flags["C_CONTIGUOUS"])

    def test_errors_have_the_library_message(self):
        r = run_cli("quality", self.path("nothing.obj"))
        with self.assertRaises(rs.IoError) as cm:
            rs.read_mesh(self.path("nothing.obj"))
        self.assertTrue(r.says(str(cm.exception)), (str(cm.exception), r.stderr))
        self.assertIsInstance(cm.exception, OSError)
        self.assertIs(rs.IOError, rs.IoError)
        self.assertEqual(cm.exception.kind, "io")

        bad = self.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")
        r = run_cli("quality", bad)
        with self.assertRaises(rs.ParseError) as cm:
            rs.read_mesh(bad)
        self.assertTrue(r.says(str(cm.exception)), (str(cm.exception), r.stderr))
        self.assertEqual((cm.exception.file, cm.exception.line), (bad, 4))

        with self.assertRaises(rs.InvalidInputError) as cm:
            rs.write_mesh(self.path("m.xyz"), *grid_mesh(1, 1))
        self.assertIn(".obj", str(cm.exception))  # lists the known extensions
        with self.assertRaises(rs.InvalidInputError):
            rs.read_mesh(42)
        V, F = grid_mesh(1, 1)
        with self.assertRaises(rs.InvalidMeshError):
            rs.write_mesh(self.path("m.obj"), V, [[0, 1, 9]])
        with self.assertRaises(rs.InvalidInputError):
            rs.write_mesh(self.path("m.obj"), V, [[0, 1, 2, 3, 0]])

    def test_path_like(self):
        import pathlib
        V, F = rs.read_mesh(pathlib.Path(example("bar.obj")))
        rs.write_mesh(pathlib.Path(self.path("p.off")), V, F)
        self.assertTrue(os.path.exists(self.path("p.off")))


class HexIo(TempDirTest):
    def test_round_trip_with_groups(self):
        mesh = rs.sweep(example("sweep_ring_to_square.json")).mesh
        self.assertGreater(len(mesh.surfaces), 0)
        for ext in ("msh", "vtu"):
            with self.subTest(ext=ext):
                path = self.path("h." + ext)
                mesh.write(path)
                back = rs.read_hex_mesh(path)
                np.testing.assert_array_equal(back.nodes, mesh.nodes)
                np.testing.assert_array_equal(back.hexes, mesh.hexes)
                np.testing.assert_array_equal(back.layer, mesh.layer)
        back = rs.read_hex_mesh(self.path("h.msh"))
        self.assertEqual(sorted(back.surfaces), sorted(mesh.surfaces))
        for name, g in mesh.surfaces.items():
            np.testing.assert_array_equal(back.surfaces[name]["quads"], g["quads"])
            self.assertEqual(g["quads"].shape, (len(g["hex"]), 4))

    def test_views_edit_the_mesh(self):
        mesh = rs.sweep(example("sweep_circle_to_square.json")).mesh
        nodes = mesh.nodes
        self.assertTrue(np.shares_memory(nodes, mesh.nodes))
        z_max = nodes[:, 2].max()
        mesh.nodes[:, 2] *= 2  # in place, before writing
        path = self.path("stretched.vtk")
        mesh.write(path)
        self.assertAlmostEqual(rs.read_hex_mesh(path).nodes[:, 2].max(), 2 * z_max)
        del mesh  # the views keep the mesh alive
        self.assertAlmostEqual(nodes[:, 2].max(), 2 * z_max)
        with self.assertRaises(AttributeError):
            rs.read_hex_mesh(path).nodes = np.zeros((1, 3))

    def test_from_arrays(self):
        nodes = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                          [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
        mesh = rs.HexMesh(nodes, [list(range(8))], layer=[0])
        self.assertEqual((mesh.n_nodes, mesh.n_hexes), (8, 1))
        rs.write_hex_mesh(self.path("cube.msh"), mesh)
        rs.write_hex_mesh(self.path("cube2.msh"), nodes, [list(range(8))])
        for p in ("cube.msh", "cube2.msh"):
            back = rs.read_hex_mesh(self.path(p))
            np.testing.assert_array_equal(back.nodes, nodes)
        self.assertEqual(rs.quality(mesh)["metrics"]["scaled_jacobian"]["min"], 1.0)
        with self.assertRaises(rs.InvalidMeshError):
            rs.HexMesh(nodes, [[0, 1, 2, 3, 4, 5, 6, 8]])
        with self.assertRaises(rs.InvalidInputError):
            rs.HexMesh(nodes, [list(range(8))], layer=[0, 1])
        with self.assertRaises(rs.InvalidInputError):
            rs.write_hex_mesh(self.path("cube.obj"), mesh)
        if rs.has_exodus_support():
            rs.write_hex_mesh(self.path("cube.exo"), mesh)
            self.assertTrue(os.path.exists(self.path("cube.exo")))


class Documentation(unittest.TestCase):
    def test_every_public_name_has_a_docstring(self):
        for name in rs.__all__:
            obj = getattr(rs, name)
            with self.subTest(name=name):
                self.assertTrue(obj.__doc__ and len(obj.__doc__.strip()) > 20, name)
        for cls in (rs.Deformer, rs.HexMesh, rs.SweepResult):
            for attr, member in vars(cls).items():
                if attr.startswith("_"):
                    continue
                with self.subTest(member=f"{cls.__name__}.{attr}"):
                    self.assertTrue(member.__doc__ and member.__doc__.strip(), attr)

    def test_help_of_deform_explains_the_options(self):
        text = pydoc.render_doc(rs.deform, renderer=pydoc.plaintext)
        self.assertIn("deform(V, F, handles, targets, **options)", text)
        for name, value in rs.default_options().items():
            self.assertIn(name, text)
            self.assertIn(f"default {value!r}", text)

    def test_exception_hierarchy(self):
        self.assertTrue(issubclass(rs.InvalidInputError, ValueError))
        self.assertTrue(issubclass(rs.ParseError, rs.InvalidInputError))
        self.assertTrue(issubclass(rs.InvalidMeshError, rs.InvalidInputError))
        self.assertTrue(issubclass(rs.HandleError, rs.InvalidInputError))
        self.assertTrue(issubclass(rs.SolverError, rs.NoValidResultError))
        self.assertTrue(issubclass(rs.NoValidResultError, RuntimeError))
        self.assertTrue(issubclass(rs.IoError, OSError))
        for cls in (rs.InvalidInputError, rs.NoValidResultError, rs.IoError):
            self.assertTrue(issubclass(cls, rs.Error))
        self.assertEqual(rs.Error.__module__, "rigidsweep")


if __name__ == "__main__":
    unittest.main(verbosity=2)
