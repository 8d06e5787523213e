"""NumPy readers of ductile's files, with the executable's validation and messages.

``load_checkpoint(path)`` reads a ``.safetensors`` checkpoint written by ``ductile train``: its
tensors as arrays, its metadata, and (for policy checkpoints) the policy as a callable on NumPy
observations. ``load_goal(path)`` reads a goal file, checked against the configuration given (the
defaults, or a task's) as ``--goal`` is.
"""

from __future__ import annotations

import os


from . import _ductile
from ._ductile import InputError
from .envs import WireShapeEnv, config_files, overrides


class Checkpoint:
    """A checkpoint: ``tensors`` (name -> ndarray, stored dtype and shape), ``metadata``
    (name -> str), ``algo``, ``config`` (the run's TOML) and ``policy``."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self.metadata, self.tensors = _ductile.load_checkpoint(self.path)
        self._policy = None
        self._config = None

    @property
    def algo(self):
        return self.metadata.get("algo")

    @property
    def policy(self):
        """The deterministic policy (the C++ network): ``policy(obs)`` for one observation or a
        batch (float32 in [-1, 1]). Loaded on first use; raises InputError for a checkpoint that
        holds no policy."""
        self._run()
        return self._policy

    @property
    def config(self):
        """The run's configuration (TOML text, as ``RUN_DIR/config.toml``)."""
        return self._run()["toml"]

    @property
    def env_config(self):
        """The wire's configuration of the run (TOML text), for ``load_goal(config_text=...)``."""
        return self._run()["wire"]

    def make_env(self, **kwargs):
        """The wire environment the policy was trained on: the run's configuration, and for the
        paper task its goal (keyword arguments as ``WireShapeEnv``'s, applied on top)."""
        run = self._run()
        if run["env"] != "wire":
            raise InputError(f"{self.path}: the policy was trained on {run['env']}, not the wire")
        if run["mode"] == "paper" and len(run["goal"]):
            kwargs.setdefault("goal", run["goal"])
        return WireShapeEnv(task="WireShape-v0", config_text=run["wire"], **kwargs)

    def _run(self):
        if self._config is None:
            self._policy, self._config = _ductile.load_policy(self.path)
        return self._config

    def __repr__(self):
        return f"<Checkpoint {self.path}: {self.algo}, {len(self.tensors)} tensors>"


def load_checkpoint(path):
    """Reads and validates a checkpoint (header, sizes, offsets, checksum); ``InputError`` (a
    ValueError) names what is wrong."""
    return Checkpoint(path)


def load_goal(path, task="WireShape-v0", config=None, config_file=None, config_text=None):
    """Reads a goal file: ``curvature``, ``tracked_points``, ``wire``, ``sine``, ``actions`` (as
    arrays) and ``config`` (TOML). Refused (``InputError``) when the goal was made with a
    configuration that changes the shape differently from the task's (configured as
    ``WireShapeEnv`` is; ``config_text=checkpoint.env_config`` checks it against a run's)."""
    return _ductile.load_goal(os.fspath(path), config_files(task, config_file), config_text or "", overrides(config))


def sine_goal(sine="0.03,8,3.5", task="WireShape-v0", config=None, config_file=None):
    """The goal a sine trajectory "A,P,D" (m, s, s) makes, as ``ductile goal --sine`` does."""
    return _ductile.sine_goal(sine, config_files(task, config_file), overrides(config))
