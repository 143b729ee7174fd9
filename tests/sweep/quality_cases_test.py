#!/usr/bin/python3
"""The sweep quality cases of issue 15 through the `rigidsweep` command line (run by ctest, see
CMakeLists.txt here: each case is the ctest entry sweep.quality.<case>).

    quality_cases_test.py --cli PATH/TO/rigidsweep --examples PATH/TO/examples/quality CASE
    quality_cases_test.py --cli none --examples none --list

The cases are examples/quality/*.json, written by examples/quality/make_quality_cases.py, whose
CASES table gives each one's threshold on the hex min scaled Jacobian (the issue's). A case is run
three times: with the defaults (shape optimisation on, boundary nodes sliding), with --no-optimize
and with --no-slide. Asserted, from the report and recomputed from the written .vtu (meshio, numpy):
- the hex min SJ (Verdict: 8 corners and the centre) equals the report's to 1e-9, is above the
  threshold, and nothing is inverted;
- each target corner's k (also counted in the end face), θ/k, ceiling sin(θ/k) and achieved SJ;
  the report's "ceiling" block (worst corner ceiling, min SJ, `within`, a reason when not within);
- every boundary node of the end face lies on its target loop to 1e-12 of the outline's diagonal,
  the target corners carry a node exactly, the nodes keep their order along each loop, and no
  boundary edge is shorter than a quarter of its length with --no-optimize;
- --no-optimize reproduces the end face of the sweep before the shape stage existed (BASELINE
  below; where the untangler ran, with its own shape optimisation, untangle.shape_optimize, off);
- --no-slide moves no boundary node.
The impossible cases exit non-zero naming the element (or loop) and write nothing.
A CLI built without Gmsh skips the cases meshed by `source.loops` (exit 77).
"""
import argparse
import contextlib
import importlib.util
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

SKIP = 77  # ctest SKIP_RETURN_CODE

# Each case before issue 15: (the projected end face's min planar SJ, the hexes' min SJ), measured
# on main at b2efe9b (2026-12-18) with
#   rigidsweep sweep examples/quality/NAME.json -o NAME.msh --report NAME.rep.json
# (projection.min_planar_scaled_jacobian, hexes.min_scaled_jacobian). `--no-optimize` must give
# the same end face (1e-9): a regression anchor, not a goal. The hexes' figure is not comparable any
# more (issue 15's interior layers changed them) and only printed.
BASELINE = {
    "disk_square": (0.4094284810562309, 0.3916508090193679),
    "disk_rectangle": (0.3953228144746488, 0.3871560060855611),
    "disk_rounded_square": (0.5391307370047477, 0.5256596329824146),
    "ring_square": (0.18996283590511892, 0.18561011923766096),
    "disk_star": (0.22837460291249012, 0.20886919617045244),
    "rect_trapezoid_revolve": (0.9271838545667869, 0.9184258526496667),
}
# The impossible boundaries: exit code and what the message must name. A target hole outside the
# outer loop is a malformed outline, refused while the spec is read (InvalidInputError, exit 1,
# FILE:LINE and the loop; docs/EXIT_CODES.md and the bad-input case spec_target_hole_outside);
# issue 15 asks for exit 2 here, which would contradict both: left to the lead (see the report).
IMPOSSIBLE = {
    "impossible_reflex_k1": (2, [r"element \d+", r"source boundary node \d+"]),
    "impossible_hole_outside": (1, [r"impossible_hole_outside\.json:\d+:", r"target\.loops\[1\]"]),
}
CORNER_TURN_DEG = 30.0  # correspondence.corner_angle_deg's default: a vertex turning more is a corner


