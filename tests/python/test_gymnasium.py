"""The Gymnasium branch of the package: with a stand-in `gymnasium` (Debian 12 does not package
the real one), importing ductile registers every id with entry points that build working
environments, and the spaces are Gymnasium's Box called with its documented signature."""

import os
import subprocess
import sys
import textwrap

FAKE = textwrap.dedent('''
    import numpy as np
    registry = {}
    def register(id, entry_point, kwargs=None, vector_entry_point=None, max_episode_steps=None, **extra):
        assert not extra, extra
        registry[id] = dict(entry_point=entry_point, kwargs=kwargs, vector_entry_point=vector_entry_point,
                            max_episode_steps=max_episode_steps)
    def spec(id):
        class Spec:
            pass
        s = Spec()
        s.kwargs, s.max_episode_steps = dict(registry[id]["kwargs"]), registry[id]["max_episode_steps"]
        return s
    class Env:
        pass
    from . import spaces, vector
''')

SPACES = textwrap.dedent('''
    import numpy as np
    class Box:
        def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
            self.shape, self.dtype = shape, np.dtype(dtype)
            self.low = np.full(shape, low, dtype=dtype)
            self.high = np.full(shape, high, dtype=dtype)
''')

VECTOR = textwrap.dedent('''
    class VectorEnv:
        pass
    class AutoresetMode:
        NEXT_STEP = "NextStep"
''')

CHECK = textwrap.dedent('''
    import importlib
    import numpy as np
    import gymnasium
    import ductile
    assert ductile.HAVE_GYMNASIUM
    assert set(gymnasium.registry) == {"ductile/" + t for t in [*ductile.TASKS, *ductile.DICT_TASKS]}, gymnasium.registry
    assert gymnasium.registry["ductile/WireShapePinsDict-v0"]["vector_entry_point"] is None
    assert "ductile/WireShapeRobust-v0" in gymnasium.registry
    for t, steps in ductile.TASK_STEPS.items():
        assert gymnasium.registry["ductile/" + t]["max_episode_steps"] == steps, t
    spec = gymnasium.registry["ductile/WireShapeGoal-v0"]
    module, cls = spec["entry_point"].split(":")
    env = getattr(importlib.import_module(module), cls)(**spec["kwargs"])
    assert isinstance(env, gymnasium.Env) and isinstance(env.observation_space, gymnasium.spaces.Box)
    assert env.observation_space.shape == (24,) and env.action_space.dtype == np.float32
    obs, info = env.reset(seed=0)
    assert obs.shape == (24,)
    module, cls = spec["vector_entry_point"].split(":")
    vec = getattr(importlib.import_module(module), cls)(num_envs=2, **spec["kwargs"])
    assert isinstance(vec, gymnasium.vector.VectorEnv) and vec.metadata["autoreset_mode"] == "NextStep"
    assert vec.reset(seed=0)[0].shape == (2, 24)
    print("ok")
''')


def test_registration_with_gymnasium(tmp_path):
    (tmp_path / "gymnasium").mkdir()
    (tmp_path / "gymnasium" / "__init__.py").write_text(FAKE)
    (tmp_path / "gymnasium" / "spaces.py").write_text(SPACES)
    (tmp_path / "gymnasium" / "vector.py").write_text(VECTOR)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path)] + [p for p in [env.get("PYTHONPATH")] if p])
    p = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, env=env)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stdout + p.stderr
