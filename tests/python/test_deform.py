#!/usr/bin/python3
"""rigidsweep.deform / Deformer / read_handles against the CLI on the bundled examples, and their
handling of bad input (the library's messages, the right exception classes)."""
import os
import signal
import threading
import unittest
import warnings

import numpy as np

import rigidsweep as rs
from support import TempDirTest, example, grid_mesh, load_json, run_cli, without

# (mesh, handle file, CLI flags, the same as keywords)
CASES = [
    ("bar.obj", "bar_bend90.json", [], {}),
    ("bar.obj", "bar_bend180.json", [], {}),
    ("bar_quads.obj", "bar_bend90.json", [], {}),
    ("disk_quads.msh", "disk_quads_twist.json", [], {}),
    ("figure.msh", "figure_wave.json", [], {}),
    ("plate_holes.msh", "plate_holes_shear.json", [], {}),
    ("bar.obj", "bar_bend90.json", ["--method", "arap", "--iterations", "30", "--weights", "uniform"],
     {"method": "arap", "iterations": 30, "weights": "uniform"}),
    ("bar.obj", "bar_bend90.json", ["--formulation", "local-global", "--no-anderson", "--omega", "50"],
     {"formulation": "local-global", "anderson": False, "omega": 50.0}),
    ("bar_quads.obj", "bar_bend180.json", ["--reference", "similarity", "--constraints", "soft",
                                           "--elastic", "rigid", "--quad-diagonals"],
     {"reference": "similarity", "constraints": "soft", "elastic": "rigid", "quad_diagonals": True}),
    ("disk_quads.msh", "disk_quads_twist.json", ["--method", "igarashi"], {"method": "igarashi"}),
]

# Report keys that name files or measure time: not comparable between two runs.
VOLATILE = ("files", "times", "program")


class DeformMatchesCli(TempDirTest):
    def test_examples_match_the_cli(self):
        for mesh, handles, flags, kwargs in CASES:
            with self.subTest(mesh=mesh, handles=handles, flags=flags):
                out, report_path = self.path("out.msh"), self.path("report.json")
                r = run_cli("deform", example(mesh), "--handles", example(handles), "-o", out,
                            "--report", report_path, "-q", *flags)
                self.assertEqual(r.rc, 0, r.stderr)
                cli_X, _ = rs.read_mesh(out)
                cli_report = load_json(report_path)

                V, F = rs.read_mesh(example(mesh))
                h, t, opts = rs.read_handles(example(handles), V, F)
                opts.update(kwargs)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)  # inverted elements, as the CLI's warning
                    X, report = rs.deform(V, F, h, t, **opts)

                self.assertEqual(X.shape, V.shape)
                self.assertEqual(X.dtype, np.float64)
                self.assertLessEqual(np.abs(X - cli_X).max(), 1e-12)
                self.assertEqual(without(report, *VOLATILE), without(cli_report, *VOLATILE))
                self.assertEqual(report["handles"], len(h))

    def test_deformer_gives_the_one_shot_result(self):
        V, F = rs.read_mesh(example("figure.msh"))
        h, t, opts = rs.read_handles(example("figure_wave.json"), V, F)
        X, report = rs.deform(V, F, h, t, **opts)
        d = rs.Deformer(V, F, **opts)
        d.set_handles(h)
        Y, report2 = d.solve(t)
        self.assertLessEqual(np.abs(X - Y).max(), 1e-12)
        self.assertEqual(report["iterations"], report2["iterations"])

    def test_drag_loop_keeps_its_factorisation(self):
        V, F = rs.read_mesh(example("bar.obj"))
        left = np.flatnonzero(V[:, 0] < 0.05)
        right = np.flatnonzero(V[:, 0] > 3.95)
        handles = np.concatenate([left, right])
        d = rs.Deformer(V, F, initial="previous")
        d.set_handles(handles)
        np.testing.assert_array_equal(d.handles, handles)
        after_first = None
        for k, lift in enumerate(np.linspace(0.1, 1.5, 8)):
            targets = V[handles].copy()
            targets[len(left):, 1] += lift
            X, report = d.solve(targets)
            diag = report["mesh"]["bbox_diagonal"]
            self.assertLessEqual(np.abs(X[handles] - targets).max(), 1e-9 * diag)
            self.assertEqual(report["inverted_count"], 0)
            if k == 0:
                after_first = d.factorizations
            else:
                self.assertEqual(report["factorizations"], 0)
        self.assertEqual(d.factorizations, after_first)
        # A system option re-factorises on the next solve.
        d.set_options(omega=10.0)
        self.assertEqual(d.options["omega"], 10.0)
        d.solve(targets)
        self.assertGreater(d.factorizations, after_first)

    def test_options_default_and_keywords(self):
        defaults = rs.default_options()
        self.assertEqual(defaults["method"], "paper")
        self.assertEqual(defaults["formulation"], "auto")
        V, F = grid_mesh(6, 2)
        d = rs.Deformer(V, F, method="arap", iterations=7)
        self.assertEqual(d.options["method"], "arap")
        self.assertEqual(d.options["max_iterations"], 7)
        self.assertEqual(set(d.options), set(defaults))
        doc = rs.deform.__doc__
        for name, value in defaults.items():
            self.assertIn(name, doc)
        self.assertIn("default 500.0", doc)  # omega's default is printed

    def test_faces_as_lists_and_mixed(self):
        V, F = grid_mesh(4, 2, quads=True)
        X1, _ = rs.deform(V, F, [0, 4], [[0, 0], [4, 1]])
        X2, _ = rs.deform(V.tolist(), F.tolist(), [0, 4], [(0, 0), (4, 1)])
        np.testing.assert_array_equal(X1, X2)
        # Split one quad into two triangles: a mixed mesh as a list of lists and as (m, 4) with -1.
        a, b, c, e = F[0]
        mixed = [[a, b, c], [a, c, e]] + F[1:].tolist()
        padded = np.array([[a, b, c, -1], [a, c, e, -1]] + F[1:].tolist())
        Xm, rm = rs.deform(V, mixed, [0, 4], [[0, 0], [4, 1]])
        Xp, _ = rs.deform(V, padded, [0, 4], [[0, 0], [4, 1]])
        np.testing.assert_array_equal(Xm, Xp)
        self.assertEqual(rm["mesh"]["triangles"], 2)
        self.assertEqual(rm["mesh"]["quads"], len(F) - 1)

    def test_clockwise_faces_are_flipped_as_in_the_cli(self):
        V, F = grid_mesh(4, 1)
        X1, r1 = rs.deform(V, F, [0, 4], [[0, 0], [4, 1]])
        X2, r2 = rs.deform(V, F[:, ::-1], [0, 4], [[0, 0], [4, 1]])
        self.assertEqual(r2["mesh"]["flipped_faces"], len(F))
        self.assertLessEqual(np.abs(X1 - X2).max(), 1e-9)

    def test_inverted_result_warns_or_raises(self):
        # Pull one end through the other: the bar must fold.
        V, F = grid_mesh(10, 1)
        left, right = [0, 11], [10, 21]
        targets = [[0, 0], [0, 1], [-3, 0], [-3, 1]]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            X, report = rs.deform(V, F, left + right, targets, method="laplace", untangle=False)
        if report["inverted_count"] == 0:
            self.skipTest("no inverted element in this configuration")
        self.assertTrue(any(issubclass(w.category, RuntimeWarning) for w in caught))
        with self.assertRaises(rs.NoValidResultError) as cm:
            rs.deform(V, F, left + right, targets, method="laplace", untangle=False, fail_on_inverted=True)
        self.assertIn("inverted", str(cm.exception))
        self.assertEqual(cm.exception.element, report["inverted_elements"][0])


