#!/usr/bin/env python3
"""Runs the command blocks of README.md and docs/*.md and compares the output they show with what
the programs print.

A command block is an indented (or ```console / ```sh) block whose lines start with `$ `; the lines
after a command, up to the next `$ `, are its shown output. A command ending in `\\` goes on on the
next line. A ```python block is a program, run as it is. Each document's blocks run in order in one
scratch directory, which holds links to the checkout (build/, assets/, examples/, ...) and a copy
of docs/, so a block may use what an earlier one made.

The comparison:
- no output shown: the command must succeed (exit 0), what it prints is not compared;
- output shown: the same lines as stdout and stderr together, exactly (trailing blanks aside);
  output that starts with `ductile: ` is an error message, and the command must then exit 2;
- a block's options, on a line `<sub>doc test: OPTION; OPTION</sub>` just before it, shown in the
  rendered page:
    skip: REASON              not run (listed in this test's output with the reason)
    prefix                    each shown line is the start of the printed one (long lines cut)
    timings within a factor of F
                              a number followed by a unit of time or speed (s, ms, us/step,
                              updates/s, steps/s, frames per second, ...) may differ by a factor up
                              to F; every other number and all the text exactly
    numbers within a factor of F
                              every number may (a benchmark table); the docs use F = 10: on this
                              shared 2-core machine, with the rest of the suite running beside the
                              doc test, a frame rate has come out 5.7 times below an idle run's
                              (the speeds themselves are measured by the benchmark programs, whose
                              outputs are committed under docs/results/)
    columns C, D not compared a table whose columns C and D (counted from 1, split at blanks) are
                              timings: the other columns exactly
    output is the table that follows
                              the output is the Markdown table right under the block
    output not compared: WHY  run, but only the exit code checked (figures too noisy for a factor)
    runs with NEW for OLD     the block runs with the text OLD of its commands replaced by NEW
                              (a smaller budget; its output is then not compared)
    image A like B            after the block, the PNG A (made by it) is compared loosely with the
                              committed B: the same size, and each of 16 x 16 tiles of the same
                              mean colour to 12 levels of 255, so that a missing panel shows (the
                              picture without the scene and baselines panels is 30 levels off)

A block of commands without `$ ` prompts (a synopsis with [OPTIONS]) must carry `skip:`.

Usage: doc_test.py --build BUILD_DIR --source SOURCE_DIR [--files F.md ...] [--match TEXT]
       doc_test.py --self-test --build BUILD_DIR --source SOURCE_DIR
Exit 0 when every block that ran matched, 1 otherwise.
"""
import argparse
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

COMMAND_LIKE = re.compile(r"^(\$ |build/|ductile |python3? |PYTHONPATH=|scripts/|cmake |for |CC=|\./|\.venv/|parallel |"
                          r"cp |cmp |git |time |env |ffmpeg |sudo |apt-get )")
DIRECTIVE = re.compile(r"^\s*<sub>doc test: (.*)</sub>\s*$")
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
TIMING_UNIT = re.compile(r"\s*(?:s\b|ms\b|us\b|us/step|updates/s|upd/s|steps/s|frames per second|fps|"
                         r"GFLOP/s|min\b)")
TIMEOUT_S = 900


def docs_of(source):
    """README.md and every docs/*.md."""
    return ["README.md"] + sorted(os.path.join("docs", f) for f in os.listdir(os.path.join(source, "docs"))
                                  if f.endswith(".md"))


def results_docs_of(source):
    """The write-ups of the results: docs/results/*.md and docs/results/*/README.md (their command
    blocks are long runs, not run here; their figures are checked)."""
    results = os.path.join(source, "docs", "results")
    out = [os.path.join("docs", "results", f) for f in os.listdir(results) if f.endswith(".md")]
    out += [os.path.join("docs", "results", d, "README.md") for d in os.listdir(results)
            if os.path.isfile(os.path.join(results, d, "README.md"))]
    return sorted(out)


class Block:
    def __init__(self, path, line, kind, lines, options):
        self.path, self.line, self.kind, self.lines, self.options = path, line, kind, lines, options

    def where(self):
        return f"{self.path}:{self.line}"


