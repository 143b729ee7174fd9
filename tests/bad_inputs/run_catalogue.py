#!/usr/bin/python3
"""Runs the bad-input catalogue (cases.json here) against the built `rigidsweep` CLI.

    run_catalogue.py --cli PATH/TO/rigidsweep --examples DIR CASE   run one case (exit 0 pass, 1 fail)
    run_catalogue.py --cli none --examples none --list              print the case ids, one a line
    run_catalogue.py --cli none --examples none --check             check the catalogue itself

Each case runs in a fresh temporary folder holding its input files and an `out/` folder. Every
argument that starts with `out/` is an output: a "previous" version of it is created first, and
after a failing run the folder must hold exactly the files it held before, byte for byte (no new
file, no hidden temporary, the previous outputs untouched). stderr's last line must be
`rigidsweep: error: ...` containing every expected part; "internal error" never passes; stdout
must be empty. A case may run under an address-space limit (`rlimit_as_mb`), so a reader that
allocates a declared count before seeing the data fails the case. A case that hangs fails by its
timeout. docs/RELIABILITY.md describes the catalogue.
"""
import argparse
import base64
import json
import os
import random
import resource
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CATALOGUE = os.path.join(HERE, "cases.json")
FILES = os.path.join(HERE, "files")
SKIP = 77
VERBOSE = False