def load_generator(examples):
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(examples if examples != "none" else os.path.join(here, "..", "..", "examples", "quality"),
                        "make_quality_cases.py")
    spec = importlib.util.spec_from_file_location("make_quality_cases", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class Failures:
    def __init__(self):
        self.items = []

    def check(self, cond, what):
        if not cond:
            self.items.append(what)
            print("FAIL:", what)
        return bool(cond)


# ---- geometry ----------------------------------------------------------------------------------

def hex_sj(np, p):
    """Verdict's scaled Jacobian of hexes p[h, 8, 3]: min over the 8 corners (edges to the corner's
    three neighbours) and the centre (principal axes)."""
    nb = [(1, 3, 4), (2, 0, 5), (3, 1, 6), (0, 2, 7), (7, 5, 0), (4, 6, 1), (5, 7, 2), (6, 4, 3)]

    def sdet(a, b, c):
        d = np.einsum("ij,ij->i", a, np.cross(b, c))
        ln = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
        return np.where(ln > 0, d / np.where(ln > 0, ln, 1), 0.0)

    s = [sdet(p[:, i] - p[:, c], p[:, j] - p[:, c], p[:, k] - p[:, c]) for c, (i, j, k) in enumerate(nb)]
    x1 = (p[:, 1] - p[:, 0]) + (p[:, 2] - p[:, 3]) + (p[:, 5] - p[:, 4]) + (p[:, 6] - p[:, 7])
    x2 = (p[:, 3] - p[:, 0]) + (p[:, 2] - p[:, 1]) + (p[:, 7] - p[:, 4]) + (p[:, 6] - p[:, 5])
    x3 = (p[:, 4] - p[:, 0]) + (p[:, 5] - p[:, 1]) + (p[:, 6] - p[:, 2]) + (p[:, 7] - p[:, 3])
    s.append(sdet(x1, x2, x3))
    return np.min(np.stack(s), axis=0)


def quad_sj(np, q):
    """Planar scaled Jacobian of quads q[f, 4, 2] (CCW): min over corners of cross / lengths."""
    out = []
    for k in range(4):
        a = q[:, (k + 1) % 4] - q[:, k]
        b = q[:, (k + 3) % 4] - q[:, k]
        cr = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        out.append(cr / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)))
    return np.stack(out, axis=1)  # [f, 4]: the sample at each corner


def rotation(np, axis, angle_deg):
    k = np.asarray(axis, float)
    k = k / np.linalg.norm(k)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = math.radians(angle_deg)
    return np.eye(3) + math.sin(a) * kx + (1 - math.cos(a)) * kx @ kx


def end_face_2d(np, points, path):
    """The end face's 3-D nodes mapped back to the section's 2-D coordinates, and the largest
    out-of-plane residue."""
    if path.get("type", "extrude") == "extrude":
        d = np.asarray(path.get("direction", [0, 0, 1]), float)
        d = d / np.linalg.norm(d)
        q = points - path["length"] * d
    else:
        a = np.asarray(path["axis_point"], float)
        r = rotation(np, path["axis_direction"], -path["angle_deg"])
        q = (points - a) @ r.T + a
    return q[:, :2].copy(), float(np.max(np.abs(q[:, 2])))


def signed_area(loop):
    return 0.5 * sum(loop[i][0] * loop[(i + 1) % len(loop)][1] - loop[(i + 1) % len(loop)][0] * loop[i][1]
                     for i in range(len(loop)))


def oriented(loops):
    """Outer loop CCW, holes CW: the face then lies on the left of every loop."""
    out = []
    for i, loop in enumerate(loops):
        a = signed_area(loop)
        out.append(list(loop) if (i == 0) == (a > 0) else list(reversed(loop)))
    return out


def interior_angles_deg(loop):
    """Interior angle at each vertex of a loop with the face on its left."""
    n = len(loop)
    out = []
    for i in range(n):
        p, c, q = loop[i - 1], loop[i], loop[(i + 1) % n]
        a_in = math.atan2(c[1] - p[1], c[0] - p[0])
        a_out = math.atan2(q[1] - c[1], q[0] - c[0])
        turn = math.degrees(math.atan2(math.sin(a_out - a_in), math.cos(a_out - a_in)))
        out.append(180.0 - turn)
    return out


