"""Run against the package `pip install --no-build-isolation .` installed (scripts/bootstrap.sh
test): it is that package, with its data, not the build tree's."""

import os

import numpy as np
import pytest

import ductile


@pytest.mark.skipif(os.environ.get("DUCTILE_EXPECT_INSTALLED") != "1",
                    reason="run from the build tree: scripts/bootstrap.sh test runs it against the pip-installed package")
def test_is_the_installed_package():
    here = os.path.dirname(ductile.__file__)
    assert "site-packages" in here, here
    for f in ("data/DejaVuSans.ttf", "data/tasks/paper.toml", "data/tasks/goal_conditioned.toml",
              "data/goals/test/index.json", "data/goals/pins/goal_0019.json"):
        assert os.path.isfile(os.path.join(here, f)), f
    assert ductile.goal_set("test").path.startswith(here)
    # the wheel is portable unless DUCTILE_NATIVE=1 asked otherwise (its version says so)
    from importlib.metadata import version
    assert version("ductile") == "0.1.0", version("ductile")


def test_installed_package_works():
    env = ductile.make("WireShapeGoal-v0", render_mode="rgb_array", width=64, height=48)
    obs, _ = env.reset(seed=0)
    assert env.render().shape == (48, 64, 3)
    vec = ductile.make_vec("WireShapeGoal-v0", num_envs=2)
    o, _ = vec.reset(seed=0)
    assert np.array_equal(o[0], obs)
