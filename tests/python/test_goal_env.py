"""The Dict tasks (hindsight relabelling's interface): the observation's keys, compute_reward equal
to the environment's reward on every step (inside the threshold too), relabelled rewards equal to
what the environment gives for the relabelled goal, and the batched forms."""

import numpy as np
import pytest

import ductile

SHORT = {"task.episode_steps": 40}


def episode(env, seed, actions, goal=None):
    obs, _ = env.reset(seed=seed, options=None if goal is None else {"goal": goal})
    out = []
    for a in actions:
        nxt, r, term, trunc, info = env.step(a)
        out.append((obs, nxt, r, term, trunc, info))
        obs = nxt
        if term or trunc:
            break
    return out


def push_then_hold(steps, push=15):
    """Full-speed push for `push` steps, then small moves: a bend, and steps inside the threshold."""
    rng = np.random.default_rng(3)
    a = [np.array([-1.0])] * push + [rng.uniform(-0.05, 0.05, 1) for _ in range(steps - push)]
    return [x.astype(np.float32) for x in a]


def test_dict_observation_matches_the_flat_task():
    flat = ductile.make("WireShapeGoal-v0", config=SHORT)
    env = ductile.make("WireShapeGoalDict-v0", config=SHORT)
    assert set(env.observation_space.spaces) == {"observation", "achieved_goal", "desired_goal"}
    k = flat.goal_offset
    fo, _ = flat.reset(seed=5)
    do, info = env.reset(seed=5)
    assert env.observation_space.contains(do)
    np.testing.assert_array_equal(do["observation"], fo[:k])
    np.testing.assert_array_equal(do["desired_goal"], fo[k:])
    np.testing.assert_array_equal(do["desired_goal"], info["goal"])
    for a in push_then_hold(10):
        fo, fr, *_ = flat.step(a)
        do, dr, _, _, info = env.step(a)
        np.testing.assert_array_equal(do["observation"], fo[:k])
        assert dr == fr
        # the achieved goal is the curvature the distance is measured on
        assert np.linalg.norm(do["achieved_goal"] - do["desired_goal"]) == pytest.approx(info["distance"], rel=1e-12)


@pytest.mark.parametrize("task", ["WireShapeGoalDict-v0", "WireShapeRobustDict-v0", "WireShapePinsDict-v0"])
def test_compute_reward_is_the_step_reward_inside_the_threshold_too(task):
    env = ductile.make(task, config=SHORT)
    steps = episode(env, 11, push_then_hold(40))
    # relabel every step with the goal it achieved itself: distance 0, so every reward is the
    # in-threshold r_max - |a| (which the goals alone cannot give)
    own = [env.compute_reward(nxt["achieved_goal"], nxt["achieved_goal"], info) for _, nxt, _, _, _, info in steps]
    reward_max = float(env.unwrapped._core.get("task.reward_max"))
    for r, (_, _, _, _, _, info) in zip(own, steps):
        assert r == pytest.approx(reward_max - info["motion"], abs=1e-15)
    assert len(set(own)) > 1  # |a| differs between steps
    for _, nxt, r, term, trunc, info in steps:
        assert env.compute_reward(nxt["achieved_goal"], nxt["desired_goal"], info) == r
        assert env.compute_terminated(nxt["achieved_goal"], nxt["desired_goal"], info) == term
        assert env.compute_truncated(nxt["achieved_goal"], nxt["desired_goal"], info) == trunc


def test_some_steps_are_inside_the_threshold():
    """The goal-conditioned episode of test_relabelled... reaches in-threshold rewards when the
    goal is an achieved one: the branch r_max - |a| is exercised by the environment itself."""
    env = ductile.make("WireShapeGoalDict-v0", config=SHORT)
    actions = push_then_hold(40)
    first = episode(env, 11, actions)
    goal = first[20][1]["achieved_goal"]
    again = episode(env, 11, actions, goal=goal)
    inside = [s for s in again if s[5]["distance"] < env.threshold]
    assert inside, "no step inside the threshold"
    for _, nxt, r, _, _, info in inside:
        assert r == env.compute_reward(nxt["achieved_goal"], goal, info)
        assert r > 0


