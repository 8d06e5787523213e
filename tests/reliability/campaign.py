#!/usr/bin/env python3
"""A mutation campaign over ductile's readers, its Python API and process faults.

    /usr/bin/python3 tests/reliability/campaign.py --exe build/ductile --python-path build/python \
        --seed 20261223 --cases 1800 --out docs/results/reliability/campaign_20261223

Each case mutates a valid input (a goal file, a configuration, a `--set` text, an actions or points
CSV, a checkpoint, a run's progress.csv and config.toml, a GUI script), runs the command that reads
it (release build, one process per case, a timeout) and classifies the outcome:

  accepted   exit 0                      refused   exit 2 with one line on stderr
  failed     exit 1 with one line        crash     killed by a signal, or another exit code
  hang       the timeout passed          multi_line  a refusal or failure of more than one line
  wrong_accept  exit 0 on a mutation that makes the input invalid (NaN, a syntax break, an
             unknown key, a flipped checkpoint byte, ...: each mutator says whether it must be
             refused)

Python cases run one per interpreter (a crash kills only its case): the same outcomes, with an
exception of ValueError, TypeError, RuntimeError, OSError or KeyError as `refused` and any other
as `unexpected`. Process faults: train killed (SIGKILL) or stopped (SIGINT, SIGTERM) at random
times and resumed, ending byte for byte as an uninterrupted run; writes to a full and to a
read-only filesystem (root only: tmpfs mounts). Writes summary.md (the table) and cases.csv (every
case: reader, mutator, outcome, exit code, first stderr line) to --out. Exit 1 if any case is a
crash, a hang, a wrong accept, a multi-line error or an unexpected exception.
"""

import argparse
import csv
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

BAD = ("crash", "hang", "wrong_accept", "multi_line", "unexpected")
OUTCOMES = ("accepted", "refused", "failed") + BAD
SPECIAL_NUMBERS = ("nan", "-nan", "inf", "-inf", "1e309", "-1e309", "1e300", "-1", "0", "-0", "1e-320",
                   "99999999999999999999999", "0x10", "1_0", "+", "", "--1", "1e", ".", "1.0.0")


def error_lines(stderr):
    """The lines of stderr that are not progress (carriage-return) lines or warnings."""
    out = []
    for line in stderr.replace("\r", "\n").split("\n"):
        line = line.strip()
        if not line or line.startswith("ductile: warning") or re.match(r"^[a-z ]+: .*\d+ ?%", line):
            continue
        out.append(line)
    return out


def classify(rc, stderr, must_refuse, timed_out):
    if timed_out:
        return "hang"
    if rc < 0 or rc not in (0, 1, 2, 75):
        return "crash"
    if rc == 0:
        return "wrong_accept" if must_refuse else "accepted"
    if rc == 75:
        return "failed"
    lines = error_lines(stderr)
    if len(lines) != 1 or not lines[0].startswith("ductile: "):
        return "multi_line"
    return "refused" if rc == 2 else "failed"


