#!/usr/bin/python3
"""An interactive-style drag loop: one Deformer, one handle set, many targets.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/drag_loop.py [OUT_DIR]

The left end of the bundled quad bar (examples/bar_quads.obj) is held while its right end is
dragged along a quarter circle in 24 steps. The Deformer factorises on the first solve only; each
later frame starts from the previous one (initial="previous") and costs a few iterations. Writes
the last frame to OUT_DIR/drag_last.vtu (default: a temporary folder).
"""
import os
import sys
import tempfile
import time

import numpy as np

import rigidsweep as rs

HERE = os.path.dirname(os.path.abspath(__file__))


def main(out_dir):
    V, F = rs.read_mesh(os.path.join(HERE, "..", "bar_quads.obj"))
    left = np.flatnonzero(V[:, 0] < 0.05)
    right = np.flatnonzero(V[:, 0] > 3.95)
    handles = np.concatenate([left, right])

    d = rs.Deformer(V, F, initial="previous")
    d.set_handles(handles)
    print(d)

    about = np.array([4.0, 0.5])
    factors = None
    total_iterations = 0
    start = time.perf_counter()
    for step, angle in enumerate(np.radians(np.linspace(3.75, 90.0, 24))):
        # The right end turns about the bar's far corner region and rises with it.
        R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        shift = np.array([-np.sin(angle), 1.0 - np.cos(angle)]) * 2.0
        targets = np.vstack([V[left], (V[right] - about) @ R.T + about + shift])
        X, report = d.solve(targets)
        total_iterations += report["iterations"]
        if step == 0:
            factors = d.factorizations
        assert report["inverted_count"] == 0, f"frame {step}: {report['inverted_count']} inverted"
        assert np.abs(X[handles] - targets).max() < 1e-9
        if step % 6 == 5:
            print(f"  frame {step + 1:2d}: {report['iterations']:3d} iterations, "
                  f"area ratio [{report['area_ratio_min']:.3f}, {report['area_ratio_max']:.3f}]")
    elapsed = time.perf_counter() - start

    print(f"  24 frames, {total_iterations} iterations, {elapsed:.2f} s, "
          f"{d.factorizations} factorisations (all in the first frame)")
    assert d.factorizations == factors, "a drag must not re-factorise"

    out = os.path.join(out_dir, "drag_last.vtu")
    rs.write_mesh(out, X, F)
    print(f"  wrote {out}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) > 1:
        sys.exit(main(sys.argv[1]))
    with tempfile.TemporaryDirectory() as tmp:
        sys.exit(main(tmp))
