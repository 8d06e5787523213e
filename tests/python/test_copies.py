"""Copies of an environment (pickle, copy.deepcopy) continue its episode bit for bit, and close()
frees only the renderer."""

import copy
import pickle

import numpy as np
import pytest

import ductile


def actions(n, dims=1, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, dims).astype(np.float32) for _ in range(n)]


def same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            same(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for u, v in zip(a, b):
            same(u, v)
    else:
        np.testing.assert_array_equal(a, b)


def continue_both(env, other, acts):
    for a in acts:
        x, y = env.step(a), other.step(a)
        for u, v in zip(x, y):
            same(u, v)
        if x[2] or x[3]:
            same(env.reset(), other.reset())  # the seed stream goes on the same way


@pytest.mark.parametrize("task", ["WireShape-v0", "WireShapeRobust-v0", "WireShapePinsDict-v0"])
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copy_continues_the_episode_bit_for_bit(task, how):
    env = ductile.make(task, config={"task.episode_steps": 30})
    env.reset(seed=7)
    for a in actions(12, env.action_space.shape[0]):
        env.step(a)
    dup = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert dup is not env and type(dup) is type(env) and dup.task == env.task
    assert dup.spec == env.spec and dup.episode_steps == env.episode_steps
    assert dup.np_random.bit_generator.state == env.np_random.bit_generator.state
    same(dup.goal, env.goal)
    # 40 steps: through the episode's end (30) and into the next, unseeded episode
    continue_both(env, dup, actions(40, env.action_space.shape[0], seed=1))


def test_a_copy_before_the_first_reset_and_after_the_end():
    env = ductile.make("WireShapeGoal-v0", config={"task.episode_steps": 3})
    fresh = copy.deepcopy(env)
    with pytest.raises(RuntimeError, match="reset"):
        fresh.step(np.zeros(1, np.float32))
    same(fresh.reset(seed=3), env.reset(seed=3))
    for _ in range(3):
        env.step(np.zeros(1, np.float32))
    ended = copy.deepcopy(env)
    with pytest.raises(RuntimeError, match="reset"):
        ended.step(np.zeros(1, np.float32))
    same(ended.reset(), env.reset())


def test_a_copy_keeps_the_configuration_not_the_file(tmp_path):
    cfg = tmp_path / "wire.toml"
    cfg.write_text("[wire]\nradius = 4e-4\n")
    env = ductile.make("WireShape-v0", config_file=cfg, config={"task.episode_steps": 20})
    env.reset(seed=1)
    cfg.write_text("[wire]\nradius = 9e-4\n")  # a copy does not read it again
    dup = pickle.loads(pickle.dumps(env))
    assert dup.config_toml() == env.config_toml()
    continue_both(env, dup, actions(10))


def test_a_copy_of_a_paper_task_with_a_goal_of_its_own():
    goal = ductile.sine_goal("0.02,8,3")["curvature"]
    env = ductile.make("WireShape-v0", goal=goal)
    env.reset(seed=0, options={"goal": goal * 0.5})
    env.step(np.array([-0.5], np.float32))
    dup = copy.deepcopy(env)
    same(dup.goal, goal * 0.5)
    continue_both(env, dup, actions(5))
    same(dup.reset(seed=0)[0], env.reset(seed=0)[0])
    same(dup.goal, goal)


def test_close_frees_the_renderer_and_the_environment_goes_on():
    env = ductile.make("WireShapeGoal-v0", render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    before = env.render()
    env.close()
    env.close()  # twice is fine
    env.step(np.zeros(1, np.float32))  # as stable-baselines3's check_env does after close()
    frame = env.render()  # a new offscreen context
    assert frame.shape == before.shape == (48, 64, 3)
    env.reset(seed=0)
    np.testing.assert_array_equal(env.render(), before)
    with ductile.make("WireShape-v0") as e:
        e.reset(seed=0)
    e.step(np.zeros(1, np.float32))
