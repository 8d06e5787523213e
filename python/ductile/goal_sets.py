"""Goal sets (folders that ``ductile goals`` writes: goal files and their ``index.json``), and the
held-out sets the package carries.

    goals = ductile.goal_set("test")           # the 50 held-out goals of the training family
    env = goals.make_env()                     # the task they were drawn for
    for i, goal in enumerate(goals):           # as `ductile eval --goals` plays them
        obs, info = env.reset(seed=goals.eval_seed(i), options={"goal": goal["curvature"]})

(for goals made on the straight wire, as the packaged ones are; the instances of a version-3 set
are replayed only by `ductile eval` and `ductile baseline`).
"""

from __future__ import annotations

import json
import os

import numpy as np

from .envs import DATA
from .readers import load_goal

#: The sets in the package (``data/goals/``, copies of the repository's ``assets/goals/``): the
#: task each was drawn for, and the preset over it.
PACKAGED = {
    "test": ("WireShapeGoal-v0", None, "50 held-out goals of the training family (ductile goals --seed 1)"),
    "pins": ("WireShapeGoal-v0", "goal_conditioned_pins.toml", "20 held-out goals among three pins (--seed 1)"),
}
#: `ductile eval`'s episode seeds: episode i starts from seed EVAL_SEED_BASE + i (agents/trainer.hpp).
EVAL_SEED_BASE = 1_000_000_000


def goal_sets():
    """The names of the packaged sets, with what each holds."""
    return {name: text for name, (_, _, text) in PACKAGED.items()}


class GoalSet:
    """A goal set: ``len(goals)``, ``goals[i]`` (``load_goal``'s dict of goal i, with ``seed``, the
    seed it was drawn with, and ``file``), iteration in the index's order."""

    def __init__(self, path, task="WireShapeGoal-v0", config_file=None, config=None):
        self.path = os.fspath(path)
        self.task, self.config_file, self.config = task, config_file, config
        index = os.path.join(self.path, "index.json")
        try:
            with open(index, encoding="utf-8") as f:
                data = json.load(f)
        except OSError as e:
            raise ValueError(f"{index}: cannot read the goal set's index ({e.strerror})") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise ValueError(f"{index}: not JSON ({e})") from None
        if not isinstance(data, dict) or data.get("format") != "ductile-goal-set":
            raise ValueError(f'{index}: not a goal set\'s index (format "ductile-goal-set" expected)')
        goals = data.get("goals")
        if not isinstance(goals, list) or data.get("count") != len(goals) or not goals:
            raise ValueError(f"{index}: 'count' does not match the list of 'goals'")
        self.family = data.get("family", {})
        self.seed = data.get("seed")
        self.files, self.seeds = [], []
        for i, g in enumerate(goals):
            name, seed = (g.get("file"), g.get("seed")) if isinstance(g, dict) else (None, None)
            if not isinstance(name, str) or os.path.basename(name) != name or not name.endswith(".json"):
                raise ValueError(f"{index}: goals[{i}].file is not a goal file's name in the folder")
            if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
                raise ValueError(f"{index}: goals[{i}].seed is not a seed in [0, 2^64)")
            self.files.append(os.path.join(self.path, name))
            self.seeds.append(seed)
        self.seeds = np.array(self.seeds, dtype=np.uint64)
        self._cache = {}

    def __len__(self):
        return len(self.files)

    def __getitem__(self, i):
        if not -len(self) <= i < len(self):
            raise IndexError(f"goal {i} of a set of {len(self)}")
        i %= len(self)
        if i not in self._cache:
            g = load_goal(self.files[i], task=self.task, config=self.config, config_file=self.config_file)
            g["seed"], g["file"] = int(self.seeds[i]), self.files[i]
            self._cache[i] = g
        return self._cache[i]

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def curvatures(self):
        """Every goal's curvature, one row per goal."""
        return np.stack([g["curvature"] for g in self])

    @staticmethod
    def eval_seed(i):
        """The seed of episode i of ``ductile eval --goals`` (its goal: goal i of the set)."""
        return EVAL_SEED_BASE + int(i)

    def make_env(self, **kwargs):
        """An environment of the task the set was drawn for (keyword arguments as ``ductile.make``'s)."""
        from . import make

        kwargs.setdefault("config_file", self.config_file)
        if self.config:
            kwargs.setdefault("config", self.config)
        return make(self.task, **kwargs)

    def __repr__(self):
        return f"<GoalSet {self.path}: {len(self)} goals>"


def goal_set(name, task=None, config_file=None, config=None):
    """A packaged set by name (``goal_sets()``: "test", "pins"), or a goal set's folder. ``task``,
    ``config_file`` and ``config``: the task its goals are checked against (``load_goal``)."""
    name = os.fspath(name)
    if name in PACKAGED:
        t, preset, _ = PACKAGED[name]
        path = os.path.join(DATA, "goals", name)
        if preset is not None and config_file is None:
            config_file = os.path.join(DATA, "tasks", preset)
        return GoalSet(path, task or t, config_file, config)
    if not os.path.isdir(name):
        raise ValueError(f"goal_set: '{name}' is neither a packaged set ({', '.join(PACKAGED)}) nor a folder")
    return GoalSet(name, task or "WireShapeGoal-v0", config_file, config)


__all__ = ["EVAL_SEED_BASE", "GoalSet", "PACKAGED", "goal_set", "goal_sets"]