class Polyline:
    def __init__(self, np, loop):
        self.np = np
        self.a = np.asarray(loop, float)
        self.b = np.roll(self.a, -1, axis=0)
        self.seg = self.b - self.a
        self.len = np.linalg.norm(self.seg, axis=1)
        self.start = np.concatenate([[0.0], np.cumsum(self.len)[:-1]])
        self.perimeter = float(np.sum(self.len))

    def locate(self, x):
        """(distance, arc-length parameter) of the nearest point of the polyline to x."""
        np = self.np
        t = np.clip(np.einsum("ij,ij->i", x - self.a, self.seg) / self.len ** 2, 0.0, 1.0)
        d = np.linalg.norm(self.a + t[:, None] * self.seg - x, axis=1)
        i = int(np.argmin(d))
        return float(d[i]), float(self.start[i] + t[i] * self.len[i])


def boundary_loops(quads):
    """Boundary loops of a CCW quad mesh, each a node list walked with the mesh on its left."""
    count = {}
    for q in quads:
        for k in range(4):
            u, v = int(q[k]), int(q[(k + 1) % 4])
            key = (min(u, v), max(u, v))
            count[key] = count.get(key, 0) + 1
    nxt = {}
    for q in quads:
        for k in range(4):
            u, v = int(q[k]), int(q[(k + 1) % 4])
            if count[(min(u, v), max(u, v))] == 1:
                nxt[u] = v
    loops, seen = [], set()
    for s in nxt:
        if s in seen:
            continue
        loop, u = [], s
        while u not in seen:
            seen.add(u)
            loop.append(u)
            u = nxt[u]
        loops.append(loop)
    return loops


# ---- one run -----------------------------------------------------------------------------------

class Run:
    """One CLI run of a case and what its outputs say."""

    def __init__(self, ctx, name, tag, *flags, ext="vtu", read=True):
        self.vtu = os.path.join(ctx.tmp, f"{name}{tag}.{ext}")
        self.rep = os.path.join(ctx.tmp, f"{name}{tag}.rep.json")
        binary = ["--binary"] if ext == "msh" else []
        p = subprocess.run([ctx.cli, "sweep", f"{name}.json", "-o", self.vtu, "--report", self.rep, "-q", *binary,
                            *flags],
                           cwd=ctx.tmp, capture_output=True, text=True, timeout=900)
        self.rc, self.err = p.returncode, p.stderr.strip()
        self.ok = self.rc == 0 and os.path.exists(self.vtu) and os.path.exists(self.rep)
        self.flags = " ".join(flags) or "(defaults)"
        if not self.ok:
            return
        self.report = json.load(open(self.rep))
        self.mesh = ctx.read_mesh(self.vtu) if read else None

    def end_face(self, np, spec):
        """Positions (2-D), quads (CCW, end-face node indices) and boundary loops of the end face."""
        n = self.report["source"]["nodes"]
        pts = self.mesh.points
        hexes = next(c.data for c in self.mesh.cells if c.type == "hexahedron")
        layers = len(pts) // n - 1
        self.layers_ok = len(pts) == (layers + 1) * n
        off = layers * n  # node j of layer k is k * n + j (docs/SWEEP.md §6)
        top = hexes[np.all(hexes[:, 4:] >= off, axis=1)][:, 4:] - off
        x, self.out_of_plane = end_face_2d(np, pts[off:], spec["path"])
        q = x[top]
        area = 0.5 * np.sum(np.cross(q[:, 2] - q[:, 0], q[:, 3] - q[:, 1]))
        if area < 0:
            top = top[:, ::-1]
        self.x, self.quads = x, top
        self.loops = boundary_loops(top)
        # The start face is the source exactly (layer 0, z = 0 for every path type).
        bottom = hexes[np.all(hexes[:, :4] < n, axis=1)][:, :4]
        s = pts[:n, :2]
        if 0.5 * np.sum(np.cross(s[bottom[:, 2]] - s[bottom[:, 0]], s[bottom[:, 3]] - s[bottom[:, 1]])) < 0:
            bottom = bottom[:, ::-1]
        self.source_min_sj = float(quad_sj(np, s[bottom]).min())
        return self


