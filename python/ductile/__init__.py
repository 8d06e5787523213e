"""ductile: shape control of elastoplastic wires, as Gymnasium-style environments.

    import ductile
    env = ductile.make("WireShape-v0")                      # the paper's task
    env = ductile.make("WireShapeGoal-v0", action="linear_angular", config={"wire.radius": 4e-4})
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    envs = ductile.make_vec("WireShapeGoal-v0", num_envs=2)  # stepped in C++ on two threads
    env = ductile.make("WireShapeGoalDict-v0")             # Dict observation, compute_reward (HER)
    goals = ductile.goal_set("test")                        # the held-out goals: reset(seed=goal.seed)

With Gymnasium installed, the environments are registered as "ductile/WireShape-v0",
"ductile/WireShapeGoal-v0", ... for ``gymnasium.make``; with stable-baselines3 installed,
``ductile.sb3.VecEnv(ductile.make_vec(...))`` is an SB3 VecEnv over the C++ vector.
"""

from __future__ import annotations

from ._ductile import ConfigError, InputError
from .envs import ACTION_MODES, TASK_STEPS, TASKS, WireShapeEnv
from .goal_env import DICT_TASKS, WireShapeGoalDictEnv
from .goal_sets import GoalSet, goal_set, goal_sets
from .readers import Checkpoint, load_checkpoint, load_goal, sine_goal
from .spaces import HAVE_GYMNASIUM
from .vector import VectorWireEnv

__version__ = "0.1.0"


def _name(env_id):
    return env_id.split("/", 1)[1] if env_id.startswith("ductile/") else env_id


def make(env_id="WireShape-v0", **kwargs):
    """A ``WireShapeEnv`` of the task ``env_id`` (a ``WireShapeGoalDictEnv`` for the Dict ids of
    ``DICT_TASKS``); keyword arguments as ``WireShapeEnv``'s. With Gymnasium installed it carries
    the registered spec (``env.spec.max_episode_steps``)."""
    if _name(env_id) in DICT_TASKS:
        env = WireShapeGoalDictEnv(task=env_id, **kwargs)
    else:
        env = WireShapeEnv(task=env_id, **kwargs)
    if HAVE_GYMNASIUM:  # pragma: no cover - depends on the machine
        import copy

        import gymnasium

        spec = copy.deepcopy(gymnasium.spec(env_id if env_id.startswith("ductile/") else "ductile/" + env_id))
        spec.kwargs = dict(spec.kwargs, **kwargs)
        if kwargs.get("max_episode_steps") is not None:
            spec.max_episode_steps = int(kwargs["max_episode_steps"])
        env.spec = spec
    return env


def make_vec(env_id="WireShape-v0", num_envs=1, **kwargs):
    """A ``VectorWireEnv`` of ``num_envs`` environments of ``env_id`` (``num_threads=0``: one per
    core, at most one per environment; ``copy=False``: two reused observation buffers)."""
    if _name(env_id) in DICT_TASKS:
        raise ValueError(
            f"make_vec: {env_id} has a Dict observation, which the C++ vector does not make; use "
            "gymnasium.vector.SyncVectorEnv or SB3's DummyVecEnv over ductile.make (or the flat "
            f"{DICT_TASKS[_name(env_id)]} with make_vec)"
        )
    return VectorWireEnv(task=env_id, num_envs=num_envs, **kwargs)


def register_envs():
    """Registers the task ids with Gymnasium (done on import when Gymnasium is installed)."""
    import gymnasium

    # the flat ids step in C++ as a vector too; the Dict ids have no vector entry point, so
    # gymnasium.make_vec steps them in a SyncVectorEnv
    ids = [(name, "ductile.envs:WireShapeEnv", TASK_STEPS[name], "ductile.vector:VectorWireEnv") for name in TASKS]
    ids += [(name, "ductile.goal_env:WireShapeGoalDictEnv", TASK_STEPS[flat], None) for name, flat in DICT_TASKS.items()]
    for name, entry_point, steps, vector_entry_point in ids:
        if "ductile/" + name not in gymnasium.registry:
            gymnasium.register(id="ductile/" + name, entry_point=entry_point, kwargs={"task": name},
                               max_episode_steps=steps, vector_entry_point=vector_entry_point)

if HAVE_GYMNASIUM:  # pragma: no cover - depends on the machine
    register_envs()

__all__ = [
    "ACTION_MODES",
    "DICT_TASKS",
    "GoalSet",
    "TASKS",
    "TASK_STEPS",
    "Checkpoint",
    "ConfigError",
    "InputError",
    "VectorWireEnv",
    "WireShapeEnv",
    "WireShapeGoalDictEnv",
    "goal_set",
    "goal_sets",
    "load_checkpoint",
    "load_goal",
    "make",
    "make_vec",
    "register_envs",
    "sine_goal",
]
