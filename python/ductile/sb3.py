"""stable-baselines3's VecEnv over the C++ vector (import only where stable-baselines3 is installed).

    from stable_baselines3 import SAC
    import ductile, ductile.sb3
    venv = ductile.sb3.VecEnv(ductile.make_vec("WireShapeGoal-v0", num_envs=2))
    SAC("MlpPolicy", venv).learn(10_000)

It steps the environments as SB3's ``DummyVecEnv([lambda: ductile.make(ID)] * N)`` does, step for
step (tests/python/test_sb3.py): SB3's same-step autoreset (an ending step returns the next
episode's first observation, with the last one in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]``), ``seed(s)`` giving environment i the seed s + i at the next
``reset()``, float32 rewards. The C++ vector's next-step autoreset is turned into that by a
partial reset (``reset_mask``) of the environments whose episode ended.

What differs from DummyVecEnv: ``infos[i]`` holds the vector's info keys (``distance``,
``is_success``, ``gripper_position``, ``max_plastic_rotation``, ``motor_force``, ``blowup``,
``solver_iterations``), not every key of the single environment's info; ``reset_infos[i]`` holds
``episode_seed``; ``env_method`` and ``set_attr`` are refused (the environments are C++ objects
that share one configuration); reset options must be the same for every environment.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv

from .vector import _STEP_KEYS, VectorWireEnv

#: attributes get_attr answers (the same for every environment of the vector)
_SHARED_ATTRS = ("render_mode", "spec", "metadata", "task", "observation_space", "action_space")


class VecEnv(_SB3VecEnv):
    """An SB3 VecEnv of a ``ductile.make_vec(...)`` (a ``VectorWireEnv``)."""

    def __init__(self, venv: VectorWireEnv):
        if not isinstance(venv, VectorWireEnv):
            raise TypeError(f"ductile.sb3.VecEnv takes a ductile.make_vec(...) vector, not {type(venv).__name__}")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions = None

    # -- SB3's VecEnv API ----------------------------------------------------------------------
    def reset(self):
        seeds = list(self._seeds) if any(s is not None for s in self._seeds) else None
        options = self._options[0] if self._options else {}
        if any(o != options for o in self._options):
            raise ValueError("ductile.sb3.VecEnv: reset options must be the same for every environment")
        obs, info = self.venv.reset(seed=seeds, options=dict(options) or None)
        self.reset_infos = [{"episode_seed": info["episode_seed"][i]} for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return np.array(obs, dtype=np.float64)

    def step_async(self, actions):
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions, self._actions = self._actions, None
        obs, rewards, terminated, truncated, info = self.venv.step(actions.reshape(self.venv.action_space.shape))
        obs = np.array(obs, dtype=np.float64)  # a copy: the vector reuses its buffers
        dones = terminated | truncated
        infos = []
        for i in range(self.num_envs):
            d = {key: info[key][i].item() for key in _STEP_KEYS}
            d["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if dones[i]:
                d["terminal_observation"] = obs[i].copy()
            infos.append(d)
        if dones.any():  # SB3's autoreset: the ended environments start their next episode now
            first, reset_info = self.venv.reset(options={"reset_mask": dones})
            obs[dones] = first[dones]
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = {"episode_seed": reset_info["episode_seed"][i]}
        return obs, rewards.astype(np.float32), dones, infos

    def close(self):
        self.venv.close()

    def get_images(self):
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    def get_attr(self, attr_name, indices=None):
        if attr_name not in _SHARED_ATTRS:
            raise AttributeError(f"ductile.sb3.VecEnv: get_attr answers only {', '.join(_SHARED_ATTRS)}, not '{attr_name}'")
        value = getattr(self.venv, "single_" + attr_name, None) if attr_name.endswith("_space") else None
        if value is None:
            value = getattr(self.venv, attr_name, None)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        raise NotImplementedError(f"ductile.sb3.VecEnv: set_attr('{attr_name}'): the C++ environments share one configuration")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise NotImplementedError(f"ductile.sb3.VecEnv: env_method('{method_name}'): the environments are C++ objects")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]


__all__ = ["VecEnv"]