def parse_options(text):
    opts = {}
    if "skip:" in text:  # the reason is the rest of the line, semicolons and all
        text, opts["skip"] = text.split("skip:", 1)
        opts["skip"] = opts["skip"].strip()
    for part in [p.strip() for p in text.split(";") if p.strip()]:
        if part.startswith("skip:"):
            opts["skip"] = part[5:].strip()
        elif part.startswith("output not compared:"):
            opts["no_compare"] = part.split(":", 1)[1].strip()
        elif m := re.fullmatch(r"columns ([0-9, ]+) not compared", part):
            opts["skip_columns"] = {int(c) for c in m.group(1).replace(" ", "").split(",") if c}
        elif part == "output is the table that follows":
            opts["table_after"] = True
        elif part == "prefix":
            opts["prefix"] = True
        elif m := re.fullmatch(r"(timings|numbers) within a factor of ([0-9.]+)", part):
            opts[m.group(1)] = float(m.group(2))
        elif m := re.fullmatch(r"runs with (.+) for (.+)", part):
            opts.setdefault("replace", []).append((m.group(2).strip().strip("`"), m.group(1).strip().strip("`")))
        elif m := re.fullmatch(r"image (\S+) like (\S+)", part):
            opts.setdefault("images", []).append((m.group(1).strip("`"), m.group(2).strip("`")))
        else:
            raise ValueError(f"unknown doc test option '{part}' (see tests/docs/doc_test.py)")
    return opts


def blocks_of(path, text):
    """The code blocks of a Markdown file: (kind, first line number, lines, options)."""
    lines = text.split("\n")
    out, i, pending = [], 0, None
    while i < len(lines):
        s = lines[i]
        if m := DIRECTIVE.match(s):
            try:
                pending = (i, parse_options(m.group(1)))
            except ValueError as e:
                pending = (i, {"error": str(e)})
            i += 1
            continue
        if s.startswith("```"):
            lang = s[3:].strip()
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            body = lines[i + 1:j]
            kind = "python" if lang in ("python", "py") else "shell" if lang in ("", "console", "sh", "bash", "shell") \
                else None
            opts = pending[1] if pending and i - pending[0] <= 2 else {}
            if kind:
                out.append(Block(path, i + 2, kind, body, opts))
            pending, i = None, j + 1
            continue
        if s.startswith("    ") and (i == 0 or not lines[i - 1].strip()):
            j = i
            while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
                j += 1
            while j > i and not lines[j - 1].strip():
                j -= 1
            body = [x[4:] for x in lines[i:j]]
            opts = pending[1] if pending and i - pending[0] <= 2 else {}
            if opts.get("table_after"):  # the output, rendered as a Markdown table under the command
                k = j
                while k < len(lines) and lines[k].startswith("|"):
                    body.append(lines[k])
                    k += 1
                j = k
            elif j < len(lines) and lines[j].strip():
                # a line right under the block, not indented: Markdown makes it prose, the reader
                # sees output that is not in the block
                opts = dict(opts, error=f"line {j + 1} follows the block without a blank line or indentation")
            out.append(Block(path, i + 1, "shell", body, opts))
            pending, i = None, j
            continue
        i += 1
    return out


def commands_of(block):
    """[(command, shown output lines)] of a shell block; [] when it has no `$ ` prompts."""
    cmds, i, body = [], 0, block.lines
    if not any(line.startswith("$ ") for line in body):
        return []
    while i < len(body):
        if not body[i].startswith("$ "):
            if not cmds:
                raise ValueError(f"'{body[i][:60]}' before the block's first `$ ` command")
            cmds[-1][1].append(body[i])
            i += 1
            continue
        cmd = body[i][2:]
        while cmd.rstrip().endswith("\\") and i + 1 < len(body):
            i += 1
            cmd = cmd.rstrip()[:-1] + " " + body[i].strip()
        cmds.append((cmd, []))
        i += 1
    return cmds


def split_numbers(line):
    """The line as text pieces and numbers: (texts, [(number text, is_timing)])."""
    texts, nums, pos = [], [], 0
    for m in NUMBER.finditer(line):
        if m.start() > 0 and (line[m.start() - 1].isalpha() or line[m.start() - 1] == "_"):
            continue  # part of a word (seed_0, x86_64, float32)
        texts.append(line[pos:m.start()])
        nums.append((m.group(), bool(TIMING_UNIT.match(line, m.end()))))
        pos = m.end()
    texts.append(line[pos:])
    return texts, nums