class Fail(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Fail(what)


def load():
    with open(CATALOGUE, encoding="utf-8") as f:
        return json.load(f)


class Ctx:
    def __init__(self, cli, examples, tmp):
        self.cli, self.examples, self.tmp = cli, examples, tmp
        self.mounted = None

    def subst(self, s):
        return s.replace("{examples}", self.examples).replace("{files}", FILES).replace("{tmp}", self.tmp)

    def run(self, args, timeout=60, rlimit_mb=None):
        # AddressSanitizer reserves terabytes of shadow address space, so an address-space limit
        # would stop an ASan build before main(). Under ASan (the asan preset sets ASAN_OPTIONS)
        # its allocator enforces the same bound instead: no single allocation above the limit.
        env = None
        asan = "ASAN_OPTIONS" in os.environ
        if rlimit_mb and asan:
            env = dict(os.environ)
            env["ASAN_OPTIONS"] = (env["ASAN_OPTIONS"] + f":max_allocation_size_mb={rlimit_mb}"
                                   ":allocator_may_return_null=1")

        def limit():
            if rlimit_mb and not asan:
                b = rlimit_mb * 1024 * 1024
                resource.setrlimit(resource.RLIMIT_AS, (b, b))
        try:
            p = subprocess.run([self.cli, *args], cwd=self.tmp, capture_output=True, timeout=timeout,
                               preexec_fn=limit, env=env)
        except subprocess.TimeoutExpired:
            raise Fail(f"no answer within {timeout} s (a hang?): {' '.join(args)}")
        return p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace")


# ---- input files ------------------------------------------------------------------------------
def transform(data, steps):
    """Byte-level mutations applied in order to a valid file (the catalogue's "transform" list)."""
    for t in steps:
        op = t[0]
        if op == "bom":
            data = b"\xef\xbb\xbf" + data
        elif op == "crlf":
            data = data.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
        elif op == "cr_only":
            data = data.replace(b"\n", b"\r")
        elif op == "truncate":  # keep this fraction of the bytes (0 < f < 1), or this many bytes
            n = t[1]
            data = data[: int(len(data) * n)] if isinstance(n, float) else data[:n]
        elif op == "replace":  # [old, new] or [old, new, count]
            old, new = t[1].encode(), t[2].encode()
            check(old in data, f"transform: {t[1]!r} not found in the file")
            data = data.replace(old, new, t[3]) if len(t) > 3 else data.replace(old, new)
        elif op == "replace_bytes":  # [hex old, hex new, count]
            old, new = bytes.fromhex(t[1]), bytes.fromhex(t[2])
            check(old in data, f"transform: bytes {t[1]} not found in the file")
            data = data.replace(old, new, t[3] if len(t) > 3 else -1)
        elif op == "after":  # [marker, hex bytes]: overwrite the bytes that follow the marker
            i = data.find(t[1].encode())
            check(i >= 0, f"transform: {t[1]!r} not found in the file")
            i += len(t[1])
            new = bytes.fromhex(t[2])
            data = data[:i] + new + data[i + len(new):]
        elif op == "append":
            data = data + t[1].encode()
        else:
            raise Fail(f"unknown transform {op!r}")
    return data


def make_file(ctx, name, spec, made):
    path = os.path.join(ctx.tmp, name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if isinstance(spec, dict) and "symlink" in spec:  # e.g. a name with an extension for /dev/zero
        os.symlink(spec["symlink"], path)
        made[name] = path
        return
    if isinstance(spec, str):
        data = ctx.subst(spec).encode("utf-8")
    elif "lines" in spec:
        data = ctx.subst("\n".join(spec["lines"]) + "\n").encode("utf-8")
    elif "json" in spec:
        data = ctx.subst(json.dumps(spec["json"], indent=1, ensure_ascii=False) + "\n").encode("utf-8")
    elif "file" in spec:
        with open(os.path.join(FILES, spec["file"]), "rb") as f:
            data = f.read()
    elif "example" in spec:
        with open(os.path.join(ctx.examples, spec["example"]), "rb") as f:
            data = f.read()
    elif "same_as" in spec:  # a file made earlier in this case
        with open(made[spec["same_as"]], "rb") as f:
            data = f.read()
    elif "convert" in spec:
        # A valid file of another format, written by the CLI itself: deform with the mesh's own
        # positions as handles-free run is not possible, so a fixed box handle and no iteration.
        src = ctx.subst(spec["convert"])
        rc, out, err = ctx.run(["deform", src, "--handles", ctx.subst(spec.get("handles", "{files}/fix_all.json")),
                                "-o", path, "--method", "laplace", "-q", *spec.get("args", [])])
        check(rc == 0, f"could not make {name} from {src}: {err}")
        with open(path, "rb") as f:
            data = f.read()
    elif "sweep" in spec:
        src = ctx.subst(spec["sweep"])
        rc, out, err = ctx.run(["sweep", src, "-o", path, "-q", *spec.get("args", [])], timeout=120)
        check(rc == 0, f"could not make {name} by sweeping {src}: {err}")
        with open(path, "rb") as f:
            data = f.read()
    elif "garbage" in spec:
        rnd = random.Random(spec.get("seed", 1))
        data = spec.get("prefix", "").encode() + bytes(rnd.randrange(256) for _ in range(spec["garbage"]))
    elif "base64" in spec:
        data = base64.b64decode(spec["base64"])
    else:
        raise Fail(f"{name}: unknown file spec {sorted(spec)}")
    if isinstance(spec, dict) and "transform" in spec:
        data = transform(data, spec["transform"])
    with open(path, "wb") as f:
        f.write(data)
    made[name] = path


def snapshot(root):
    files = {}
    for d, _, names in os.walk(root):
        for n in names:
            p = os.path.join(d, n)
            if os.path.islink(p):  # a link (to /dev/zero, say) is compared by its target
                files[os.path.relpath(p, root)] = ("link", os.readlink(p))
                continue
            with open(p, "rb") as f:
                files[os.path.relpath(p, root)] = f.read()
    return files


# ---- one case ---------------------------------------------------------------------------------
def run_case(ctx, c):
    made = {}
    for name, spec in c.get("files", {}).items():
        make_file(ctx, name, spec, made)
    os.makedirs(os.path.join(ctx.tmp, "out"), exist_ok=True)
    if c.get("tmpfs_kb"):
        # A real full disk: out/ becomes a tiny tmpfs (needs root; skipped where mount is refused).
        p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={c['tmpfs_kb']}k", "tmpfs",
                            os.path.join(ctx.tmp, "out")], capture_output=True, text=True)
        if p.returncode != 0:
            print(f"cannot mount a tmpfs here ({p.stderr.strip()}): skipped")
            return SKIP
        ctx.mounted = os.path.join(ctx.tmp, "out")
    args = [ctx.subst(a) for a in c["args"]]
    outputs = [a for a in args if a.startswith("out/")]
    for o in outputs:
        with open(os.path.join(ctx.tmp, o), "w") as f:
            f.write(f"previous contents of {o}\n")
    before = snapshot(ctx.tmp)

    rc, out, err = ctx.run(args, timeout=c.get("timeout", 60), rlimit_mb=c.get("rlimit_as_mb"))
    after = snapshot(ctx.tmp)
    shown = f"\n  command: rigidsweep {' '.join(c['args'])}\n  exit {rc}\n  stderr: {err!r}"
    check("internal error" not in err, "an internal error" + shown)
    check(rc == c["exit"], f"exit code {rc}, expected {c['exit']}" + shown)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    for part in c.get("stderr_absent", []):
        check(part not in err, f"stderr has {part!r}" + shown)

    if c["exit"] == 0:
        if VERBOSE and err:
            print(f"  {err.rstrip()}")
        for part in c.get("stderr", []) + c.get("notes", []):
            check(part in err, f"stderr lacks {part!r}" + shown)
        for o in outputs:
            check(after.get(o, b"").startswith(b"previous contents") is False, f"{o} was not written" + shown)
        new = sorted(set(after) - set(before))
        check(not new, f"unexpected files after a successful run: {new}" + shown)
        return
    check(out == "", f"stdout after an error: {out!r}" + shown)
    # One error line, last (CLI11's usage errors add a hint after it); notes may come before.
    errors = [ln for ln in lines if ln.startswith("rigidsweep: error: ")]
    check(len(errors) == 1, "stderr does not hold exactly one 'rigidsweep: error: ...' line" + shown)
    after_error = lines[lines.index(errors[0]) + 1:]
    check(all(ln.startswith("Run 'rigidsweep --help'") for ln in after_error),
          "stderr goes on after the error line" + shown)
    check(all(ln.startswith("rigidsweep: ") for ln in lines[:lines.index(errors[0])]),
          "stderr has unprefixed lines before the error" + shown)
    message = errors[0]
    if VERBOSE:
        print(f"  {message}")
    for part in c.get("notes", []):
        check(part in err, f"stderr lacks the note {part!r}" + shown)
    for part in c.get("stderr", []):
        check(part in message, f"the error lacks {part!r}" + shown)
    new = sorted(set(after) - set(before))
    check(not new, f"files left behind after a failure: {new}" + shown)
    changed = sorted(k for k in before if after.get(k) != before[k])
    check(not changed, f"files changed or removed by a failing run: {changed}" + shown)