class Ctx:
    def __init__(self, cli, examples, tmp):
        self.cli, self.examples, self.tmp = cli, examples, tmp
        import numpy
        self.np = numpy

    def read_mesh(self, path):
        import meshio
        with contextlib.redirect_stdout(io.StringIO()):  # meshio prints a blank line
            return meshio.read(path)


def needs_gmsh(spec):
    return "loops" in spec["source"]


def gmsh_missing(run):
    return run.rc != 0 and "no outline meshing" in run.err


def run_quality_case(ctx, name, case, f):
    np = ctx.np
    spec = json.load(open(os.path.join(ctx.tmp, name + ".json")))
    target = oriented(spec["target"]["loops"])
    diag = max(float(np.linalg.norm(np.ptp(np.asarray(l, float), axis=0))) for l in target)
    tol = 1e-12 * diag

    opt = Run(ctx, name, "", )
    if needs_gmsh(spec) and gmsh_missing(opt):
        print("SKIP: the CLI has no outline meshing (Gmsh)")
        return SKIP
    # The two comparison runs write binary MSH (same node order, quicker to write and read).
    noopt = Run(ctx, name, "_noopt", "--no-optimize", ext="msh")
    noslide = Run(ctx, name, "_noslide", "--no-slide", ext="msh")
    # The end face as the stage finds it: everything before it as in the default run (the meshed
    # source optimised, untangling with its own optimisation), the end-face stage off.
    with open(os.path.join(ctx.tmp, name + "_pre.json"), "w") as out:
        json.dump(dict(spec, shape=dict(spec.get("shape", {}), optimize=False, source=True)), out)
    pre = Run(ctx, name + "_pre", "", ext="msh")

    # --no-optimize: today's sweep, to the bit (regression anchor).
    if f.check(noopt.ok, f"--no-optimize run failed (exit {noopt.rc}): {noopt.err}"):
        shape = noopt.report["projection"].get("shape")
        f.check(shape is None or shape.get("ran") is False,
                f"--no-optimize: projection.shape is {shape}, not absent or ran = false")
        # The untangler optimises what it touched (issue 15, item 2) unless its own switch is off:
        # where something was untangled, today's sweep is --no-optimize with that switch off too.
        rp = noopt.report
        untangled = rp["projection"].get("untangled") or any(l.get("untangled") for l in rp["layers"]["interior"])
        anchor, how = noopt, "--no-optimize"
        if untangled:
            old = dict(spec, untangle=dict(spec.get("untangle", {}), shape_optimize=False))
            with open(os.path.join(ctx.tmp, name + "_old.json"), "w") as out:
                json.dump(old, out)
            anchor, how = Run(ctx, name + "_old", "", "--no-optimize", ext="msh", read=False), "--no-optimize, untangle.shape_optimize false"
        if f.check(anchor.ok, f"{how}: the run failed (exit {anchor.rc}): {anchor.err}"):
            m = anchor.report["projection"]["min_planar_scaled_jacobian"]
            f.check(abs(m - BASELINE[name][0]) <= 1e-9,
                    f"{how}: the end face's min planar SJ {m!r} differs from the baseline {BASELINE[name][0]!r}")

    if not f.check(opt.ok, f"default run failed (exit {opt.rc}): {opt.err}"):
        return 1
    r = opt.report
    print(f"{name}: hex min SJ {r['hexes']['min_scaled_jacobian']:.4f} (threshold {case['threshold']}, "
          f"before issue 15 {BASELINE[name][1]:.4f}; with --no-optimize {noopt.report['hexes']['min_scaled_jacobian']:.4f})"
          if noopt.ok else f"{name}: hex min SJ {r['hexes']['min_scaled_jacobian']:.4f}")

    # Hexes: recomputed SJ, inverted, threshold.
    hexes = next(c.data for c in opt.mesh.cells if c.type == "hexahedron")
    sj = hex_sj(np, opt.mesh.points[hexes])
    f.check(len(hexes) == r["hexes"]["hexes"], f"{len(hexes)} hexes in the .vtu, {r['hexes']['hexes']} in the report")
    f.check(int(np.sum(sj <= 0)) == 0 and r["hexes"]["inverted"] == 0,
            f"inverted hexes: {int(np.sum(sj <= 0))} recomputed, {r['hexes']['inverted']} reported")
    f.check(abs(float(sj.min()) - r["hexes"]["min_scaled_jacobian"]) <= 1e-9,
            f"recomputed hex min SJ {float(sj.min())!r} != reported {r['hexes']['min_scaled_jacobian']!r}")
    f.check(float(sj.min()) >= case["threshold"],
            f"hex min SJ {float(sj.min()):.4f} below the threshold {case['threshold']}")

    # The end face.
    ef = opt.end_face(np, spec)
    f.check(ef.layers_ok, "the .vtu's node count is not (layers + 1) x source nodes")
    f.check(ef.out_of_plane <= tol, f"end face off its plane by {ef.out_of_plane:.3g}")
    qsj = quad_sj(np, ef.x[ef.quads])
    end_min = float(qsj.min())

    # Corners: k, θ/k, ceiling, achieved SJ, all checked against the mesh and the target outline.
    corners = r.get("corners", [])
    ceilings = []
    for c in corners:
        where = f"corner {c.get('target_vertex')} of loop {c.get('loop')}"
        missing = [k for k in ("k", "theta_over_k_deg", "ceiling", "achieved_sj") if k not in c]
        if not f.check(not missing, f"{where}: the report lacks {missing}"):
            continue
        theta = interior_angles_deg(target[c["loop"]])
        # The vertex by its position (the sweep may have reversed a hole given counter-clockwise).
        tv = min(range(len(theta)), key=lambda i: math.dist(target[c["loop"]][i], c["target_position"]))
        f.check(math.dist(target[c["loop"]][tv], c["target_position"]) == 0.0 and
                abs(theta[tv] - c["target_angle_deg"]) <= 1e-9,
                f"{where}: target angle {c['target_angle_deg']} against {theta[tv]} from the outline")
        node = c["source_node"]
        at = np.nonzero(np.any(ef.quads == node, axis=1))[0]
        f.check(c["k"] == c["source_elements"] == len(at),
                f"{where}: k {c['k']}, source_elements {c['source_elements']}, {len(at)} end-face quads at node {node}")
        k = max(c["k"], 1)
        f.check(abs(c["theta_over_k_deg"] - c["target_angle_deg"] / k) <= 1e-9,
                f"{where}: theta_over_k_deg {c['theta_over_k_deg']} != {c['target_angle_deg']} / {k}")
        f.check(abs(c["ceiling"] - math.sin(math.radians(c["target_angle_deg"] / k))) <= 1e-12,
                f"{where}: ceiling {c['ceiling']} != sin(theta / k)")
        if len(at):
            achieved = float(qsj[at].min())
            f.check(abs(c["achieved_sj"] - achieved) <= 1e-9,
                    f"{where}: achieved_sj {c['achieved_sj']} != {achieved} (min planar SJ of the {len(at)} "
                    f"end-face quads at node {node})")
        f.check(bool(np.all(ef.x[node] == np.asarray(c["target_position"])))
                if spec["path"].get("type", "extrude") == "extrude"
                else float(np.linalg.norm(ef.x[node] - np.asarray(c["target_position"]))) <= 0.1 * tol,
                f"{where}: node {node} at {ef.x[node].tolist()}, not on the corner {c['target_position']}")
        ceilings.append(c["ceiling"])

    # The target's corners (a vertex turning more than 30°) are all in the report.
    n_corners = sum(1 for loop in target for a in interior_angles_deg(loop) if abs(180.0 - a) > CORNER_TURN_DEG)
    f.check(len(corners) == n_corners, f"{len(corners)} corners reported, the target has {n_corners}")

    cl = r.get("ceiling")
    if f.check(isinstance(cl, dict), "the report has no \"ceiling\" block"):
        worst = min(ceilings) if ceilings else 1.0
        f.check(abs(cl.get("worst_corner_ceiling", -1) - worst) <= 1e-12,
                f"worst_corner_ceiling {cl.get('worst_corner_ceiling')} != min of the corners' {worst}")
        f.check(abs(worst - case["ceiling"]) <= 1e-3, f"worst corner ceiling {worst} where the case expects "
                f"{case['ceiling']:.4f}")
        f.check(abs(cl.get("min_hex_sj", -1) - float(sj.min())) <= 1e-9, f"ceiling.min_hex_sj {cl.get('min_hex_sj')}")
        # The planar minimum over both end faces (the source face's own worst quad bounds layer 0).
        planar = min(end_min, ef.source_min_sj)
        f.check(abs(cl.get("min_planar_sj", -1) - planar) <= 1e-9,
                f"ceiling.min_planar_sj {cl.get('min_planar_sj')} != min of the end face's {end_min} and the "
                f"source face's {ef.source_min_sj}")
        for key, mine in (("end_face_min_sj", end_min), ("source_min_sj", ef.source_min_sj)):
            if key in cl:
                f.check(abs(cl[key] - mine) <= 1e-9, f"ceiling.{key} {cl[key]} != {mine} recomputed")
        # As issue 15 words it: against the worst corner's ceiling, whatever else bounds the mesh
        # (the source face's worst quad is a reason to give, not a reason to be silent).
        within = float(sj.min()) >= worst - 0.05
        f.check(cl.get("within") is within, f"ceiling.within {cl.get('within')} where min hex SJ "
                f"{float(sj.min()):.4f} and the worst corner ceiling {worst:.4f} say {within}")
        reason = cl.get("reason")
        f.check(isinstance(reason, str) and (bool(reason) != within),
                f"ceiling.reason {reason!r} (must be empty when within, say why when not)")

    # The shape stage's own figures.
    shape = r["projection"].get("shape")
    if f.check(isinstance(shape, dict), "the report has no projection.shape block"):
        f.check(shape.get("ran") is True and shape.get("slide_boundary") is True,
                f"projection.shape ran {shape.get('ran')}, slide_boundary {shape.get('slide_boundary')}")
        f.check(abs(shape.get("min_sj_after", -1) - end_min) <= 1e-9,
                f"min_sj_after {shape.get('min_sj_after')} != the end face's {end_min}")
        f.check(abs(shape.get("mean_sj_after", -1) - float(qsj.min(axis=1).mean())) <= 1e-9,
                f"mean_sj_after {shape.get('mean_sj_after')} != the end face's {float(qsj.min(axis=1).mean())}")
        if f.check(pre.ok, f"the run with the end-face stage off failed (exit {pre.rc}): {pre.err}"):
            before = pre.report["projection"]["min_planar_scaled_jacobian"]
            f.check(abs(shape.get("min_sj_before", -1) - before) <= 1e-12,
                    f"min_sj_before {shape.get('min_sj_before')} != the end face without the stage {before}")
        f.check(shape.get("min_sj_after", -1) >= shape.get("min_sj_before", 2),
                f"the stage made the worst element worse: {shape.get('min_sj_before')} -> {shape.get('min_sj_after')}")
        for key in ("passes", "moves"):
            f.check(isinstance(shape.get(key), int) and shape[key] >= 0, f"projection.shape.{key} = {shape.get(key)}")
        f.check(isinstance(shape.get("seconds"), (int, float)) and shape["seconds"] >= 0, "projection.shape.seconds")

    # Boundary nodes: on the outline, corners exact, order kept, no edge collapsed.
    lines = [Polyline(np, loop) for loop in target]
    f.check(len(ef.loops) == len(target), f"{len(ef.loops)} boundary loops in the end face, {len(target)} target loops")
    worst_d = 0.0
    for loop in ef.loops:
        located = [[pl.locate(ef.x[v]) for v in loop] for pl in lines]
        li = min(range(len(lines)), key=lambda i: max(d for d, _ in located[i]))
        d = max(dd for dd, _ in located[li])
        worst_d = max(worst_d, d)
        f.check(d <= tol, f"an end-face boundary node lies {d:.3g} off target loop {li} (tolerance {tol:.3g})")
        # Order: the arc-length parameters advance by (0, P) at every step and by P around the loop.
        P = lines[li].perimeter
        t = [u for _, u in located[li]]
        steps = [((t[(i + 1) % len(t)] - t[i]) % P) for i in range(len(t))]
        bad = [i for i, s in enumerate(steps) if not (0 < s < P) or s > P - 1e-12 * P]
        f.check(not bad and abs(sum(steps) - P) <= 1e-9 * P,
                f"loop {li}: the boundary nodes do not keep their order along the target "
                f"(first bad step at node {loop[bad[0]] if bad else '?'}, turns {sum(steps) / P:.6f})")
        # Every target corner carries a node exactly.
        verts = np.asarray(target[li], float)
        ang = interior_angles_deg(target[li])
        for vi, a in enumerate(ang):
            if abs(180.0 - a) <= CORNER_TURN_DEG:
                continue
            gap = float(np.min(np.linalg.norm(ef.x[loop] - verts[vi], axis=1)))
            exact = gap == 0.0 if spec["path"].get("type", "extrude") == "extrude" else gap <= 0.1 * tol
            f.check(exact, f"target corner {vi} of loop {li}: the nearest end-face node is {gap:.3g} away")
    if isinstance(shape, dict):
        f.check(abs(shape.get("max_outline_distance", -1) - worst_d) <= tol,
                f"max_outline_distance {shape.get('max_outline_distance')} against {worst_d:.3g} recomputed")

    if pre.ok:
        ref = pre.end_face(np, spec)
        f.check(bool(np.array_equal(ref.quads, ef.quads)), "the end faces of the two runs have different quads")
        def edge_ratio(edges):
            e = np.asarray(edges)
            lo = np.linalg.norm(ef.x[e[:, 1]] - ef.x[e[:, 0]], axis=1)
            lr = np.linalg.norm(ref.x[e[:, 1]] - ref.x[e[:, 0]], axis=1)
            return float(np.min(lo / lr))

        ratio = edge_ratio([(u, loop[(i + 1) % len(loop)]) for loop in ef.loops for i, u in enumerate(loop)])
        f.check(ratio >= 0.25, f"a boundary edge shrank to {ratio:.3f} of its length before the stage")
        all_edges = np.unique(np.sort(np.concatenate([ef.quads[:, [k, (k + 1) % 4]] for k in range(4)]), axis=1),
                              axis=0)
        ratio_all = edge_ratio(all_edges)
        f.check(ratio_all >= 0.25 - 1e-12, f"an edge shrank to {ratio_all:.3f} of its length before the stage")
        # The report's ratio is over every edge at a moved node (the shape stage's own floor).
        if isinstance(shape, dict):
            f.check(abs(shape.get("min_edge_ratio", -1) - ratio_all) <= 1e-9,
                    f"min_edge_ratio {shape.get('min_edge_ratio')} against {ratio_all} recomputed over every "
                    f"edge of the end face (boundary edges alone: {ratio})")

    # --no-slide: the interior is optimised, the boundary nodes stay where the projection put them.
    if f.check(noslide.ok, f"--no-slide run failed (exit {noslide.rc}): {noslide.err}"):
        shape = noslide.report["projection"].get("shape", {})
        f.check(shape.get("ran") is True and shape.get("slide_boundary") is False,
                f"--no-slide: projection.shape ran {shape.get('ran')}, slide_boundary {shape.get('slide_boundary')}")
        if noopt.ok:
            ns = noslide.end_face(np, spec)
            ref = noopt.end_face(np, spec)
            bnodes = sorted({v for loop in ref.loops for v in loop})
            f.check(bool(np.array_equal(ns.x[bnodes], ref.x[bnodes])), "--no-slide moved a boundary node")
            f.check(noslide.report["hexes"]["inverted"] == 0, "--no-slide: inverted hexes")
    return 0 if not f.items else 1


