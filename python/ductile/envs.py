"""The wire shape-control task with Gymnasium's API.

``WireShapeEnv`` is a ``gymnasium.Env`` when Gymnasium is installed (a plain class with the same
methods otherwise). Its configuration is the executable's: a preset (the task id), then a
``config`` dict whose keys are ``--set``'s (``{"wire.radius": 4e-4}``); bad keys or values raise
``ductile.ConfigError`` (a ``ValueError``) naming the key.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from . import _ductile
from .spaces import HAVE_GYMNASIUM, box

if HAVE_GYMNASIUM:  # pragma: no cover - depends on the machine
    import gymnasium

    _EnvBase = gymnasium.Env
else:
    _EnvBase = object

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")

#: Task ids: the preset each loads (assets/tasks/ of the repository).
TASKS = {
    "WireShape-v0": "paper.toml",  # section III of the paper: one goal, [kappa, F, tau]
    "WireShapeGoal-v0": "goal_conditioned.toml",  # a goal per episode, appended to the observation
    # the benchmark's presets: every episode an instance, its goal made on it (docs/formats.md)
    "WireShapeRobust-v0": "robust.toml",  # bent start, uncertain wire and grip, noisy actuator and tracker
    "WireShapeBentStart-v0": "bent_start.toml",
    "WireShapeRandomized-v0": "randomized.toml",
    "WireShapeNoisy-v0": "noisy.toml",
    "WireShapePins-v0": "pins.toml",  # among three pins
}
ACTION_MODES = ("linear", "linear_angular", "linear_angular_compliance")
#: Control steps of an episode of each task (its preset's task.episode_steps), the horizon of
#: the registered specs (tests/python/test_gymnasium.py checks them against the presets).
TASK_STEPS = {name: (1000 if name == "WireShape-v0" else 250) for name in TASKS}


def task_file(env_id: str) -> str:
    """The preset file of a task id (with or without the ``ductile/`` namespace)."""
    name = env_id.split("/", 1)[1] if env_id.startswith("ductile/") else env_id
    if name not in TASKS:
        raise ValueError(f"unknown environment id '{env_id}' (one of {', '.join(sorted(TASKS))})")
    return os.path.join(DATA, "tasks", TASKS[name])


def toml_value(key: str, value) -> str:
    """A Python value as the TOML literal `--set key=value` takes."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_value(key, v) for v in value) + "]"
    raise _ductile.ConfigError(f"{key}: a {type(value).__name__} is not a configuration value")


def overrides(config=None, action=None, max_episode_steps=None) -> list:
    """`--set` assignments of a config dict (and the action mode keyword, and Gymnasium's
    ``max_episode_steps``, which sets task.episode_steps)."""
    out = []
    for key, value in (config or {}).items():
        if not isinstance(key, str):
            raise _ductile.ConfigError(f"{key!r}: configuration keys are strings like 'wire.radius'")
        out.append(f"{key}={toml_value(key, value)}")
    if action is not None:
        if action not in ACTION_MODES:
            raise _ductile.ConfigError(f"task.action: '{action}' is not one of {', '.join(ACTION_MODES)}")
        out.append(f'task.action="{action}"')
    if max_episode_steps is not None:
        if (
            isinstance(max_episode_steps, (bool, np.bool_))
            or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1
        ):
            raise _ductile.ConfigError(f"max_episode_steps: {max_episode_steps!r} is not a positive integer")
        out.append(f"task.episode_steps={int(max_episode_steps)}")
    return out


def font_file() -> str:
    return os.path.join(DATA, "DejaVuSans.ttf")


class Closable:
    """What the single and the vector environment share: refusing calls after close(), the
    context manager, and the options of reset()."""

    _closed = False
    _kind = "environment"

    def _check_open(self):
        if self._closed:
            raise RuntimeError(f"the {self._kind} is closed")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    @staticmethod
    def _goal_option(options):
        """The goal of reset(options={"goal": curvature}), or None."""
        goal = None
        for key, value in (options or {}).items():
            if key != "goal":
                raise ValueError(f"options: unknown key '{key}' (only 'goal')")
            goal = np.asarray(value, dtype=np.float64)
        return goal