class DeformErrors(TempDirTest):
    def setUp(self):
        super().setUp()
        self.V, self.F = rs.read_mesh(example("bar.obj"))

    def test_bad_option_value_has_the_cli_message(self):
        r = run_cli("deform", example("bar.obj"), "--handles", example("bar_bend90.json"), "-o",
                    self.path("x.obj"), "--omega", "-1")
        self.assertEqual(r.rc, 1)
        with self.assertRaises(rs.InvalidInputError) as cm:
            rs.deform(self.V, self.F, [0, 1], [[0, 0], [0, 1]], omega=-1)
        self.assertIsInstance(cm.exception, ValueError)
        self.assertTrue(r.says(str(cm.exception)), (str(cm.exception), r.stderr))
        self.assertEqual(cm.exception.kind, "invalid_input")

    def test_unknown_choice_lists_the_accepted_ones(self):
        r = run_cli("deform", example("bar.obj"), "--handles", example("bar_bend90.json"), "-o",
                    self.path("x.obj"), "--method", "nope")
        with self.assertRaises(rs.InvalidInputError) as cm:
            rs.deform(self.V, self.F, [0, 1], [[0, 0], [0, 1]], method="nope")
        self.assertTrue(r.says(str(cm.exception)), (str(cm.exception), r.stderr))
        self.assertIn("paper, siiv, arap", str(cm.exception))

    def test_unknown_keyword_lists_the_accepted_names(self):
        with self.assertRaises(TypeError) as cm:
            rs.deform(self.V, self.F, [0, 1], [[0, 0], [0, 1]], omga=1.0)
        msg = str(cm.exception)
        self.assertIn("'omga'", msg)
        for name in rs.default_options():
            self.assertIn(name, msg)
        with self.assertRaises(TypeError):
            rs.Deformer(self.V, self.F, itertions=3)

    def test_wrong_option_type(self):
        with self.assertRaises(rs.InvalidInputError) as cm:
            rs.deform(self.V, self.F, [0, 1], [[0, 0], [0, 1]], iterations=2.5)
        self.assertIn("iterations", str(cm.exception))
        with self.assertRaises(rs.InvalidInputError):
            rs.deform(self.V, self.F, [0, 1], [[0, 0], [0, 1]], anderson="yes")

    def test_handle_file_errors_have_the_cli_message(self):
        bad = self.write("bad.json", '{"handles": [{"vertex": 9999, "position": [0, 0]}]}')
        r = run_cli("deform", example("bar.obj"), "--handles", bad, "-o", self.path("x.obj"))
        self.assertEqual(r.rc, 1)
        with self.assertRaises(rs.HandleError) as cm:
            rs.read_handles(bad, self.V, self.F)
        self.assertTrue(r.says(str(cm.exception)), (str(cm.exception), r.stderr))

        broken = self.write("broken.json", '{"handles": [\n  {"vertex": 1, "position": [0, 0]},\n  oops\n]}')
        r = run_cli("deform", example("bar.obj"), "--handles", broken, "-o", self.path("x.obj"))
        with self.assertRaises(rs.ParseError) as cm:
            rs.read_handles(broken, self.V, self.F)
        self.assertTrue(r.says(str(cm.exception)), (str(cm.exception), r.stderr))
        self.assertEqual(cm.exception.file, broken)
        self.assertEqual(cm.exception.line, 3)

        with self.assertRaises(rs.IoError) as cm:
            rs.read_handles(self.path("missing.json"), self.V)
        self.assertIsInstance(cm.exception, OSError)

    def test_bad_handles(self):
        n = len(self.V)
        with self.assertRaises(rs.HandleError) as cm:
            rs.deform(self.V, self.F, [0, n], [[0, 0], [1, 1]])
        self.assertIn(str(n), str(cm.exception))
        with self.assertRaises(rs.HandleError):
            rs.deform(self.V, self.F, [0, 1], [[0, 0]])  # one target for two handles
        with self.assertRaises(rs.HandleError):
            rs.deform(self.V, self.F, [0, 1], [[0, 0], [np.nan, 1]])
        d = rs.Deformer(self.V, self.F)
        d.set_handles([0, 1])
        with self.assertRaises(rs.HandleError):
            d.solve([[0, 0], [1, 1], [2, 2]])

    def test_bad_arrays(self):
        with self.assertRaises(rs.InvalidInputError) as cm:
            rs.deform(self.V[:, :1], self.F, [0], [[0, 0]])
        self.assertIn("V must have shape (n, 2), got (451, 1)", str(cm.exception))
        with self.assertRaises(rs.InvalidInputError) as cm:
            rs.deform(self.V, self.F.astype(float), [0], [[0, 0]])
        self.assertIn("integers", str(cm.exception))
        with self.assertRaises(rs.InvalidInputError):
            rs.deform("V", self.F, [0], [[0, 0]])
        F = self.F.copy()
        F[7, 1] = len(self.V) + 5
        with self.assertRaises(rs.InvalidMeshError) as cm:
            rs.deform(self.V, F, [0], [[0, 0]])
        self.assertEqual(cm.exception.element, 7)
        self.assertEqual(cm.exception.vertex, len(self.V) + 5)
        self.assertIn("element 7", str(cm.exception))

    def test_invalid_mesh_names_the_element(self):
        V = np.array([[0, 0], [1, 0], [2, 0], [0, 1]], float)  # face 1 has zero area
        with self.assertRaises(rs.InvalidMeshError) as cm:
            rs.deform(V, [[0, 1, 3], [0, 1, 2]], [0], [[0, 0]])
        self.assertEqual(cm.exception.element, 1)
        self.assertIsInstance(cm.exception, rs.InvalidInputError)


class Interrupt(unittest.TestCase):
    def test_ctrl_c_interrupts_a_long_solve(self):
        # Big enough that reaching the energy's round-off floor (where energy_tolerance=0 stops)
        # takes seconds, while the signal comes after 0.05 s: the interrupt must be what ends it.
        V, F = grid_mesh(300, 75)
        left = np.flatnonzero(V[:, 0] == 0)
        right = np.flatnonzero(V[:, 0] == 300)
        handles = np.concatenate([left, right])
        targets = V[handles].copy()
        targets[len(left):] = targets[len(left):][:, ::-1] * [1, -1] + [150, 150]  # turn the right end
        d = rs.Deformer(V, F, tolerance=0.0, energy_tolerance=0.0, iterations=10**7)  # never ends by itself within the ctest timeout
        d.set_handles(handles)
        timer = threading.Timer(0.05, lambda: os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        try:
            with self.assertRaises(KeyboardInterrupt):
                d.solve(targets)
        finally:
            timer.cancel()
        # The Deformer is still usable afterwards.
        d.set_options(iterations=3)
        X, report = d.solve(targets)
        self.assertEqual(report["iterations"], 3)


if __name__ == "__main__":
    unittest.main(verbosity=2)
