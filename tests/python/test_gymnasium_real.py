"""The package under the real Gymnasium (1.0.0 from PyPI, which `scripts/bootstrap.sh test`
installs into its venv, and 0.29.1 after it; skipped where Gymnasium is absent unless
DUCTILE_REQUIRE_GYMNASIUM=1): its vector envs over the single environment, make_vec's keywords,
the specs' horizons, the Dict ids under Gymnasium's checker."""

import os

import numpy as np
import pytest

import ductile

if os.environ.get("DUCTILE_REQUIRE_GYMNASIUM") == "1":
    import gymnasium as gym  # noqa: F401 - must be importable here
else:
    gym = pytest.importorskip("gymnasium")


def test_the_version_asked_for():
    """CI runs this file under 1.0.0 and again under 0.29.1 (DUCTILE_GYMNASIUM_VERSION)."""
    assert gym.__version__ == os.environ.get("DUCTILE_GYMNASIUM_VERSION", gym.__version__)


def test_specs_carry_the_presets_horizons():
    for task, steps in ductile.TASK_STEPS.items():
        assert gym.spec("ductile/" + task).max_episode_steps == steps, task
        env = ductile.make(task)
        assert env.episode_steps == steps, task  # the table follows the presets
        assert env.spec is not None and env.spec.max_episode_steps == steps, task
        env.close()


def test_unseeded_episode_seeds_fit_gymnasiums_info_arrays():
    # about half of the unseeded seeds are >= 2^63; Gymnasium's _add_info builds an array of the
    # value's type and assigns it, which a Python int >= 2^63 overflows
    env = ductile.make("WireShapeGoal-v0")
    big = 0
    for _ in range(16):
        info = env.reset()[1]
        value = info["episode_seed"]
        array = np.zeros(2, dtype=type(value))
        array[0] = value
        assert int(array[0]) == env.episode_seed
        big += env.episode_seed >= 2**63
    assert big > 0  # the case that overflowed was drawn
    env.close()


@pytest.mark.parametrize("kind", ["sync", "async"])
def test_gymnasium_vector_envs_autoreset_over_the_single_env(kind):
    cls = gym.vector.SyncVectorEnv if kind == "sync" else gym.vector.AsyncVectorEnv
    v = cls([lambda: ductile.make("WireShapeGoal-v0")] * 2)
    v.reset(seed=0)
    zero = np.zeros(v.action_space.shape, dtype=np.float32)
    truncations = 0
    for _ in range(251):  # past the first autoreset at 250 steps
        _, _, term, trunc, info = v.step(zero)
        truncations += int(trunc.sum())
        assert not term.any()
    assert truncations == 2
    v.close()


def test_make_vec_takes_its_keywords():
    v = gym.make_vec("ductile/WireShapeGoal-v0", num_envs=2, max_episode_steps=50)
    v.reset(seed=0)
    zero = np.zeros(v.action_space.shape, dtype=np.float32)
    ends = [bool(v.step(zero)[3].any()) for _ in range(50)]
    assert ends[49] and not any(ends[:49])  # truncated at the 50th step
    v.close()
    with pytest.raises(ductile.ConfigError, match="max_episode_steps"):
        gym.make_vec("ductile/WireShapeGoal-v0", num_envs=2, max_episode_steps=0)


def test_make_truncates_where_the_spec_says():
    env = gym.make("ductile/WireShapeGoal-v0", max_episode_steps=20)
    env.reset(seed=1)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    ends = [env.step(zero)[3] for _ in range(20)]
    assert ends[19] and not any(ends[:19])
    env.close()


def test_dict_ids_pass_gymnasiums_checker_and_vectorise():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("ductile/WireShapeGoalDict-v0", max_episode_steps=30)
    check_env(env.unwrapped)
    assert isinstance(env.observation_space, gym.spaces.Dict)
    obs, info = env.reset(seed=2)
    obs, reward, *_, info = env.step(np.zeros(1, np.float32))
    assert reward == env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
    env.close()
    v = gym.make_vec("ductile/WireShapeGoalDict-v0", num_envs=2, vectorization_mode="sync")
    obs, _ = v.reset(seed=0)
    assert obs["desired_goal"].shape == (2, 9)
    v.close()