class WireShapeEnv(Closable, _EnvBase):
    """Shape control of an elastoplastic wire (one simulated wire, two grips, one moving).

    Parameters
    ----------
    task: a task id of ``TASKS`` ("WireShape-v0": the paper's task; "WireShapeGoal-v0": a goal per
        episode in the observation).
    config: ``{"section.key": value}``, the wire keys of ``ductile config`` (not [run], [train] or the agents'), applied after the preset.
    config_file: a TOML file applied after the preset and before ``config``.
    goal: the paper task's goal file (default: the sine goal 0.03,8,3.5, as ``ductile train``).
    action: "linear", "linear_angular" or "linear_angular_compliance" (``task.action``).
    render_mode: None or "rgb_array" (``render()`` returns a height x width x 3 uint8 frame).
    config_text: a TOML document applied after ``config_file`` (``Checkpoint.make_env`` passes
        the run's configuration this way).
    goal: the paper task's goal: a goal file's path, or the curvature itself (an array).
    max_episode_steps: control steps of an episode (task.episode_steps; default: the preset's,
        ``TASK_STEPS``), Gymnasium's keyword.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}
    spec = None  # Gymnasium's EnvSpec: set by ductile.make and gymnasium.make

    def __init__(
        self,
        task="WireShape-v0",
        config=None,
        config_file=None,
        goal=None,
        action=None,
        render_mode=None,
        width=640,
        height=480,
        config_text=None,
        max_episode_steps=None,
    ):
        self.render_mode = render_mode
        self._core = _ductile.Env(
            *core_args(task, config, config_file, config_text, goal, action, render_mode, width, height, max_episode_steps)
        )
        # what a copy is made from (pickling): the resolved configuration stands for the preset's
        # file, config_file, config and action, so a copy does not read a file that may have changed
        self._copy_kwargs = dict(task=task, config_text=self._core.config_toml(), goal=goal, render_mode=render_mode,
                                 width=width, height=height)
        self.task = task
        n, d = self._core.observation_size, self._core.action_size
        self.observation_space = box(-np.inf, np.inf, (n,), np.float64)
        self.action_space = box(-1.0, 1.0, (d,), np.float32)
        self.metadata = dict(self.metadata, render_fps=1.0 / self._core.control_dt)
        self._np_random = None
        self._np_random_seed = None
        self._closed = False
        self.episode_seed = None

    # -- Gymnasium's API ---------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        """Starts an episode. ``seed`` (an int >= 0) starts the episode ``ductile eval`` and goal
        sets call by that seed, and the stream that later unseeded resets continue; the first
        reset without any seed draws one from the operating system. ``options`` may hold
        ``{"goal": array}`` (a goal curvature in place of the drawn or configured one)."""
        if seed is not None:
            seed = seed_value(seed)
            # what gymnasium.Env.reset(seed=...) sets: the generator and its seed
            self._np_random = np.random.default_rng(seed)
            self._np_random_seed = seed
        obs, self.episode_seed = self._core.reset(seed, self._goal_option(options))
        # a NumPy uint64 in info: seeds use all 64 bits, and Gymnasium's vector envs put info
        # values into arrays of their type (a Python int >= 2^63 overflows their int64)
        return obs, {"episode_seed": np.uint64(self.episode_seed), "goal": self._core.goal}

    def step(self, action):
        """One control step. ``action`` has the action space's shape, finite values in [-1, 1]
        (anything else raises ValueError; wrap in ``gymnasium.wrappers.ClipAction`` to clip)."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action: shape {a.shape} given, {self.action_space.shape} expected")
        return self._core.step(a)

    def render(self):
        if self.render_mode is None:
            return None
        return self._core.render()

    def close(self):
        """Frees the offscreen context (Gymnasium's meaning: the rendering resources). The
        environment stays usable: a later ``render()`` makes a new context, and ``step()`` and
        ``reset()`` go on (as stable-baselines3's ``check_env`` expects)."""
        self._core.close_renderer()
        self._closed = True

    # -- copies: pickle and copy.deepcopy continue the episode bit for bit ---------------------
    def __getstate__(self):
        return {
            "kwargs": self._copy_kwargs,
            "core": self._core.get_state(),
            "np_random": self._np_random,
            "np_random_seed": self._np_random_seed,
            "episode_seed": self.episode_seed,
            "spec": self.spec,
        }

    def __setstate__(self, state):
        type(self).__init__(self, **state["kwargs"])
        self._core.set_state(*state["core"])
        self._np_random = state["np_random"]
        self._np_random_seed = state["np_random_seed"]
        self.episode_seed = state["episode_seed"]
        if state["spec"] is not None:
            self.spec = state["spec"]

    @property
    def np_random(self):
        """A NumPy generator seeded by the last reset's seed (for code that expects one)."""
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    @np_random.setter
    def np_random(self, value):
        self._np_random = value

    @property
    def unwrapped(self):
        return self

    # -- the wire ----------------------------------------------------------------------------
    @property
    def goal(self):
        """The current goal curvature (task units)."""
        return self._core.goal

    @property
    def goal_offset(self):
        """Where the goal starts in the observation (-1 for the paper task)."""
        return self._core.goal_offset

    @property
    def threshold(self):
        return self._core.threshold

    @property
    def episode_steps(self):
        return self._core.episode_steps

    def config_toml(self):
        """The resolved configuration, as ``ductile config`` prints its wire sections."""
        return self._core.config_toml()

    def __repr__(self):
        return f"<WireShapeEnv {self.task}>"


def core_args(task, config, config_file, config_text, goal, action, render_mode, width, height, max_episode_steps=None):
    """The compiled environment's constructor arguments (shared by the single and vector envs)."""
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode: '{render_mode}' is not one of None, 'rgb_array'")
    goal_path, goal_curvature = "", []
    if isinstance(goal, (str, os.PathLike)):
        goal_path = os.fspath(goal)
    elif goal is not None:
        goal_curvature = np.asarray(goal, dtype=np.float64)
        if goal_curvature.ndim != 1 or goal_curvature.size == 0 or not np.all(np.isfinite(goal_curvature)):
            raise ValueError("goal: a goal file's path or a finite 1-D curvature array is expected")
        goal_curvature = goal_curvature.tolist()
    return (
        config_files(task, config_file),
        config_text or "",
        overrides(config, action, max_episode_steps),
        goal_path,
        goal_curvature,
        font_file() if render_mode == "rgb_array" else "",
        int(width),
        int(height),
    )


def config_files(task, config_file=None):
    """The files a task is configured from: its preset, then the user's file."""
    files = [task_file(task)]
    if config_file is not None:
        files.append(os.fspath(config_file))
    return files


def seed_value(seed):
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed: an int is expected, got {type(seed).__name__}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed: {seed} is not in [0, 2^64)")
    return int(seed)