def same_line(shown, got, opts):
    shown, got = shown.rstrip(), got.rstrip()
    if opts.get("prefix") and shown:
        got = got[:len(shown)]
    if shown == got:
        return True
    if opts.get("skip_columns"):
        a, b = shown.split(), got.split()
        keep = [k for k in range(len(a)) if k + 1 not in opts["skip_columns"]]
        return len(a) == len(b) and all(a[k] == b[k] for k in keep)
    factor = opts.get("numbers") or opts.get("timings")
    if not factor:
        return False
    ts, ns = split_numbers(shown)
    tg, ng = split_numbers(got)
    if len(ns) != len(ng) or [" ".join(t.split()) for t in ts] != [" ".join(t.split()) for t in tg]:
        return False
    for (a, timing), (b, _) in zip(ns, ng):
        if a == b:
            continue
        if not (opts.get("numbers") or timing):
            return False
        x, y = float(a), float(b)
        if x == 0 or y == 0 or (x < 0) != (y < 0) or not (1 / factor <= y / x <= factor):
            return False
    return True


def compare(shown, printed, opts):
    """None if the printed lines match the shown ones, else a description of the first difference."""
    got = printed.rstrip("\n").split("\n") if printed.strip() else []
    shown = [s for s in shown]
    while shown and not shown[-1].strip():
        shown.pop()
    for k in range(max(len(shown), len(got))):
        a = shown[k] if k < len(shown) else "<no line>"
        b = got[k] if k < len(got) else "<no line>"
        if k >= len(shown) or k >= len(got) or not same_line(a, b, opts):
            return f"line {k + 1}: the doc shows\n      {a}\n    the program printed\n      {b}"
    return None


# [SECTION] images

