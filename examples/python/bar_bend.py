#!/usr/bin/python3
"""Bend the bundled bar (examples/bar.obj, 4 x 1) by 90 degrees with rigidsweep's Python module.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/bar_bend.py [OUT_DIR]

The handles are chosen with numpy: the vertices at the left end stay, those at the right end are
turned 90 degrees about (4, 0.5) and moved up and left (the same bend as examples/bar_bend90.json).
Writes OUT_DIR/bar_bent.obj (default: a temporary folder) and prints the report's main figures.
"""
import os
import sys
import tempfile

import numpy as np

import rigidsweep as rs

HERE = os.path.dirname(os.path.abspath(__file__))


def main(out_dir):
    V, F = rs.read_mesh(os.path.join(HERE, "..", "bar.obj"))
    print(f"bar.obj: {len(V)} vertices, {len(F)} triangles")

    left = np.flatnonzero(V[:, 0] < 0.05)
    right = np.flatnonzero(V[:, 0] > 3.95)
    handles = np.concatenate([left, right])

    angle = np.radians(90.0)
    R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    about = np.array([4.0, 0.5])
    moved = (V[right] - about) @ R.T + about + [-1.4535, 2.5465]
    targets = np.vstack([V[left], moved])

    X, report = rs.deform(V, F, handles, targets, method="paper", omega=500.0)

    print(f"  {report['iterations']} iterations ({report['stop_reason']}), energy {report['energy']:.4g}")
    print(f"  inverted elements: {report['inverted_count']}")
    print(f"  area ratio: [{report['area_ratio_min']:.4f}, {report['area_ratio_max']:.4f}]")
    print(f"  max handle error: {report['max_handle_error']:.2e}")
    q = rs.quality(X, F)
    print(f"  scaled Jacobian: min {q['metrics']['scaled_jacobian']['min']:.3f}, "
          f"mean {q['metrics']['scaled_jacobian']['mean']:.3f}")

    out = os.path.join(out_dir, "bar_bent.obj")
    rs.write_mesh(out, X, F)
    print(f"  wrote {out}")

    # What the example promises: a valid bend that meets its handles and keeps the areas.
    assert report["inverted_count"] == 0 and q["inverted_count"] == 0
    assert np.abs(X[handles] - targets).max() < 1e-9
    assert 0.9 < report["area_ratio_min"] <= report["area_ratio_max"] < 1.1
    # The far end really turned: its edge, vertical at rest, now runs horizontally.
    end = X[right]
    assert np.ptp(end[:, 1]) < 1e-6 and abs(np.ptp(end[:, 0]) - 1.0) < 1e-6
    return 0


if __name__ == "__main__":
    if len(sys.argv) > 1:
        sys.exit(main(sys.argv[1]))
    with tempfile.TemporaryDirectory() as tmp:
        sys.exit(main(tmp))