def test_relabelled_rewards_equal_the_environments_for_that_goal():
    """HER's `future` relabelling: the goal achieved later in the episode, substituted into an
    earlier transition, gets the reward the environment gives when that goal is the episode's."""
    env = ductile.make("WireShapeGoalDict-v0", config=SHORT)
    actions = push_then_hold(40)
    first = episode(env, 2, actions)
    for future in (5, 18, 30, 39):
        goal = first[future][1]["achieved_goal"]
        replay = episode(env, 2, actions, goal=goal)  # the goal does not change the wire's motion
        relabelled = env.compute_reward(
            np.stack([s[1]["achieved_goal"] for s in first]), np.broadcast_to(goal, (len(first), goal.size)),
            [s[5] for s in first])
        np.testing.assert_array_equal(relabelled, np.array([s[2] for s in replay]))
        for a, b in zip(first, replay):
            np.testing.assert_array_equal(a[1]["achieved_goal"], b[1]["achieved_goal"])


def test_batched_forms_agree():
    env = ductile.make("WireShapeGoalDict-v0", config=SHORT)
    steps = episode(env, 4, push_then_hold(12, push=6))
    ach = np.stack([s[1]["achieved_goal"] for s in steps])
    des = np.stack([s[1]["desired_goal"] for s in steps])
    infos = [s[5] for s in steps]
    one_by_one = np.array([env.compute_reward(a, d, i) for a, d, i in zip(ach, des, infos)])
    np.testing.assert_array_equal(env.compute_reward(ach, des, infos), one_by_one)
    np.testing.assert_array_equal(env.compute_reward(ach, des, np.array(infos, dtype=object)), one_by_one)
    as_arrays = {"motion": np.array([i["motion"] for i in infos]), "blowup": np.array([i["blowup"] for i in infos])}
    np.testing.assert_array_equal(env.compute_reward(ach, des, as_arrays), one_by_one)
    np.testing.assert_array_equal(env.compute_reward(ach.reshape(2, 6, -1), des.reshape(2, 6, -1), infos),
                                  one_by_one.reshape(2, 6))
    with pytest.raises(ValueError, match="motion"):
        env.compute_reward(ach, des, [{}] * len(infos))
    with pytest.raises(ValueError, match="goals of"):
        env.compute_reward(ach[:, :3], des, infos)


def test_blowup_reward_does_not_depend_on_the_goal():
    # (the flat task's blow-up step and its reward: test_env.py; the reward function is the same)
    env = ductile.make("WireShapeGoalDict-v0", config={"task.blowup_penalty": 77.0})
    obs, _ = env.reset(seed=0)
    info = {"motion": 0.25, "blowup": True}
    assert env.compute_reward(obs["achieved_goal"], obs["achieved_goal"], info) == -77.0
    assert env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == -77.0
    assert env.compute_terminated(obs["achieved_goal"], obs["desired_goal"], info)
    info["blowup"] = False
    assert env.compute_reward(obs["achieved_goal"], obs["achieved_goal"], info) == 1.5 - 0.25


def test_dict_tasks_and_errors():
    assert set(ductile.DICT_TASKS) >= {"WireShapeGoalDict-v0", "WireShapeRobustDict-v0", "WireShapePinsDict-v0"}
    with pytest.raises(ValueError, match="Dict observation"):
        ductile.make_vec("WireShapeGoalDict-v0", num_envs=2)
    with pytest.raises(ValueError, match="unknown Dict environment"):
        ductile.WireShapeGoalDictEnv(task="WireShape-v0")
    with pytest.raises(ductile.ConfigError, match="goal_conditioned"):
        ductile.make("WireShapeGoalDict-v0", config={"task.mode": "paper"})
