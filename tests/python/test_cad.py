#!/usr/bin/python3
"""rigidsweep.sweep and rigidsweep.classify on CAD files (docs/CAD_SWEEP.md) against the CLI."""
import json
import unittest

import numpy as np

import rigidsweep as rs
from support import TempDirTest, example, run_cli


def needs_gmsh(test):
    return unittest.skipUnless(rs.has_outline_meshing(), "this build has no Gmsh module")(test)


class CadSweep(TempDirTest):
    @needs_gmsh
    def test_same_mesh_as_the_cli(self):
        step = example("cad/rod_in_tube.step")
        out = self.path("rod_in_tube.msh")
        r = run_cli("sweep", step, "-o", out, "--report", self.path("r.json"), "-q")
        self.assertEqual(r.rc, 0, r.stderr)
        cli = rs.read_hex_mesh(out)
        res = rs.sweep(step)
        nodes, hexes, report = res
        self.assertEqual(nodes.shape, (cli.n_nodes, 3))
        np.testing.assert_array_equal(hexes, cli.hexes)
        self.assertLessEqual(np.abs(nodes - cli.nodes).max(), 1e-12)
        cli_report = json.load(open(self.path("r.json")))
        self.assertEqual([v["name"] for v in report["volumes"]], ["rod", "tube"])
        self.assertEqual([v["hexes"] for v in report["volumes"]], [v["hexes"] for v in cli_report["volumes"]])
        self.assertEqual(sum(v["hexes"] for v in report["volumes"]), len(hexes))
        self.assertIsNone(res.source)

    @needs_gmsh
    def test_overrides_and_spec_dict(self):
        res = rs.sweep({"geometry": {"file": "cylinder.step"}, "layers": 7}, base_dir=example("cad"), size=0.2)
        v = res.report["volumes"][0]
        self.assertEqual(v["layers"], 7)
        self.assertEqual(len(res.hexes), v["source_quads"] * 7)
        self.assertEqual(res.report["classification"]["size"], 0.2)

    @needs_gmsh
    def test_classify(self):
        c = rs.classify(example("cad/loft_circle_square.step"))
        (v,) = c["volumes"]
        self.assertTrue(v["sweepable"])
        self.assertEqual({v["source"], v["target"]}, {5, 6})
        bad = rs.classify(example("cad/box_boss.step"))["volumes"][0]
        self.assertFalse(bad["sweepable"])
        self.assertIn("face 2", bad["reason"])

    @needs_gmsh
    def test_errors(self):
        with self.assertRaises(rs.InvalidInputError) as e:
            rs.sweep(example("cad/box_boss.step"))
        self.assertIn("box_boss", str(e.exception))
        with self.assertRaises(rs.IoError):
            rs.sweep(self.path("missing.step"))
        with self.assertRaises(rs.InvalidInputError):
            rs.sweep(example("cad/cylinder.step"), twist=10)


if __name__ == "__main__":
    unittest.main()
