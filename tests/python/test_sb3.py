"""The environments as stable-baselines3 clients use them: SB3's own check_env (render check
included), ductile.sb3.VecEnv step for step against SB3's DummyVecEnv, and HER's replay buffer
over the Dict task. Skipped without stable-baselines3 unless DUCTILE_REQUIRE_SB3=1 (CI installs it)."""

import os

import numpy as np
import pytest

import ductile

if os.environ.get("DUCTILE_REQUIRE_SB3") == "1":
    import stable_baselines3  # noqa: F401  (CI: it must be there)
else:
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")

from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import ductile.sb3  # noqa: E402


@pytest.fixture(autouse=True)
def _sb3_logs_in_tmp_path(tmp_path, monkeypatch):
    # SB3's learn() makes a log folder even when it logs nothing: $SB3_LOGDIR, else a new
    # SB3-<date> folder in the system's temporary directory, left behind by every run
    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path / "sb3_logs"))


@pytest.mark.parametrize("task", ["WireShape-v0", "WireShapeGoal-v0", "WireShapeGoalDict-v0"])
def test_sb3_check_env_with_its_render_check(task):
    env = ductile.make(task, render_mode="rgb_array", width=64, height=48)
    check_env(env, warn=True, skip_render_check=False)


@pytest.mark.parametrize("task", ["WireShapeGoal-v0", "WireShapeRobust-v0"])
def test_vec_env_equals_dummy_vec_env_step_for_step(task):
    n, horizon = 3, 7  # episodes of 7 steps: several autoresets in 30 steps
    config = {"task.episode_steps": horizon}
    ours = ductile.sb3.VecEnv(ductile.make_vec(task, num_envs=n, config=config))
    theirs = DummyVecEnv([lambda: ductile.make(task, config=config) for _ in range(n)])
    assert ours.num_envs == theirs.num_envs
    assert ours.observation_space == theirs.observation_space and ours.action_space == theirs.action_space
    assert ours.seed(123) == theirs.seed(123)
    np.testing.assert_array_equal(ours.reset(), theirs.reset())
    assert [i["episode_seed"] for i in ours.reset_infos] == [i["episode_seed"] for i in theirs.reset_infos]
    rng = np.random.default_rng(0)
    dones_seen = 0
    for _ in range(30):
        a = rng.uniform(-1, 1, (n, ours.action_space.shape[0])).astype(np.float32)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = theirs.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1.dtype == r2.dtype and np.array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for x, y in zip(i1, i2):
            for key, value in x.items():
                np.testing.assert_array_equal(value, y[key], err_msg=key)
        dones_seen += int(d1.sum())
    assert dones_seen >= n * 3
    # unseeded resets continue each environment's stream the same way
    np.testing.assert_array_equal(ours.reset(), theirs.reset())
    ours.close()
    theirs.close()


def test_vec_env_refuses_what_it_cannot_do():
    venv = ductile.sb3.VecEnv(ductile.make_vec("WireShapeGoal-v0", num_envs=2))
    assert venv.get_attr("render_mode") == [None, None]
    assert venv.env_is_wrapped(object) == [False, False]
    with pytest.raises(AttributeError, match="get_attr"):
        venv.get_attr("compute_reward")
    with pytest.raises(NotImplementedError):
        venv.env_method("reset")
    with pytest.raises(TypeError, match="make_vec"):
        ductile.sb3.VecEnv(ductile.make("WireShapeGoal-v0"))


def test_her_replay_buffer_relabels_with_the_environments_reward():
    """SB3's HerReplayBuffer (future strategy) over the Dict task: SAC learns 120 steps, and the
    sampled rewards, relabelled ones included, are the task's reward of the sampled goal."""
    from stable_baselines3 import SAC, HerReplayBuffer

    make = lambda: ductile.make("WireShapeGoalDict-v0", config={"task.episode_steps": 20})  # noqa: E731
    venv = DummyVecEnv([make])
    model = SAC("MultiInputPolicy", venv, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future",
                                      "copy_info_dict": True},
                learning_starts=60, batch_size=32, policy_kwargs={"net_arch": [32, 32]}, seed=0, device="cpu")
    model.learn(120)
    batch = model.replay_buffer.sample(256)
    env = make()
    ach = batch.next_observations["achieved_goal"].numpy()
    des = batch.observations["desired_goal"].numpy()
    buf = model.replay_buffer
    episode_goals = np.unique(buf.observations["desired_goal"][: buf.pos, 0], axis=0)  # as the episodes had them
    assert 5 <= len(episode_goals) <= 6  # 120 steps of 20-step episodes
    relabelled = ~np.any(np.all(des[:, None, :] == episode_goals[None, :, :], axis=2), axis=1)
    assert relabelled.sum() > 100  # 4 of 5 sampled transitions get a future goal
    # the reward of each sampled transition from its goal and its action (|a| is the reward's
    # motion term; no step blew up): as the environment gives it
    # (eq. 5 of the paper written out here, not through compute_reward, which the buffer called)
    motion = np.abs(np.clip(batch.actions.numpy()[:, 0].astype(np.float64), -1, 1))
    distance = np.linalg.norm(ach - des, axis=1)
    r_max, clip = (float(env.unwrapped._core.get(k)) for k in ("task.reward_max", "task.reward_clip"))
    expected = np.clip(np.where(distance >= env.threshold, -distance, r_max - motion), -clip, clip)
    np.testing.assert_allclose(batch.rewards.numpy()[:, 0], expected, rtol=1e-6, atol=1e-6)
    assert (expected[relabelled] > 0).any()  # some relabelled goals are reached: r_max - |a|
