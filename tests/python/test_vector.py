"""The vector environment: the same as N single environments step for step, autoreset included;
thread counts do not change results; buffers and errors."""

import numpy as np
import pytest

import ductile

CFG = {"task.episode_steps": 7}  # short episodes: several autoresets in a test


def single_run(task, n, seed, actions, stagger=(), **kw):
    """What N separate environments give under next-step autoreset, written out by hand; the
    environments in `stagger` are reset once more after their first step (reset_mask)."""
    envs = [ductile.make(task, config=CFG, **kw) for _ in range(n)]
    obs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    first = []
    for i, e in enumerate(envs):
        first.append(e.step(actions[0][i]))
    for i in stagger:
        envs[i].reset()
    out = []
    pending = [False] * n
    for a in actions[1:]:
        o, r = np.empty_like(obs), np.zeros(n)
        te, tr, was_reset = np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool)
        seeds = np.zeros(n, np.uint64)
        for i, e in enumerate(envs):
            if pending[i]:
                o[i], info = e.reset()
                seeds[i] = info["episode_seed"]
                pending[i] = False
                was_reset[i] = True
                continue
            o[i], r[i], te[i], tr[i], _ = e.step(a[i])
            pending[i] = te[i] or tr[i]
        out.append((o, r, te, tr, was_reset, seeds, [e.unwrapped._core.steps for e in envs]))
    return obs, first, out


@pytest.mark.parametrize("task,action", [("WireShapeGoal-v0", "linear_angular"), ("WireShape-v0", "linear")])
@pytest.mark.parametrize("threads", [1, 2, 3])
def test_equals_single_environments(task, action, threads):
    n, steps = 3, 20
    rng = np.random.default_rng(2)
    d = 2 if action == "linear_angular" else 1
    actions = rng.uniform(-1, 1, size=(steps, n, d)).astype(np.float32)
    stagger = (1,)  # environment 1 starts again after one step: its episodes end apart from the others'
    obs0, first, want = single_run(task, n, 40, actions, stagger, action=action)
    vec = ductile.make_vec(task, num_envs=n, num_threads=threads, config=CFG, action=action)
    assert vec.num_threads == min(threads, n)
    obs, info = vec.reset(seed=40)
    assert list(info["episode_seed"]) == [40, 41, 42]
    assert np.array_equal(obs, obs0)
    obs, r, _, _, _ = vec.step(actions[0])
    assert np.array_equal(obs, np.stack([f[0] for f in first])) and np.array_equal(r, [f[1] for f in first])
    mask = np.zeros(n, bool)
    mask[list(stagger)] = True
    obs, info = vec.reset(options={"reset_mask": mask})
    assert np.array_equal(info["_episode_seed"], mask)
    mixed = 0
    for k, a in enumerate(actions[1:]):
        obs, r, te, tr, info = vec.step(a)
        o, wr, wte, wtr, was_reset, seeds, lengths = want[k]
        assert np.array_equal(obs, o), k
        assert np.array_equal(r, wr) and np.array_equal(te, wte) and np.array_equal(tr, wtr), k
        ended = te | tr
        if ended.any():
            assert np.array_equal(info["_final_obs"], ended)
            for i in range(n):
                if ended[i]:
                    assert np.array_equal(info["final_obs"][i], o[i])
                    assert info["final_info"]["episode_length"][i] == lengths[i] == 7
                else:
                    assert info["final_obs"][i] is None
            mixed += 0 < ended.sum() < n
        assert "episode" not in info  # RecordEpisodeStatistics' key
        # the autoreset steps are the ones the hand-stepped environments reset on, with their seeds
        if was_reset.any():
            assert np.array_equal(info["_episode_seed"], was_reset), k
            assert np.array_equal(info["episode_seed"][was_reset], seeds[was_reset]), k
        else:
            assert "episode_seed" not in info
        assert np.array_equal(info["_distance"], ~was_reset), k
    assert mixed >= 2  # steps where some environments ended and others did not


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
    before = vec.step(np.zeros((2, 1)))[0]
    keep = before.copy()
    with pytest.raises(ValueError, match="environment 1.*outside the action space"):
        vec.step(bad)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="environment 1.*not finite"):
        vec.step(bad)
    # nothing moved: the next step gives what a fresh vector's second step gives
    after = vec.step(np.zeros((2, 1)))[0].copy()
    assert np.array_equal(before, keep)  # refused steps did not turn the buffers: `before` still holds
    fresh = ductile.make_vec("WireShape-v0", num_envs=2)
    fresh.reset(seed=0)
    fresh.step(np.zeros((2, 1)))
    assert np.array_equal(after, fresh.step(np.zeros((2, 1)))[0])
    with pytest.raises(IndexError):
        vec._core.render(5)
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": [True]})
    with pytest.raises(ValueError, match="2\\^64"):
        vec.reset(seed=2**64 - 1)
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


def test_one_call_at_a_time():
    """A second Python thread into an environment whose step released the GIL is refused, not
    raced (nor deadlocked)."""
    import threading

    for make, action in ((lambda: ductile.make_vec("WireShape-v0", num_envs=2), np.zeros((2, 1))),
                         (lambda: ductile.make("WireShape-v0", config={"task.episode_steps": 100000}), np.zeros(1))):
        env = make()
        env.reset(seed=0)
        errors, stop = [], threading.Event()

        def hammer():
            while not stop.is_set():
                try:
                    env.step(action)
                except RuntimeError as e:
                    errors.append(str(e))

        t = threading.Thread(target=hammer)
        t.start()
        try:
            for _ in range(300):
                try:
                    env.step(action)
                except RuntimeError as e:
                    errors.append(str(e))
        finally:
            stop.set()
            t.join(timeout=60)
        assert not t.is_alive()
        assert errors and all("in use by another thread" in e for e in errors), errors[:3]


def test_num_envs_has_a_maximum():
    with pytest.raises(ValueError, match="num_envs: 257 is more than the maximum, 256"):
        ductile.make_vec("WireShape-v0", num_envs=257)


def test_inherited_through_fork_is_refused_not_hung():
    """A vector environment with worker threads, inherited by a fork()ed child: its step refuses
    with a clear error (the workers are the parent's threads) and close() returns, where both
    used to wait forever; the parent's environment goes on."""
    import os
    import time

    vec = ductile.make_vec("WireShape-v0", num_envs=2, num_threads=2)
    vec.reset(seed=0)
    pid = os.fork()
    if pid == 0:  # the child: exit status 0 only if both behave
        code = 1
        try:
            try:
                vec.step(np.zeros((2, 1)))
            except RuntimeError as e:
                code = 0 if "inherited through fork()" in str(e) else 3
            vec.close()
        finally:
            os._exit(code)
    deadline = time.monotonic() + 30
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            pytest.fail("the forked child hung in step() or close()")
        time.sleep(0.05)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
    assert vec.step(np.zeros((2, 1)))[0].shape == (2, vec.single_observation_space.shape[0])
    vec.close()