def check_catalogue(cat):
    """The catalogue itself: unique ids, known fields, every issue item covered by a case."""
    ids = [c["id"] for c in cat["cases"]]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    check(not dup, f"duplicate case ids: {dup}")
    known = {"id", "item", "what", "files", "args", "exit", "stderr", "notes", "stderr_absent", "rlimit_as_mb",
             "timeout", "tmpfs_kb"}
    items = cat["items"]
    covered = set()
    for c in cat["cases"]:
        extra = set(c) - known
        check(not extra, f"{c['id']}: unknown fields {sorted(extra)}")
        for f in ("id", "item", "what", "args", "exit"):
            check(f in c, f"{c['id']}: missing field {f!r}")
        check(c["item"] in items, f"{c['id']}: item {c['item']!r} is not one of the catalogue's items")
        check(c["exit"] == 0 or c.get("stderr"), f"{c['id']}: a failing case must name expected stderr parts")
        covered.add(c["item"])
    missing = sorted(set(items) - covered)
    check(not missing, f"issue items without a case: {missing}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--examples", required=True)
    ap.add_argument("case", nargs="?")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("-v", "--verbose", action="store_true", help="print the error line")
    a = ap.parse_args()
    global VERBOSE
    VERBOSE = a.verbose
    cat = load()
    if a.list:
        print("catalogue")
        print("\n".join(c["id"] for c in cat["cases"]))
        return 0
    if a.check or a.case == "catalogue":
        try:
            check_catalogue(cat)
        except Fail as e:
            print(f"FAIL catalogue: {e}")
            return 1
        print(f"ok catalogue ({len(cat['cases'])} cases, {len(cat['items'])} items)")
        return 0
    cases = {c["id"]: c for c in cat["cases"]}
    if a.case not in cases:
        print(f"unknown case {a.case!r}")
        return 1
    tmp = tempfile.mkdtemp(prefix=f"rigidsweep_bad_{a.case}_")
    ctx = Ctx(os.path.abspath(a.cli), os.path.abspath(a.examples), tmp)
    try:
        if run_case(ctx, cases[a.case]) == SKIP:
            return SKIP
    except Fail as e:
        print(f"FAIL {a.case}: {e}")
        return 1
    finally:
        if ctx.mounted:
            subprocess.run(["umount", ctx.mounted], capture_output=True)
        if a.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"ok {a.case}: {cases[a.case]['what']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
