#!/usr/bin/python3
"""rigidsweep.deform() never returns an inverted element by default (docs/DEFORM.md "Valid results"):
the Gmsh quad disk of tests/apps/quad_disk.py, checked here with its own corner crosses."""
import os
import sys
import unittest
import warnings

import numpy as np

import rigidsweep as rs
from support import TempDirTest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "apps"))
import quad_disk as qd  # noqa: E402


def have_gmsh():
    try:
        import gmsh  # noqa: F401
        import meshio  # noqa: F401
        return True
    except ImportError:
        return False


@unittest.skipUnless(have_gmsh(), "needs python3-gmsh and python3-meshio")
class DeformValid(TempDirTest):
    def setUp(self):
        super().setUp()
        qd.make_disk(self.path("disk.msh"))
        self.V, self.F = rs.read_mesh(self.path("disk.msh"))
        self.rest = [tuple(p) for p in self.V]
        self.faces = [tuple(int(v) for v in f if v >= 0) for f in self.F]

    def handles(self, case):
        t = qd.handle_targets(case, self.rest)
        return list(t), [t[v] for v in t]

    def bad(self, X):
        return qd.inverted(self.rest, self.faces, [tuple(p) for p in X])

    def test_untangled_by_default(self):
        h, t = self.handles("turn120")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            raw, raw_report = rs.deform(self.V, self.F, h, t, untangle=False)
        raw_bad = self.bad(raw)
        self.assertGreater(len(raw_bad), 0, "the raw result has no inverted element: the case tests nothing")
        self.assertEqual(raw_report["inverted_count"], len(raw_bad))
        self.assertEqual(raw_report["untangle"], {"enabled": False})
        self.assertTrue(any(issubclass(w.category, RuntimeWarning) for w in caught))

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            X, report = rs.deform(self.V, self.F, h, t)
        self.assertFalse(any(issubclass(w.category, RuntimeWarning) for w in caught), "a warning")
        self.assertEqual(self.bad(X), [])
        self.assertGreater(qd.min_scaled_corner(self.rest, self.faces, [tuple(p) for p in X]), 0)
        diag = qd.bbox_diagonal(self.rest)
        self.assertLess(np.abs(X[h] - np.array(t)).max(), 1e-9 * diag)
        self.assertGreater(np.abs(X - raw).max(), 1e-6 * diag)  # something moved
        u = report["untangle"]
        self.assertTrue(u["attempted"] and u["success"], u)
        self.assertEqual(u["inverted_before"], len(raw_bad))
        self.assertEqual(u["inverted_after"], 0)
        self.assertEqual(report["inverted_count"], 0)
        self.assertLess(u["min_planar_sj_before"], 0)
        self.assertGreater(u["min_planar_sj_after"], 0)

        # The Deformer's solve() does the same, and untangle=False gives the deformer's own result.
        d = rs.Deformer(self.V, self.F)
        d.set_handles(h)
        X2, r2 = d.solve(t)
        self.assertEqual(self.bad(X2), [])
        self.assertTrue(r2["untangle"]["success"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            X3, r3 = d.solve(t, untangle=False)
        self.assertEqual(len(self.bad(X3)), len(raw_bad))

    def test_impossible_raises(self):
        h, t = self.handles("overlap120")
        with self.assertRaises(rs.NoValidResultError) as cm:
            rs.deform(self.V, self.F, h, t)
        self.assertIn("no valid result (element ", str(cm.exception))
        self.assertIn("cross", str(cm.exception))
        self.assertGreaterEqual(cm.exception.element, 0)
        self.assertLess(cm.exception.element, len(self.F))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            X, report = rs.deform(self.V, self.F, h, t, untangle=False)
        self.assertGreater(len(self.bad(X)), 0)
        self.assertTrue(any(issubclass(w.category, RuntimeWarning) for w in caught))

    def test_untangle_keyword_is_checked(self):
        h, t = self.handles("turn120")
        with self.assertRaises(rs.InvalidInputError):
            rs.deform(self.V, self.F, h, t, untangle="yes")


if __name__ == "__main__":
    unittest.main()