def read_png(path):
    """(width, height, rows of RGB(A) bytes) of an 8-bit non-interlaced PNG."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", chunk)
            if depth != 8 or colour not in (2, 6) or interlace:
                raise ValueError(f"{path}: only 8-bit RGB or RGBA, not interlaced")
            bpp = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b, c = prev[x], prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, bpp, rows


def tile_means(png, tiles=16):
    w, h, bpp, rows = png
    out = []
    for ty in range(tiles):
        for tx in range(tiles):
            s, n = [0, 0, 0], 0
            for y in range(ty * h // tiles, (ty + 1) * h // tiles, 2):
                row = rows[y]
                for x in range(tx * w // tiles, (tx + 1) * w // tiles, 2):
                    for c in range(3):
                        s[c] += row[x * bpp + c]
                    n += 1
            out.append([v / n for v in s])
    return out


def compare_images(made, committed, tolerance=12.0):
    a, b = read_png(made), read_png(committed)
    if a[:2] != b[:2]:
        return f"{made} is {a[0]}x{a[1]}, {committed} {b[0]}x{b[1]}"
    worst = max((max(abs(p - q) for p, q in zip(ta, tb)), k) for k, (ta, tb) in
                enumerate(zip(tile_means(a), tile_means(b))))
    if worst[0] > tolerance:
        return (f"{made} differs from {committed} in tile ({worst[1] % 16}, {worst[1] // 16}) of 16 x 16 by "
                f"{worst[0]:.1f} levels of 255 in the mean colour (at most {tolerance})")
    return None


# [SECTION] running

def scratch_dir(source, build):
    d = tempfile.mkdtemp(prefix="doc_test_")
    for name in os.listdir(source):
        if name in ("docs", ".git", "out", "runs", ".venv", "venv") or name.startswith("build"):
            continue
        os.symlink(os.path.join(source, name), os.path.join(d, name))
    os.symlink(build, os.path.join(d, "build"))
    shutil.copytree(os.path.join(source, "docs"), os.path.join(d, "docs"), symlinks=True)
    return d


def environment(build, scratch):
    env = dict(os.environ)
    shims = os.path.join(scratch, ".shims")
    os.makedirs(shims, exist_ok=True)
    py = os.environ.get("DOC_TEST_PYTHON", "/usr/bin/python3")
    if not os.path.exists(os.path.join(shims, "python3")):
        os.symlink(py, os.path.join(shims, "python3"))
    env["PATH"] = shims + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = os.path.join(build, "python")
    env.pop("DUCTILE", None)
    return env


def run_block(block, scratch, env, log):
    """Runs one block; returns a list of failure messages."""
    opts = block.options
    if block.kind == "python":
        code = "\n".join(block.lines) + "\n"
        for old, new in opts.get("replace", []):
            if old not in code:
                return [f"`runs with ... for {old}`: the program does not hold '{old}'"]
            code = code.replace(old, new)
        p = subprocess.run([env["PATH"].split(os.pathsep)[0] + "/python3", "-c", code], cwd=scratch, env=env,
                           capture_output=True, text=True, timeout=TIMEOUT_S)
        if p.returncode != 0:
            return [f"the program exited {p.returncode}:\n{p.stderr.strip()[-2000:]}"]
        return []
    try:
        cmds = commands_of(block)
    except ValueError as e:
        return [str(e)]
    fails = []
    for old, _ in opts.get("replace", []):
        if not any(old in cmd for cmd, _ in cmds):
            return [f"`runs with ... for {old}`: no command of the block holds '{old}'"]
    for cmd, shown in cmds:
        run = cmd
        for old, new in opts.get("replace", []):
            run = run.replace(old, new)
        t0 = time.time()
        try:
            # stdout and stderr in one stream, in the order a terminal shows them
            p = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", run], cwd=scratch, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            fails.append(f"$ {run}\n    did not finish in {TIMEOUT_S} s")
            break
        log.append(f"  {time.time() - t0:6.1f} s  $ {run[:110]}")
        error_shown = bool(shown) and shown[0].startswith("ductile: ")
        expected_code = 2 if error_shown else 0
        if p.returncode != expected_code:
            fails.append(f"$ {run}\n    exited {p.returncode}, expected {expected_code}\n    output: "
                         f"{p.stdout.strip()[-1500:]}")
            break
        if shown and not opts.get("replace") and not opts.get("no_compare"):
            diff = compare(shown, p.stdout, opts)
            if diff:
                fails.append(f"$ {run}\n    {diff}")
    for made, committed in opts.get("images", []):
        if not fails:
            diff = compare_images(os.path.join(scratch, made), os.path.join(scratch, committed))
            if diff:
                fails.append(diff)
    return fails


def check_files(files, source, build, match=None, verbose=True):
    """Runs every block of the files; returns (failures, skipped, ran)."""
    failures, skipped, ran, log = [], [], 0, []
    for rel in files:
        path = rel if os.path.isabs(rel) else os.path.join(source, rel)
        text = open(path, encoding="utf-8").read()
        name = os.path.relpath(path, source) if path.startswith(source) else rel
        scratch = scratch_dir(source, build)
        env = environment(build, scratch)
        try:
            for b in blocks_of(name, text):
                if match and not any(match in line for line in b.lines):
                    continue
                if "error" in b.options:
                    failures.append(f"{b.where()}: {b.options['error']}")
                    continue
                if "skip" in b.options:
                    skipped.append(f"{b.where()}: {b.options['skip']}")
                    continue
                if b.kind == "shell" and not any(x.startswith("$ ") for x in b.lines):
                    first = next((x.strip() for x in b.lines if x.strip()), "")
                    if COMMAND_LIKE.match(first):
                        failures.append(f"{b.where()}: a command block without `$ ` prompts and no `skip:` "
                                        f"({first[:60]})")
                    continue
                log.append(f"{b.where()}")
                t0 = time.time()
                for f in run_block(b, scratch, env, log):
                    failures.append(f"{b.where()}: {f}")
                ran += 1
                if verbose:
                    print(f"{b.where()}: {'ran' if not failures or not failures[-1].startswith(b.where()) else 'FAILED'}"
                          f" in {time.time() - t0:.1f} s", flush=True)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
    return failures, skipped, ran, log


# [SECTION] figures and their files

SPEED = re.compile(r"\d[\d,.]*\s*(?:(?:control |environment |training )?steps (?:per second|/s)|steps/s|updates/s|"
                   r"upd/s|updates per second|frames per second|fps|us/step|GFLOP/s|minutes|min\b|hours)")
FILE_REF = re.compile(r"`?((?:docs/)?results/[\w./{},*-]+|tests/[\w./-]+|bench/[\w./-]+)`?")


def unsourced_figures(path, text, source):
    """Paragraphs of prose (tables too) stating a speed or a wall time without naming a committed
    file it comes from (docs/results/..., or a test or benchmark program); figures inside command
    blocks are checked by running them."""
    out, para, start, in_fence = [], [], 0, False
    lines = text.split("\n") + [""]
    for n, line in enumerate(lines, 1):
        if line.startswith("```"):
            in_fence = not in_fence
            continue
        if in_fence or line.startswith("    ") and not para:
            continue
        if line.strip() and not line.startswith("#"):
            if not para:
                start = n
            para.append(line)
            continue
        body = " ".join(para)
        para = []
        # a target or a budget is a figure to reach, not a measurement; the doc test's own options
        # are not prose
        body = " ".join(x for x in re.split(r"(?<=\.) ", re.sub(r"<sub>doc test:.*?</sub>", "", body))
                        if "target" not in x.lower() and "budget" not in x.lower())
        figures = SPEED.findall(body)
        if not figures:
            continue
        refs = [m.group(1).rstrip(".,)") for m in FILE_REF.finditer(body)]
        def exists(r):
            r = r if r.startswith(("docs/", "tests/", "bench/")) else "docs/" + r
            base = re.split(r"[{*]", r)[0]
            return os.path.exists(os.path.join(source, base)) or bool(
                [f for f in os.listdir(os.path.dirname(os.path.join(source, base)) or ".")
                 if f.startswith(os.path.basename(base))] if os.path.isdir(os.path.dirname(
                    os.path.join(source, base))) else [])
        if not any(exists(r) for r in refs):
            out.append(f"{path}:{start}: {', '.join(figures[:4])}{' ...' if len(figures) > 4 else ''}")
    return out


def self_test(source, build):
    """The checker passes each block below unchanged, and fails it with a command or a shown output
    changed: an exact block, a `prefix` block and a table that follows its command."""
    marker = "$ build/ductile goal --sine 0.03,8,3.5 --out goal.json"
    row = "elastic cantilever tip deflection                                 9.66231e-05"
    cases = [  # file, blocks with this text, what to change, expected to fail
        ("README.md", "--out goal.json", None, False),
        ("README.md", "--out goal.json", (marker, marker.replace("0.03,8,3.5", "0.03,8,3.0")), True),
        ("README.md", "--out goal.json", (marker, marker.replace("--sine", "--sinus")), True),
        ("README.md", "$ build/ductile verify", None, False),
        ("README.md", "$ build/ductile verify", (row, row.replace("9.66231e-05", "9.66232e-05")), True),
        ("docs/results.md", "ductile leaderboard", None, False),
        ("docs/results.md", "ductile leaderboard", ("| robust | 0.25 |", "| robust | 0.30 |"), True),
    ]
    ok = True
    with tempfile.TemporaryDirectory() as d:
        for rel, match, change, expect_fail in cases:
            text = open(os.path.join(source, rel), encoding="utf-8").read()
            if change:
                if change[0] not in text:
                    print(f"self-test: {rel} lacks the text it changes ({change[0]})")
                    return 1
                text = text.replace(change[0], change[1], 1)
            copy = os.path.join(d, os.path.basename(rel))
            open(copy, "w", encoding="utf-8").write(text)
            failures, _, ran, _ = check_files([copy], source, build, match=match, verbose=False)
            good = ran >= 1 and bool(failures) == expect_fail
            ok = ok and good
            label = f"{rel}, '{match}' " + (f"with '{change[0].strip()[:40]}' -> '{change[1].strip()[:40]}'"
                                              if change else "unchanged")
            print(f"self-test, {label}: {'fails' if failures else 'passes'} ({'as it should' if good else 'WRONG'})")
            for f in failures:
                print("    " + f.replace("\n", "\n    "))
    return 0 if ok else 1


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", required=True, help="the build directory (ductile, python/)")
    p.add_argument("--source", required=True, help="the checkout")
    p.add_argument("--files", nargs="*", help="Markdown files (default: README.md and docs/*.md)")
    p.add_argument("--match", help="only the blocks with this text")
    p.add_argument("--self-test", action="store_true", help="check that a changed README command fails")
    p.add_argument("--figures", action="store_true",
                   help="list paragraphs with a speed or wall time and no committed file behind it")
    a = p.parse_args()
    source, build = os.path.abspath(a.source), os.path.abspath(a.build)
    if not os.access(os.path.join(build, "ductile"), os.X_OK):
        print(f"doc_test: {build}/ductile: not an executable (build first)", file=sys.stderr)
        return 2
    if a.self_test:
        return self_test(source, build)
    if a.figures:
        bad = []
        for rel in a.files or docs_of(source) + results_docs_of(source):
            bad += unsourced_figures(rel, open(os.path.join(source, rel), encoding="utf-8").read(), source)
        for b in bad:
            print(b)
        print(f"{len(bad)} paragraphs state a speed or a wall time without naming the committed file it comes from")
        return 1 if bad else 0
    t0 = time.time()
    failures, skipped, ran, log = check_files(a.files or docs_of(source), source, build, a.match)
    print(f"\n{ran} blocks ran in {time.time() - t0:.0f} s; {len(skipped)} not run:")
    for s in skipped:
        print("  " + s)
    print("\ncommands and their times:\n" + "\n".join(log))
    if failures:
        print(f"\n{len(failures)} failures:")
        for f in failures:
            print("  " + f.replace("\n", "\n  "))
        return 1
    print("\nevery block that ran matches its doc")
    return 0


if __name__ == "__main__":
    sys.exit(main())
