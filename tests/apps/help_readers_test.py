#!/usr/bin/python3
"""The help texts list exactly what each subcommand reads (issue 17, item 6).

    help_readers_test.py --cli PATH --examples DIR CASE    (exit 0 pass, 77 skip, else fail)
    help_readers_test.py --cli PATH --examples DIR --list

For each case the extensions named in `--help` for the input are compared with the extensions the
subcommand really reads: one small mesh is written by rigidsweep itself in every format it writes
(.obj .off .msh .vtk .vtu planar; .msh .vtk .vtu .pvtu .inp .exo hex; .svg), and each file is given to the
subcommand. An extension listed but refused, or read but not listed, fails the case. sweep_output
does the same for what `sweep --help` lists for -o against what `sweep -o` writes (.exo may be
missing from a build without Exodus), and checks that -o X.pvtu writes X.pvtu and one piece X_0.vtu.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

CASES = ["deform_input", "quality_hex_input", "quality_planar_input", "sweep_output"]
SKIP = 77
HANDLES = '{"handles": [{"name": "all", "region": {"box": [-1e9, -1e9, 1e9, 1e9]}}]}'


def run(cli, args, cwd):
    return subprocess.run([cli, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def listed(cli, sub, pattern):
    """Extensions in the help line of the input that matches `pattern` (a regex with one group)."""
    p = run(cli, [sub, "--help"], ".")
    if p.returncode != 0:
        raise AssertionError(f"{sub} --help exits {p.returncode}")
    text = " ".join(p.stdout.split())
    m = re.search(pattern, text)
    if not m:
        raise AssertionError(f"{sub} --help: no input line matching {pattern!r} in:\n{p.stdout}")
    return set(re.findall(r"\.[a-z]+", m.group(1)))


def samples(cli, examples, tmp):
    """Files of every format rigidsweep writes: planar ones from deform, hex ones from sweep."""
    with open(os.path.join(tmp, "h.json"), "w") as f:
        f.write(HANDLES)
    planar, hexes = {}, {}
    src = os.path.join(examples, "bar.obj")
    for ext in (".obj", ".off", ".msh", ".vtk", ".vtu"):
        out = os.path.join(tmp, "planar" + ext)
        p = run(cli, ["deform", src, "--handles", "h.json", "-o", out, "-q"], tmp)
        if p.returncode != 0:
            raise AssertionError(f"deform -o {out}: {p.stderr}")
        planar[ext] = out
    spec = os.path.join(examples, "sweep_circle_to_square.json")
    for ext in (".msh", ".vtk", ".vtu", ".pvtu", ".inp", ".exo"):
        out = os.path.join(tmp, "hex" + ext)
        p = run(cli, ["sweep", spec, "-o", out, "-q"], tmp)
        if p.returncode == 0:
            hexes[ext] = out
        elif ext != ".exo":  # .exo only when built with Exodus
            raise AssertionError(f"sweep -o {out}: {p.stderr}")
    svg = os.path.join(tmp, "preview.svg")
    p = run(cli, ["deform", src, "--handles", "h.json", "-o", os.path.join(tmp, "x.obj"), "--svg", svg, "-q"], tmp)
    if p.returncode != 0:
        raise AssertionError(f"deform --svg: {p.stderr}")
    return planar, hexes, svg


def reads(cli, sub, path, tmp, kind=None):
    if sub == "deform":
        args = ["deform", path, "--handles", "h.json", "-o", os.path.join(tmp, "out.obj"), "-q"]
    else:
        args = ["quality", path] + (["--kind", kind] if kind else [])
    # The sample meshes are valid, so a reader that takes the file exits 0.
    return run(cli, args, tmp).returncode == 0


def compare(name, help_set, files, cli, sub, tmp, kind=None):
    read_set = set()
    for ext, path in files.items():
        if reads(cli, sub, path, tmp, kind):
            read_set.add(ext)
    tested = set(files)
    if help_set & tested != read_set or not help_set <= tested:
        raise AssertionError(f"{name}: --help lists {sorted(help_set)}, the reader takes {sorted(read_set)} "
                             f"of the formats tried {sorted(tested)}")
    print(f"{name}: --help {sorted(help_set)} == read {sorted(read_set)}")


def sweep_output(cli, examples, hexes, tmp):
    help_set = listed(cli, "sweep", r"-o,--output FILE Hex mesh \(([^)]*)\)")
    written = set(hexes)
    spec = os.path.join(examples, "sweep_circle_to_square.json")
    for ext in (".obj", ".off", ".svg"):
        if run(cli, ["sweep", spec, "-o", os.path.join(tmp, "refused" + ext), "-q"], tmp).returncode == 0:
            written.add(ext)
    if help_set - {".exo"} != written - {".exo"} or not written <= help_set:
        raise AssertionError(f"sweep --help lists {sorted(help_set)} for -o, sweep writes {sorted(written)}")
    pieces = sorted(f for f in os.listdir(tmp) if f.startswith("hex_") and f.endswith(".vtu"))
    master = open(hexes[".pvtu"]).read()
    if pieces != ["hex_0.vtu"] or 'Source="hex_0.vtu"' not in master:
        raise AssertionError(f"-o hex.pvtu wrote pieces {pieces}; the master names {master.count('<Piece')} pieces")
    print(f"sweep_output: --help {sorted(help_set)}, written {sorted(written)}, .pvtu: master and {pieces}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--examples", required=True)
    ap.add_argument("--list", action="store_true")
    ap.add_argument("case", nargs="?")
    a = ap.parse_args()
    if a.list:
        print("\n".join(CASES))
        return 0
    tmp = tempfile.mkdtemp(prefix="help_readers_")
    try:
        planar, hexes, svg = samples(a.cli, a.examples, tmp)
        every = {**{e: p for e, p in hexes.items() if e not in planar}, **planar, ".svg": svg}
        if a.case == "deform_input":
            compare(a.case, listed(a.cli, "deform", r"MESH \S* ?REQUIRED Input mesh \(([^)]*)\)"), every,
                    a.cli, "deform", tmp)
        elif a.case == "quality_hex_input":
            hex_files = {**hexes, ".obj": planar[".obj"], ".off": planar[".off"], ".svg": svg}
            compare(a.case, listed(a.cli, "quality", r"Hex mesh \(([^)]*)\)"), hex_files, a.cli, "quality", tmp,
                    "hex")
        elif a.case == "sweep_output":
            sweep_output(a.cli, a.examples, hexes, tmp)
        elif a.case == "quality_planar_input":
            compare(a.case, listed(a.cli, "quality", r"planar tri/quad mesh \(([^)]*)\)"), every, a.cli,
                    "quality", tmp, "planar")
        else:
            print(f"unknown case {a.case}")
            return 1
    except AssertionError as e:
        print(f"FAIL: {e}")
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