class Campaign:
    def __init__(self, args):
        self.args = args
        self.exe = os.path.abspath(args.exe)
        self.root = os.path.abspath(args.source)
        self.rng = random.Random(args.seed)
        self.tmp = tempfile.mkdtemp(prefix="ductile_campaign_")
        self.rows = []

    # -- running ---------------------------------------------------------------------------
    def run(self, reader, mutator, must_refuse, argv, timeout=None, cwd=None, keep=None):
        timeout = timeout or self.args.timeout
        try:
            p = subprocess.run([self.exe, *argv], capture_output=True, text=True, errors="replace",
                               timeout=timeout, cwd=cwd or self.tmp)
            rc, err, timed_out = p.returncode, p.stderr, False
        except subprocess.TimeoutExpired as e:
            rc, err, timed_out = -999, (e.stderr or b"").decode("utf-8", "replace") if isinstance(e.stderr, bytes) else (e.stderr or ""), True
        outcome = classify(rc, err, must_refuse, timed_out)
        first = (error_lines(err) or [""])[0][:160]
        self.rows.append((reader, mutator, outcome, rc, first))
        if outcome in BAD:  # the input that did it, for the report (OUT/defects/)
            d = os.path.join(self.args.out, "defects")
            os.makedirs(d, exist_ok=True)
            with open(os.path.join(d, f"case_{len(self.rows)}.txt"), "w") as fh:
                fh.write(" ".join(argv) + "\n" + err)
            for path in (keep or []):
                if os.path.isfile(path):
                    shutil.copy(path, os.path.join(d, f"case_{len(self.rows)}_" + os.path.basename(path)))
        return outcome

    def scratch(self, name):
        d = os.path.join(self.tmp, name)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        return d

    # -- mutators on bytes and text (each returns (new, must_refuse, name)) -----------------
    def byte_mutation(self, data, binary_checked=False):
        """`binary_checked`: every change must be refused (a checksummed file)."""
        r = self.rng
        kind = r.choice(["flip", "truncate", "insert", "delete", "duplicate", "zero", "append"])
        n = len(data)
        if kind == "flip":
            i = r.randrange(n)
            new = data[:i] + bytes([data[i] ^ (1 << r.randrange(8))]) + data[i + 1:]
        elif kind == "truncate":
            new = data[: r.randrange(n)]
        elif kind == "insert":
            i = r.randrange(n + 1)
            new = data[:i] + bytes(r.randrange(256) for _ in range(r.randint(1, 8))) + data[i:]
        elif kind == "delete":
            i = r.randrange(n)
            new = data[:i] + data[i + r.randint(1, 16):]
        elif kind == "duplicate":
            i = r.randrange(n)
            j = min(n, i + r.randint(1, 64))
            new = data[:j] + data[i:j] + data[j:]
        elif kind == "zero":
            i = r.randrange(n)
            new = data[:i] + bytes(min(16, n - i)) + data[i + 16:]
        else:
            new = data + bytes(r.randrange(256) for _ in range(r.randint(1, 32)))
        return new, binary_checked and new != data, "bytes_" + kind

    def number_positions(self, text):
        """Spans of the numbers of a text, but for those in a comment (after '#' on its line)."""
        spans = []
        for m in re.finditer(r"(?<![A-Za-z_])-?\d+(\.\d+)?([eE][-+]?\d+)?", text):
            line_start = text.rfind("\n", 0, m.start()) + 1
            if "#" not in text[line_start:m.start()]:
                spans.append(m.span())
        return spans

    def text_number(self, text, must=False):
        """A number of the text replaced by a special one; NaN and infinities must be refused
        when `must` (a reader of finite values)."""
        spans = self.number_positions(text)
        if not spans:
            return text, False, "number_none"
        a, b = self.rng.choice(spans)
        v = self.rng.choice(SPECIAL_NUMBERS)
        refuse = must and v in ("nan", "-nan", "inf", "-inf", "1e309", "-1e309")
        return text[:a] + v + text[b:], refuse, "number_" + (v or "empty")

    # -- readers -----------------------------------------------------------------------------
    def goal_files(self, count):
        seeds = [os.path.join(self.root, "assets", "goals", f) for f in ("default.json", "bend_10mm.json", "bend_30mm.json")]
        seeds.append(os.path.join(self.root, "assets", "goals", "test", "goal_0007.json"))
        d = self.scratch("goal")
        for k in range(count):
            src = self.rng.choice(seeds)
            text = open(src, encoding="utf-8").read()
            kind = self.rng.random()
            if kind < 0.3:
                new, must, name = self.text_number(text, must=True)
                # JSON has no NaN or infinity literals, and curvatures and points must be finite
                must = must or name in ("number_nan", "number_-nan", "number_inf", "number_-inf")
            elif kind < 0.45:
                cut = self.rng.randrange(1, len(text.rstrip()) - 1)
                new, must, name = text[:cut], True, "json_truncate"  # an unterminated document
            elif kind < 0.6:
                obj = json.loads(text)
                key = self.rng.choice(["curvature", "tracked_points", "wire", "format", "version"])
                obj.pop(key, None)
                new, must, name = json.dumps(obj), key in ("curvature", "format"), "json_drop_" + key
            elif kind < 0.7:
                obj = json.loads(text)
                obj["curvature"] = obj["curvature"][: self.rng.randrange(len(obj["curvature"]))]
                new, must, name = json.dumps(obj), True, "json_short_curvature"
            else:
                b, must, name = self.byte_mutation(text.encode())
                new = b.decode("latin-1")
            f = os.path.join(d, f"g{k}.json")
            with open(f, "w", encoding="latin-1") as fh:
                fh.write(new)
            config = ["--config", os.path.join(self.root, "assets", "tasks", "goal_conditioned.toml")] if "test" in src else []
            self.run("goal file", name, must, keep=[f], argv=["rollout", "--goal", f, "--sine", "0.02,8,0.2", "--steps", "2",
                                              *config, "--out", os.path.join(d, f"r{k}")])

    def configs(self, count):
        tasks = os.path.join(self.root, "assets", "tasks")
        seeds = [os.path.join(tasks, f) for f in sorted(os.listdir(tasks)) if f.endswith(".toml")]
        seeds += [os.path.join(self.root, "assets", "scenes", f) for f in sorted(os.listdir(os.path.join(self.root, "assets", "scenes")))]
        d = self.scratch("config")
        for k in range(count):
            text = open(self.rng.choice(seeds), encoding="utf-8").read()
            kind = self.rng.random()
            if kind < 0.35:
                new, must, name = self.text_number(text, must=True)
            elif kind < 0.5:
                lines = text.split("\n")
                sections = [i for i, l in enumerate(lines) if l.startswith("[")] or [0]
                i = self.rng.choice(sections)
                lines.insert(i + 1, "zz_unknown_key = 1")
                new, must, name = "\n".join(lines), True, "toml_unknown_key"
            elif kind < 0.6:
                new, must, name = text + "\n[zz_section]\nx = 1\n", True, "toml_unknown_section"
            elif kind < 0.7:
                new, must, name = text.replace("=", "==", 1), True, "toml_syntax"
            else:
                b, must, name = self.byte_mutation(text.encode())
                new = b.decode("latin-1")
            f = os.path.join(d, f"c{k}.toml")
            with open(f, "w", encoding="latin-1") as fh:
                fh.write(new)
            self.run("config file", name, must, ["config", "--config", f], keep=[f])

    def set_texts(self, count):
        keys = ["wire.radius", "wire.length", "task.episode_steps", "task.threshold", "sim.dt", "material.yield_stress",
                "scene.pins", "task.action", "goals.amplitude", "task.tracker_noise", "gripper.max_speed"]
        for _ in range(count):
            key = self.rng.choice(keys)
            kind = self.rng.random()
            if kind < 0.3:
                v = self.rng.choice(["nan", "inf", "-inf", "1e309"])
                text, must, name = f"{key}={v}", True, "set_nonfinite"
            elif kind < 0.45:
                text, must, name = f"{key}=5e-4 junk", True, "set_trailing"
            elif kind < 0.55:
                text, must, name = f"{key}=1\n[sim]\ndt=1", True, "set_trailing_toml"
            elif kind < 0.65:
                text, must, name = f"zz.{key}=1", True, "set_unknown_key"
            elif kind < 0.75:
                text, must, name = key, True, "set_no_value"
            else:
                v = "".join(self.rng.choice("0123456789.eE+-[],\"' abcnx\\\t") for _ in range(self.rng.randint(0, 12)))
                text, must, name = f"{key}={v}", False, "set_random"
            self.run("--set", name, must, ["config", "--set", text])

    def csvs(self, count):
        d = self.scratch("csv")
        for k in range(count):
            points = self.rng.random() < 0.5
            if points:
                rows = [f"{0.01 * i!r},{0.001 * (i % 3)!r}" for i in range(8)]
                text = "x,y\n" + "\n".join(rows) + "\n"
            else:
                text = "\n".join(f"{self.rng.uniform(-1, 1):.6f}" for _ in range(6)) + "\n"
            kind = self.rng.random()
            if kind < 0.35:
                new, must, name = self.text_number(text, must=True)
                if name in ("number_1e300", "number_-1") and not points:
                    must = name == "number_1e300"  # an action outside [-1, 1]
            elif kind < 0.5:
                lines = text.split("\n")
                i = self.rng.randrange(1, len(lines) - 1)
                lines[i] = lines[i] + "x"
                new, must, name = "\n".join(lines), True, "csv_suffix"
            elif kind < 0.6:
                new, must, name = "\ufeff" + text, False, "csv_bom"
            else:
                b, must, name = self.byte_mutation(text.encode())
                new = b.decode("latin-1")
            f = os.path.join(d, f"c{k}.csv")
            with open(f, "w", encoding="latin-1" if name != "csv_bom" else "utf-8") as fh:
                fh.write(new)
            if points:
                self.run("points CSV", name, must, ["curvature", f])
            else:
                self.run("actions CSV", name, must, ["rollout", "--actions", f, "--out", os.path.join(d, f"r{k}")])

    def checkpoint_template(self):
        d = os.path.join(self.tmp, "ckrun")
        if not os.path.exists(os.path.join(d, "final.safetensors")):
            subprocess.run([self.exe, "train", "--algo", "td3", "--env", "pendulum", "--steps", "400", "--set",
                            "td3.min_steps_learn=200", "--set", "td3.hidden1=16", "--set", "td3.hidden2=16", "--set",
                            "train.eval_interval=200", "--set", "train.eval_episodes=1", "--set",
                            "train.checkpoint_interval=200", "--out", d], check=True, capture_output=True)
        return d

    def checkpoints(self, count):
        run = self.checkpoint_template()
        d = self.scratch("checkpoint")
        final = open(os.path.join(run, "final.safetensors"), "rb").read()
        latest = open(os.path.join(run, "latest.safetensors"), "rb").read()
        for k in range(count):
            resume = self.rng.random() < 0.3
            data = latest if resume else final
            if self.rng.random() < 0.25:
                # the JSON header, edited in place (same length): a value changed
                n = int.from_bytes(data[:8], "little")
                header = data[8:8 + n].decode()
                spans = self.number_positions(header)
                a, b = self.rng.choice(spans)
                digit = str((int(header[b - 1]) + 1) % 10) if header[b - 1].isdigit() else "0"
                new = data[:8] + (header[:b - 1] + digit + header[b:]).encode() + data[8 + n:]
                name, must = "header_edit", new != data
            else:
                new, must, name = self.byte_mutation(data, binary_checked=True)
            if resume:
                r = os.path.join(d, f"run{k}")
                shutil.copytree(run, r)
                os.remove(os.path.join(r, ".lock")) if os.path.exists(os.path.join(r, ".lock")) else None
                with open(os.path.join(r, "latest.safetensors"), "wb") as fh:
                    fh.write(new)
                # train.steps is already reached: resume reads latest, checks it and ends
                self.run("checkpoint (resume)", name, must, ["train", "--resume", r, "--steps", "400"])
            else:
                f = os.path.join(d, f"c{k}.safetensors")
                with open(f, "wb") as fh:
                    fh.write(new)
                self.run("checkpoint (eval)", name, must, ["eval", "--policy", f, "--episodes", "1", "--json"])

    def progress(self, count):
        template = os.path.join(self.root, "docs", "results", "pendulum")
        d = self.scratch("progress")
        for k in range(count):
            x = os.path.join(d, f"e{k}")
            shutil.copytree(template, x, ignore=shutil.ignore_patterns("summary.csv", "figure3.png"))
            algo = self.rng.choice(["ddpg", "td3", "sac"])
            seed = self.rng.choice(sorted(os.listdir(os.path.join(x, algo))))
            target = os.path.join(x, algo, seed, self.rng.choice(["progress.csv", "progress.csv", "config.toml"]))
            text = open(target, encoding="utf-8").read()
            kind = self.rng.random()
            if target.endswith(".toml"):
                if kind < 0.4:
                    new, must, name = self.text_number(text, must=True)
                else:
                    b, must, name = self.byte_mutation(text.encode())
                    new = b.decode("latin-1")
                name = "config_" + name
            elif kind < 0.2:
                lines = text.split("\n")
                cols = lines[0].split(",")
                self.rng.shuffle(cols)
                lines[0] = ",".join(cols)
                # columns are read by name: a reordered header is a valid file whose rows no longer
                # match it; refused when env_steps stops counting up, else misread (not a must)
                new, must, name = "\n".join(lines), False, "progress_header_shuffle"
            elif kind < 0.3:
                lines = text.split("\n")
                lines[0] += ",extra"
                new, must, name = "\n".join(lines), True, "progress_header_extra"
            elif kind < 0.55:
                new, must, name = self.text_number(text, must=True)
                name = "progress_" + name
            else:
                b, must, name = self.byte_mutation(text.encode())
                new, name = b.decode("latin-1"), "progress_" + name
            with open(target, "w", encoding="latin-1") as fh:
                fh.write(new)
            self.run("run directory (aggregate)", name, must, ["experiment", "--aggregate", x])
            shutil.rmtree(x, ignore_errors=True)

    def gui_scripts(self, count):
        corpus = os.path.join(self.root, "tests", "fuzz", "corpus", "gui_script")
        seeds = [os.path.join(corpus, f) for f in sorted(os.listdir(corpus))]
        d = self.scratch("gui")
        for k in range(count):
            text = open(self.rng.choice(seeds), encoding="utf-8", errors="replace").read()
            text = text.replace("/tmp/", d + "/")
            kind = self.rng.random()
            if kind < 0.3:
                new, must, name = text + "\n5 zz_no_such_event\n", True, "gui_unknown_event"
            elif kind < 0.45:
                new, must, name = text + "\n-3 key_down left\n", True, "gui_negative_frame"
            elif kind < 0.6:
                new, must, name = self.text_number(text)
            else:
                b, must, name = self.byte_mutation(text.encode())
                new = b.decode("latin-1")
            f = os.path.join(d, f"s{k}.script")
            with open(f, "w", encoding="latin-1") as fh:
                fh.write(new)
            self.run("GUI script", name, must, ["gui", "--headless-frames", "4", "--size", "320x200", "--script", f,
                                               "--out", os.path.join(d, f"o{k}")], timeout=60)

    # -- the Python API ----------------------------------------------------------------------
    PY_CASES = [
        # (name, must raise, code): one per interpreter
        ("make_bad_value", True, "ductile.make('WireShapeGoal-v0', config={'wire.radius': %s})"),
        ("make_bad_key", True, "ductile.make('WireShapeGoal-v0', config={'zz.' + str(%s): 1})"),
        ("step_bad_action", True, "e = ductile.make('WireShape-v0'); e.reset(seed=0); e.step(np.array([%s]))"),
        ("reset_bad_seed", True, "ductile.make('WireShape-v0').reset(seed=%s)"),
        ("vector_bad_num", True, "ductile.make_vec('WireShapeGoal-v0', num_envs=%s)"),
        ("goal_option", True, "e = ductile.make('WireShapeGoal-v0'); e.reset(seed=0, options={'goal': np.full(9, %s)})"),
        ("compute_reward_bad", True, "e = ductile.make('WireShapeGoalDict-v0'); o,_ = e.reset(seed=0); "
                                     "e.compute_reward(o['achieved_goal'][:%s], o['desired_goal'], {'motion': 0.1, 'blowup': False})"),
        ("nul_path", True, "ductile.load_goal('assets/goals/default.json\\x00' + str(%s))"),
        ("unpickle_tampered", True, "import pickle; e = ductile.make('WireShape-v0'); e.reset(seed=0); "
                                    "s = e.__getstate__(); c = list(s['core']); c[0] = list(c[0])[:%s]; s['core'] = tuple(c); "
                                    "x = ductile.WireShapeEnv.__new__(ductile.WireShapeEnv); x.__setstate__(s)"),
    ]
    PY_VALUES = ["float('nan')", "float('inf')", "-1", "0", "'x'", "None", "2**70", "1e300", "[]", "3"]

    def python_api(self, count):
        d = self.scratch("python")
        env = dict(os.environ, PYTHONPATH=os.path.abspath(self.args.python_path))
        checkpoint = os.path.join(self.checkpoint_template(), "final.safetensors")
        data = open(checkpoint, "rb").read()
        for k in range(count):
            if self.rng.random() < 0.35:
                new, must, name = self.byte_mutation(data, binary_checked=True)
                f = os.path.join(d, f"c{k}.safetensors")
                open(f, "wb").write(new)
                code, name = f"ductile.load_checkpoint({f!r}).policy", "load_checkpoint_" + name
            elif self.rng.random() < 0.3:
                idx = json.load(open(os.path.join(self.root, "assets", "goals", "test", "index.json")))
                g = self.rng.randrange(len(idx["goals"]))
                field = self.rng.choice(["file", "seed", "count"])
                value = self.rng.choice([-1, "../x.json", None, 2**64, "g.txt", 1.5])
                if field == "count":
                    idx["count"] = value
                else:
                    idx["goals"][g][field] = value
                os.makedirs(os.path.join(d, f"set{k}"))
                json.dump(idx, open(os.path.join(d, f"set{k}", "index.json"), "w"))
                must = not (field == "count" and value == len(idx["goals"]))
                code, name = f"ductile.GoalSet({os.path.join(d, f'set{k}')!r})", f"goal_set_{field}"
            else:
                name, must, template = self.rng.choice(self.PY_CASES)
                v = self.rng.choice(self.PY_VALUES)
                if name in ("vector_bad_num",) and v == "3":
                    must = False
                if name == "compute_reward_bad" and v in ("None", "2**70"):
                    must = False  # [:None] and [:2**70] are the whole goal
                if name == "unpickle_tampered" and v in ("None", "2**70", "1e300", "'x'", "[]"):
                    v = "5"
                if name == "step_bad_action" and v in ("0", "-1"):
                    must = False
                if name in ("reset_bad_seed",) and v in ("0", "3", "None"):
                    must = False
                if name == "make_bad_value" and v in ("3",):
                    v = "-1"
                if name == "goal_option" and v in ("-1", "0", "2**70", "1e300", "3"):
                    must = False  # a finite goal curvature is a goal
                code = template % v
            prog = ("import numpy as np, ductile\n"
                    f"try:\n    {code}\n    print('ACCEPTED')\n"
                    "except (ValueError, TypeError, RuntimeError, OSError, KeyError, IndexError) as e:\n"
                    "    print('REFUSED', type(e).__name__, str(e).splitlines()[0] if str(e) else '')\n"
                    "except BaseException as e:\n    print('UNEXPECTED', type(e).__name__, e)\n")
            try:
                p = subprocess.run([self.args.python, "-c", prog], capture_output=True, text=True, env=env,
                                   timeout=self.args.timeout * 3, cwd=self.root)
                out = p.stdout.strip().splitlines()[-1] if p.stdout.strip() else ""
                if p.returncode < 0 or not out:
                    outcome = "crash"
                elif out.startswith("ACCEPTED"):
                    outcome = "wrong_accept" if must else "accepted"
                elif out.startswith("REFUSED"):
                    outcome = "refused"
                else:
                    outcome = "unexpected"
                rc = p.returncode
            except subprocess.TimeoutExpired:
                outcome, rc, out = "hang", -999, ""
            self.rows.append(("Python API", name, outcome, rc, out[:160]))

    # -- process faults ----------------------------------------------------------------------
    def train_args(self, out, steps=3000):
        return ["train", "--algo", "sac", "--env", "pendulum", "--steps", str(steps), "--seed", "3", "--set",
                "sac.min_steps_learn=300", "--set", "sac.hidden1=16", "--set", "sac.hidden2=16", "--set",
                "train.eval_interval=500", "--set", "train.eval_episodes=1", "--set",
                "train.checkpoint_interval=500", "--out", out]

    @staticmethod
    def run_file(run, name):
        """A run's file as compared across interruptions: progress.csv without its two timing
        columns (wall_time_s, updates_per_s), the checkpoints byte for byte."""
        data = open(os.path.join(run, name), "rb").read()
        if name != "progress.csv":
            return data
        rows = [r.split(",") for r in data.decode().strip().split("\n")]
        drop = {rows[0].index("wall_time_s"), rows[0].index("updates_per_s")}
        return [[v for i, v in enumerate(r) if i not in drop] for r in rows]

    def faults(self, count):
        d = self.scratch("faults")
        ref = os.path.join(d, "reference")
        subprocess.run([self.exe, *self.train_args(ref)], check=True, capture_output=True)
        t0 = time.time()
        subprocess.run([self.exe, *self.train_args(os.path.join(d, "timing"))], check=True, capture_output=True)
        duration = time.time() - t0
        expected = {f: self.run_file(ref, f) for f in ("final.safetensors", "progress.csv", "best.safetensors")}
        for k in range(count):
            sig = self.rng.choice([signal.SIGKILL, signal.SIGINT, signal.SIGTERM])
            out = os.path.join(d, f"run{k}")
            p = subprocess.Popen([self.exe, *self.train_args(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            time.sleep(self.rng.uniform(0.05, 0.9) * duration)
            p.send_signal(sig)
            try:
                _, err = p.communicate(timeout=60)
                rc = p.returncode
            except subprocess.TimeoutExpired:
                p.kill()
                self.rows.append(("process faults", f"train_{sig.name}", "hang", -999, ""))
                continue
            name = f"train_{sig.name}_resume"
            if rc == 0:  # finished before the signal came
                outcome = "accepted"
            elif sig != signal.SIGKILL and rc != 75:
                outcome = "crash"
            else:
                outcome = "failed" if sig == signal.SIGKILL else "refused"  # stopped as asked
                if os.path.exists(os.path.join(out, "latest.safetensors")):
                    r = subprocess.run([self.exe, "train", "--resume", out], capture_output=True, text=True, timeout=120)
                else:
                    r = subprocess.run([self.exe, *self.train_args(out), "--force"], capture_output=True, text=True, timeout=120)
                if r.returncode != 0:
                    outcome = classify(r.returncode, r.stderr, False, False)
                    err = r.stderr
            got_all = all(os.path.exists(os.path.join(out, f)) for f in expected)
            same = got_all and all(self.run_file(out, f) == v for f, v in expected.items())
            if outcome in ("accepted", "failed", "refused") and not same:
                outcome = "wrong_accept"  # a run that ends differently from the uninterrupted one
            self.rows.append(("process faults", name, outcome, rc, (err or "").strip().splitlines()[-1][:160] if err and err.strip() else ""))
        if os.geteuid() == 0:
            self.filesystems(d)

    def filesystems(self, d):
        """Writes to a full tmpfs and to a read-only one: one line naming the path, no temporaries."""
        full, ro = os.path.join(d, "full"), os.path.join(d, "ro")
        os.makedirs(full)
        os.makedirs(ro)
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", full]).returncode != 0:
            return
        try:
            subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=16k", "tmpfs", ro], check=True)
            cases = [("full disk", "goal", ["goal", "--sine", "0.02,8,1", "--out", os.path.join(full, "g.json")]),
                     ("full disk", "goals", ["goals", "--count", "3", "--seed", "5", "--out", os.path.join(full, "set")]),
                     ("full disk", "rollout", ["rollout", "--sine", "0.02,8,1", "--out", os.path.join(full, "r")]),
                     ("read-only", "goal", ["goal", "--sine", "0.02,8,1", "--out", os.path.join(ro, "g.json")]),
                     ("read-only", "rollout", ["rollout", "--sine", "0.02,8,1", "--out", os.path.join(ro, "r")]),
                     ("read-only", "train", self.train_args(os.path.join(ro, "t"), steps=400))]
            for what, name, argv in cases:
                for rep in range(5):
                    if what == "full disk":  # fill it up to a little room
                        for f in os.listdir(full):
                            shutil.rmtree(os.path.join(full, f), ignore_errors=True) if os.path.isdir(os.path.join(full, f)) else os.remove(os.path.join(full, f))
                        with open(os.path.join(full, "filler"), "wb") as fh:
                            try:
                                fh.write(b"x" * (16384 - 4096 * (rep % 3)))
                            except OSError:
                                pass
                    outcome = self.run("filesystem faults", f"{what} {name}", False, argv)
                    left = [f for f in os.listdir(full) + os.listdir(ro) if ".tmp." in f]
                    if outcome in ("failed", "refused") and left:
                        self.rows[-1] = (*self.rows[-1][:2], "wrong_accept", self.rows[-1][3], "temporaries left: " + " ".join(left))
                    if outcome == "accepted" and what == "read-only":
                        self.rows[-1] = (*self.rows[-1][:2], "wrong_accept", *self.rows[-1][3:])
        finally:
            subprocess.run(["umount", full])
            subprocess.run(["umount", ro])

    # -- report ------------------------------------------------------------------------------
    def report(self, seconds):
        out = self.args.out
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "cases.csv"), "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["reader", "mutator", "outcome", "exit_code", "message"])
            w.writerows(self.rows)
        readers = []
        for r in self.rows:
            if r[0] not in readers:
                readers.append(r[0])
        lines = [f"# Mutation campaign, seed {self.args.seed}",
                 "",
                 f"`/usr/bin/python3 tests/reliability/campaign.py --seed {self.args.seed} --cases {self.args.cases}` "
                 f"on {time.strftime('%Y-%m-%d', time.gmtime())}, release build (`{os.path.relpath(self.exe, self.root)}`), "
                 f"{len(self.rows)} cases in {seconds:.0f} s; every case in cases.csv.",
                 "",
                 "| reader | cases | " + " | ".join(OUTCOMES) + " |",
                 "|---" * (len(OUTCOMES) + 2) + "|"]
        total = {o: 0 for o in OUTCOMES}
        for reader in readers:
            rows = [r for r in self.rows if r[0] == reader]
            counts = {o: sum(1 for r in rows if r[2] == o) for o in OUTCOMES}
            for o in OUTCOMES:
                total[o] += counts[o]
            lines.append(f"| {reader} | {len(rows)} | " + " | ".join(str(counts[o]) for o in OUTCOMES) + " |")
        lines.append(f"| **all** | {len(self.rows)} | " + " | ".join(str(total[o]) for o in OUTCOMES) + " |")
        bad = sum(total[o] for o in BAD)
        lines += ["", f"Defects (crash, hang, wrong_accept, multi_line, unexpected): {bad}."]
        text = "\n".join(lines) + "\n"
        with open(os.path.join(out, "summary.md"), "w") as fh:
            fh.write(text)
        print(text)
        for r in self.rows:
            if r[2] in BAD:
                print("DEFECT:", *r, file=sys.stderr)
        return bad


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--exe", default="build/ductile")
    p.add_argument("--python-path", default="build/python", help="PYTHONPATH of the package under test")
    p.add_argument("--python", default="/usr/bin/python3")
    p.add_argument("--source", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--cases", type=int, default=1800, help="cases over the readers and the Python API (faults besides)")
    p.add_argument("--faults", type=int, default=30, help="train runs interrupted and resumed")
    p.add_argument("--timeout", type=float, default=20.0, help="s per case")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    c = Campaign(args)
    start = time.time()
    n = args.cases
    share = {"goal_files": 0.15, "configs": 0.15, "set_texts": 0.1, "csvs": 0.12, "checkpoints": 0.15,
             "progress": 0.1, "gui_scripts": 0.06, "python_api": 0.17}
    for method, part in share.items():
        getattr(c, method)(max(1, round(n * part)))
        print(f"{method}: {len(c.rows)} cases so far, {time.time() - start:.0f} s", file=sys.stderr, flush=True)
    c.faults(args.faults)
    bad = c.report(time.time() - start)
    shutil.rmtree(c.tmp, ignore_errors=True)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