def run_impossible_case(ctx, name, f):
    code, patterns = IMPOSSIBLE[name]
    spec = json.load(open(os.path.join(ctx.tmp, name + ".json")))
    before = sorted(os.listdir(ctx.tmp))
    os.makedirs(os.path.join(ctx.tmp, "out"))
    run = Run(ctx, name, "")
    run2 = subprocess.run([ctx.cli, "sweep", f"{name}.json", "-o", "out/o.vtu", "--report", "out/o.rep.json", "-q"],
                          cwd=ctx.tmp, capture_output=True, text=True, timeout=900)
    if gmsh_missing(run):
        print("SKIP: the CLI has no outline meshing (Gmsh)")
        return SKIP
    print(f"{name}: exit {run.rc}: {run.err}")
    f.check(run.rc == code, f"exit {run.rc}, expected {code}")
    f.check(run2.returncode == run.rc and run2.stderr.strip() == run.err, "a second run said something else")
    lines = [l for l in run.err.splitlines() if l.strip()]
    f.check(len(lines) == 1 and lines[0].startswith("rigidsweep: error: "), f"not one error line: {run.err!r}")
    for p in patterns:
        f.check(re.search(p, run.err), f"the message does not name {p!r}")
    f.check(sorted(os.listdir(ctx.tmp)) == sorted(before + ["out"]), f"files left behind: {sorted(os.listdir(ctx.tmp))}")
    f.check(os.listdir(os.path.join(ctx.tmp, "out")) == [], "files left in out/")
    return 0 if not f.items else 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--examples", required=True, help="the folder examples/quality")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("case", nargs="?")
    a = ap.parse_args()
    gen = load_generator(a.examples)
    if a.list:
        print("\n".join(["generated"] + list(gen.CASES)))
        return 0
    f = Failures()
    tmp = tempfile.mkdtemp(prefix=f"quality_{a.case}_")
    try:
        if a.case == "generated":
            # The committed specs and mesh are what the generator writes.
            with contextlib.redirect_stdout(io.StringIO()):
                gen.main(tmp)
            for fn in sorted(os.listdir(tmp)):
                with open(os.path.join(tmp, fn)) as x, open(os.path.join(a.examples, fn)) as y:
                    f.check(x.read() == y.read(), f"examples/quality/{fn} differs from what the generator writes")
            return 0 if not f.items else 1
        if a.case not in gen.CASES:
            print(f"unknown case {a.case}")
            return 2
        for fn in os.listdir(a.examples):
            if fn.endswith(".msh") or fn == a.case + ".json":
                shutil.copy(os.path.join(a.examples, fn), tmp)
        ctx = Ctx(os.path.abspath(a.cli), a.examples, tmp)
        if a.case in IMPOSSIBLE:
            rc = run_impossible_case(ctx, a.case, f)
        else:
            rc = run_quality_case(ctx, a.case, gen.CASES[a.case], f)
        if f.items:
            print(f"{len(f.items)} failure(s)")
        return rc
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
