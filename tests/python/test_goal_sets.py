"""The goal sets the package carries (ductile.goal_set): the same goals as the repository's
assets/goals/, the episodes `ductile eval --goals` plays, and clear errors for a bad folder."""

import json
import os

import numpy as np
import pytest

import ductile
from conftest import ROOT


def test_packaged_sets_are_the_repositorys():
    assert set(ductile.goal_sets()) == {"test", "pins"}
    for name, count in (("test", 50), ("pins", 20)):
        goals = ductile.goal_set(name)
        assert len(goals) == count
        for i in (0, count - 1):
            with open(os.path.join(ROOT, "assets", "goals", name, f"goal_{i:04d}.json")) as f:
                theirs = json.load(f)
            np.testing.assert_array_equal(goals[i]["curvature"], theirs["curvature"])
        assert goals.curvatures().shape == (count, 9)


def test_a_goal_drawn_with_its_seed_is_the_set_goal():
    """goal i of the set is what the family draws with goal i's seed (reset(seed=...))."""
    goals = ductile.goal_set("test")
    env = goals.make_env()
    for i in (0, 7):
        _, info = env.reset(seed=int(goals.seeds[i]))
        np.testing.assert_allclose(info["goal"], goals[i]["curvature"], rtol=0, atol=1e-12)
    pins = ductile.goal_set("pins")
    _, info = pins.make_env().reset(seed=int(pins.seeds[3]))
    np.testing.assert_allclose(info["goal"], pins[3]["curvature"], rtol=0, atol=1e-12)


def test_eval_episodes_start_from_the_straight_wire():
    """The set's goals played as `ductile eval --goals` plays them (seed 10^9 + i, goal i): with
    the grip still, each episode ends at the straight wire's distance to its goal (the index's
    L_straight)."""
    goals = ductile.goal_set("test")
    env = goals.make_env(config={"task.episode_steps": 5})
    finals = []
    for i in range(3):
        env.reset(seed=goals.eval_seed(i), options={"goal": goals[i]["curvature"]})
        for _ in range(5):
            _, _, _, _, info = env.step(np.zeros(1, np.float32))
        finals.append(info["distance"])
    straight = [json.load(open(os.path.join(goals.path, "index.json")))["goals"][i]["L_straight"] for i in range(3)]
    np.testing.assert_allclose(finals, straight, rtol=1e-6)


def test_bad_sets_are_refused(tmp_path):
    with pytest.raises(ValueError, match="neither a packaged set"):
        ductile.goal_set("nope")
    with pytest.raises(ValueError, match="cannot read"):
        ductile.GoalSet(tmp_path)
    (tmp_path / "index.json").write_text('{"format": "ductile-goal-set", "count": 2, "goals": [{"file": "a.json", "seed": 1}]}')
    with pytest.raises(ValueError, match="count"):
        ductile.GoalSet(tmp_path)
    (tmp_path / "index.json").write_text('{"format": "ductile-goal-set", "count": 1, "goals": [{"file": "../a.json", "seed": 1}]}')
    with pytest.raises(ValueError, match="file"):
        ductile.GoalSet(tmp_path)
    (tmp_path / "index.json").write_text('{"format": "ductile-goal-set", "count": 1, "goals": [{"file": "a.json", "seed": -1}]}')
    with pytest.raises(ValueError, match="seed"):
        ductile.GoalSet(tmp_path)
    (tmp_path / "index.json").write_text("[1")
    with pytest.raises(ValueError, match="not JSON"):
        ductile.GoalSet(tmp_path)
