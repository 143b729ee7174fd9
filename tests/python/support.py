"""Shared pieces of the Python tests (run by ctest, tests/python/CMakeLists.txt).

The environment names the built CLI (RIGIDSWEEP_CLI) and the examples folder (RIGIDSWEEP_EXAMPLES);
PYTHONPATH points at <build>/python so that `import rigidsweep` finds the built module.
"""
import json
import os
import subprocess
import tempfile
import unittest

import numpy as np

import rigidsweep as rs

CLI = os.environ.get("RIGIDSWEEP_CLI", "")
EXAMPLES = os.environ.get("RIGIDSWEEP_EXAMPLES",
                          os.path.join(os.path.dirname(__file__), "..", "..", "examples"))


def example(name):
    return os.path.join(EXAMPLES, name)


class CliResult:
    def __init__(self, p):
        self.rc, self.stdout, self.stderr = p.returncode, p.stdout, p.stderr

    def error_message(self):
        """The message of the CLI's 'rigidsweep: error: MESSAGE' line."""
        for line in self.stderr.splitlines():
            if line.startswith("rigidsweep: error: "):
                return line[len("rigidsweep: error: "):]
        raise AssertionError(f"no error line in the CLI's stderr: {self.stderr!r}")

    def says(self, message):
        """Whether the CLI's error is `message`, possibly after context of its own ('bad option on
        the command line: ...')."""
        got = self.error_message()
        return got == message or got.endswith(": " + message)


def run_cli(*args, cwd=None):
    if not CLI or not os.path.exists(CLI):
        raise unittest.SkipTest("RIGIDSWEEP_CLI does not name the built CLI")
    return CliResult(subprocess.run([CLI, *map(str, args)], cwd=cwd, capture_output=True, text=True,
                                    timeout=600))


class TempDirTest(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="rigidsweep_py_")
        self.tmp = self._tmp.name

    def tearDown(self):
        self._tmp.cleanup()

    def path(self, name):
        return os.path.join(self.tmp, name)

    def write(self, name, text):
        with open(self.path(name), "w") as f:
            f.write(text)
        return self.path(name)


def load_json(path):
    with open(path) as f:
        return json.load(f)


def without(d, *keys):
    return {k: v for k, v in d.items() if k not in keys}


def grid_mesh(nx, ny, quads=False, width=None, height=None):
    """A structured nx x ny cell rectangle [0, width] x [0, height] (default: unit cells), CCW faces."""
    width = nx if width is None else width
    height = ny if height is None else height
    xs, ys = np.meshgrid(np.linspace(0, width, nx + 1), np.linspace(0, height, ny + 1))
    V = np.column_stack([xs.ravel(), ys.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    if quads:
        F = np.column_stack([a, b, c, d])
    else:
        F = np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return V, F
