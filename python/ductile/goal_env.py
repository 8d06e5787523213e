"""The goal-conditioned tasks with a Dict observation, as hindsight experience replay expects
(stable-baselines3's ``HerReplayBuffer``, Gymnasium-Robotics' ``GoalEnv`` methods).

    env = ductile.make("WireShapeGoalDict-v0")
    obs, info = env.reset(seed=0)        # obs["observation"], obs["achieved_goal"], obs["desired_goal"]
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert reward == env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)

The keys:

- ``observation``: the flat task's observation without its goal part (the tracker's curvature,
  the grip load, ...; ``obs[:goal_offset]`` of the flat environment);
- ``achieved_goal``: the true curvature of the tracked points, the one the reward measures (no
  tracker noise: with ``task.tracker_noise`` it is information the tracker does not give, and a
  policy that reads every key, as SB3's ``MultiInputPolicy`` does, sees it);
- ``desired_goal``: the episode's goal curvature (task units, as in the flat observation).

The reward inside the threshold is ``reward_max - |a|``, which the goals alone do not give:
``info["motion"]`` carries that ``|a|`` (the largest speed command of the step, clipped to 1) and
``info["blowup"]`` the blow-up flag (reward ``-task.blowup_penalty``), so that
``compute_reward(achieved, desired, info)`` equals the step's reward for the step's own goal and is
the reward the environment would have given for any other goal of the family. SB3's
``HerReplayBuffer`` passes the stored infos only with ``copy_info_dict=True`` (its default passes
empty ones, which compute_reward refuses, naming the option).
"""

from __future__ import annotations

import numpy as np

from . import _ductile
from .envs import TASKS, WireShapeEnv
from .spaces import box, dict_space

#: The Dict tasks: each goal-conditioned task id with "Dict" before its version.
DICT_TASKS = {name.replace("-v0", "Dict-v0"): name for name in TASKS if name != "WireShape-v0"}


def flat_task(env_id: str) -> str:
    """The flat task id of a Dict task id (with or without the ``ductile/`` namespace)."""
    name = env_id.split("/", 1)[1] if env_id.startswith("ductile/") else env_id
    if name not in DICT_TASKS:
        raise ValueError(f"unknown Dict environment id '{env_id}' (one of {', '.join(sorted(DICT_TASKS))})")
    return DICT_TASKS[name]


class WireShapeGoalDictEnv(WireShapeEnv):
    """A goal-conditioned wire task with a Dict observation and a batched ``compute_reward``.
    Arguments as ``WireShapeEnv``'s; ``task`` is a Dict task id of ``DICT_TASKS``."""

    def __init__(self, task="WireShapeGoalDict-v0", **kwargs):
        super().__init__(task=flat_task(task), **kwargs)
        self._copy_kwargs["task"] = task
        self.task = task
        if not self._core.goal_conditioned:
            raise _ductile.ConfigError(f'{task}: task.mode = "goal_conditioned" is needed for a Dict observation')
        self._split = self._core.goal_offset
        n = len(self._core.goal)
        if self._split + n != self._core.observation_size:
            raise AssertionError("the goal is not the observation's last part")
        self.observation_space = dict_space(
            {
                "observation": box(-np.inf, np.inf, (self._split,), np.float64),
                "achieved_goal": box(-np.inf, np.inf, (n,), np.float64),
                "desired_goal": box(-np.inf, np.inf, (n,), np.float64),
            }
        )

    def _dict(self, flat):
        return {
            "observation": flat[: self._split].copy(),
            "achieved_goal": self._core.achieved,
            "desired_goal": flat[self._split :].copy(),
        }

    def reset(self, *, seed=None, options=None):
        flat, info = super().reset(seed=seed, options=options)
        return self._dict(flat), info

    def step(self, action):
        flat, reward, terminated, truncated, info = super().step(action)
        info["steps"] = self._core.steps
        return self._dict(flat), reward, terminated, truncated, info

    # -- Gymnasium-Robotics' GoalEnv methods, batched ----------------------------------------
    def compute_reward(self, achieved_goal, desired_goal, info):
        """The task's reward of transitions that achieved ``achieved_goal`` when the goal was
        ``desired_goal``: arrays of shape (n,) or (..., n); ``info`` a step's info dict, or one
        per transition (a list or object array of dicts, as SB3's HerReplayBuffer passes), or a
        dict of arrays (a vector environment's). Returns a float for one transition, else an
        array of the batch's shape. Raises ValueError for mismatched shapes or a missing key."""
        achieved = np.asarray(achieved_goal, dtype=np.float64)
        desired = np.asarray(desired_goal, dtype=np.float64)
        n = len(self._core.goal)
        if achieved.ndim == 0 or achieved.shape[-1] != n or desired.shape[-1:] != (n,):
            raise ValueError(f"compute_reward: goals of {n} values expected, got shapes {achieved.shape} and {desired.shape}")
        achieved, desired = np.broadcast_arrays(achieved, desired)
        batch = achieved.shape[:-1]
        size = int(np.prod(batch)) if batch else 1
        motion, blowup = (_info_values(info, key, batch, size) for key in ("motion", "blowup"))
        rewards = self._core.compute_reward(
            np.ascontiguousarray(achieved.reshape(size, n)),
            np.ascontiguousarray(desired.reshape(size, n)),
            motion.astype(np.float64),
            blowup.astype(bool),
        )
        return float(rewards[0]) if not batch else rewards.reshape(batch)

    def compute_terminated(self, achieved_goal, desired_goal, info):
        """True where the step blew up (the task's only termination; it does not depend on the goal)."""
        shape = np.asarray(achieved_goal).shape[:-1]
        flags = _info_values(info, "blowup", shape, int(np.prod(shape)) if shape else 1).astype(bool)
        return bool(flags[0]) if not shape else flags.reshape(shape)

    def compute_truncated(self, achieved_goal, desired_goal, info):
        """True where the step was the episode's last (``info["steps"]`` reached the horizon)."""
        shape = np.asarray(achieved_goal).shape[:-1]
        steps = _info_values(info, "steps", shape, int(np.prod(shape)) if shape else 1)
        flags = steps >= self.episode_steps
        return bool(flags[0]) if not shape else flags.reshape(shape)

    def __repr__(self):
        return f"<WireShapeGoalDictEnv {self.task}>"


def _info_values(info, key, batch, size):
    """``info[key]`` of every transition, flat (``size`` values)."""
    if isinstance(info, dict):
        if key not in info:
            raise ValueError(f"compute_reward: info has no '{key}' (give the step's info)")
        values = np.asarray(info[key])
    else:
        infos = np.asarray(info, dtype=object).reshape(-1)
        try:
            values = np.array([i[key] for i in infos])
        except (KeyError, TypeError):
            raise ValueError(
                f"compute_reward: an info without '{key}' (give the steps' infos; with SB3's HerReplayBuffer, "
                "replay_buffer_kwargs={'copy_info_dict': True})"
            ) from None
    if values.size == 1 and size != 1:
        values = np.full(size, values.reshape(-1)[0])
    if values.size != size:
        raise ValueError(f"compute_reward: {values.size} infos for a batch of shape {batch}")
    return values.reshape(size)


__all__ = ["DICT_TASKS", "WireShapeGoalDictEnv", "flat_task"]
