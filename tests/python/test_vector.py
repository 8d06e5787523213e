"""The vector environment: the same as N single environments step for step, autoreset included;
thread counts do not change results; buffers and errors."""

import numpy as np
import pytest

import ductile

CFG = {"task.episode_steps": 7}  # short episodes: several autoresets in a test


def single_run(task, n, seed, actions, **kw):
    """What N separate environments give under next-step autoreset, written out by hand."""
    envs = [ductile.make(task, config=CFG, **kw) for _ in range(n)]
    obs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    out = [(obs, None, None, None)]
    pending = [False] * n
    for a in actions:
        o, r = np.empty_like(obs), np.zeros(n)
        te, tr = np.zeros(n, bool), np.zeros(n, bool)
        for i, e in enumerate(envs):
            if pending[i]:
                o[i] = e.reset()[0]
                pending[i] = False
                continue
            o[i], r[i], te[i], tr[i], _ = e.step(a[i])
            pending[i] = te[i] or tr[i]
        out.append((o, r, te, tr))
    return out


@pytest.mark.parametrize("task,action", [("WireShapeGoal-v0", "linear_angular"), ("WireShape-v0", "linear")])
@pytest.mark.parametrize("threads", [1, 2, 3])
def test_equals_single_environments(task, action, threads):
    n, steps = 3, 20
    rng = np.random.default_rng(2)
    d = 2 if action == "linear_angular" else 1
    actions = rng.uniform(-1, 1, size=(steps, n, d)).astype(np.float32)
    want = single_run(task, n, 40, actions, action=action)
    vec = ductile.make_vec(task, num_envs=n, num_threads=threads, config=CFG, action=action)
    assert vec.num_threads == min(threads, n)
    obs, info = vec.reset(seed=40)
    assert list(info["episode_seed"]) == [40, 41, 42]
    assert np.array_equal(obs, want[0][0])
    ended_seen = reset_seen = 0
    for k, a in enumerate(actions):
        obs, r, te, tr, info = vec.step(a)
        o, wr, wte, wtr = want[k + 1]
        assert np.array_equal(obs, o), k
        assert np.array_equal(r, wr) and np.array_equal(te, wte) and np.array_equal(tr, wtr), k
        if "final_obs" in info:
            ended_seen += 1
            for i in np.flatnonzero(info["_final_obs"]):
                assert np.array_equal(info["final_obs"][i], o[i])
                assert info["episode"]["l"][i] == 7
        if "episode_seed" in info:
            reset_seen += 1
            assert not np.any(info["_distance"] & info["_episode_seed"])
    assert ended_seen >= 2 and reset_seen >= 2


def test_buffers():
    vec = ductile.make_vec("WireShapeGoal-v0", num_envs=2)
    o0, _ = vec.reset(seed=0)
    first = o0.copy()
    o1 = vec.step(np.zeros((2, 1)))[0]
    assert o0 is not o1 and not np.shares_memory(o0, o1)  # obs and next_obs stay apart
    keep = o1.copy()
    o2 = vec.step(np.zeros((2, 1)))[0]
    assert o2 is o0  # the two buffers alternate, nothing is allocated per step
    assert np.array_equal(o1, keep)
    fresh = ductile.make_vec("WireShapeGoal-v0", num_envs=2, copy=True)
    a, _ = fresh.reset(seed=0)
    fresh.step(np.zeros((2, 1)))
    c = fresh.step(np.zeros((2, 1)))[0]
    assert a is not c and np.array_equal(a, first)


def test_spaces():
    vec = ductile.make_vec("WireShapeGoal-v0", num_envs=4, action="linear_angular_compliance")
    assert vec.single_observation_space.shape == (26,)
    assert vec.single_action_space.shape == (3,)
    assert vec.observation_space.shape == (4, 26) and vec.action_space.shape == (4, 3)
    assert vec.metadata["autoreset_mode"] in ("next_step",) or "NEXT_STEP" in str(vec.metadata["autoreset_mode"])


def test_errors():
    with pytest.raises(ValueError, match="num_envs"):
        ductile.make_vec("WireShape-v0", num_envs=0)
    with pytest.raises(ValueError, match="wire.radius"):
        ductile.make_vec("WireShape-v0", num_envs=2, config={"wire.radius": 1.0})
    vec = ductile.make_vec("WireShape-v0", num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((2, 1)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 1)))
    bad = np.zeros((2, 1))
    bad[1, 0] = 2.0
    with pytest.raises(ValueError, match="environment 1.*outside the action space"):
        vec.step(bad)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="environment 1.*not finite"):
        vec.step(bad)
    # nothing moved
    _, _, _, _, info = vec.step(np.zeros((2, 1)))
    assert list(info["distance"] > 0) == [True, True]
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=[1])
    vec.close()
    with pytest.raises(RuntimeError, match="closed"):
        vec.step(np.zeros((2, 1)))


def test_frames():
    vec = ductile.make_vec("WireShape-v0", num_envs=2, render_mode="rgb_array", width=160, height=120)
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == (120, 160, 3)
