"""The single environment: Gymnasium's API (in the spirit of gymnasium.utils.env_checker), its
seeding, its errors, and the same trajectory as `ductile rollout`."""

import math
import os

import numpy as np
import pytest

import ductile
from conftest import read_csv, run, same_build


def check_env(env, seed=0, steps=30):
    """Spaces, dtypes, bounds and the reset/step signatures and types."""
    osp, asp = env.observation_space, env.action_space
    for sp in (osp, asp):
        assert isinstance(sp.shape, tuple) and all(isinstance(s, int) for s in sp.shape)
        assert sp.low.shape == sp.shape and sp.high.shape == sp.shape
        assert sp.low.dtype == sp.dtype and sp.high.dtype == sp.dtype
    assert osp.dtype == np.float64 and asp.dtype == np.float32
    assert np.all(asp.low == -1) and np.all(asp.high == 1)
    out = env.reset(seed=seed)
    assert isinstance(out, tuple) and len(out) == 2
    obs, info = out
    assert isinstance(info, dict)
    assert obs.shape == osp.shape and obs.dtype == osp.dtype and osp.contains(obs)
    asp.seed(seed)
    for _ in range(steps):
        out = env.step(asp.sample())
        assert isinstance(out, tuple) and len(out) == 5
        obs, reward, terminated, truncated, info = out
        assert obs.shape == osp.shape and obs.dtype == np.float64 and osp.contains(obs)
        assert isinstance(reward, float) and math.isfinite(reward)
        assert isinstance(terminated, bool) and isinstance(truncated, bool)
        assert isinstance(info, dict) and {"distance", "is_success", "blowup"} <= set(info)
        if terminated or truncated:
            env.reset()


@pytest.mark.parametrize("task", sorted(ductile.TASKS))
@pytest.mark.parametrize("action", ductile.ACTION_MODES)
def test_api(task, action):
    env = ductile.make(task, action=action)
    n_goal = 0 if task == "WireShape-v0" else 9
    loads = 6 if task in ("WireShape-v0", "WireShapeGoal-v0") else 4  # the benchmark's: the planar observation
    extra = {"linear": 0, "linear_angular": 1, "linear_angular_compliance": 2}[action]
    assert env.observation_space.shape == (9 + loads + extra + n_goal,)
    assert env.action_space.shape == (1 + extra,)
    check_env(env)
    env.close()


def trajectory(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(np.concatenate([obs, [r, info["distance"]]]))
        if term or trunc:
            break
    return out


def test_determinism_under_a_seed():
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, size=(40, 2)).astype(np.float32)
    a = ductile.make("WireShapeGoal-v0", action="linear_angular")
    b = ductile.make("WireShapeGoal-v0", action="linear_angular")
    ta, tb = trajectory(a, actions, 7), trajectory(b, actions, 7)
    assert all(np.array_equal(x, y) for x, y in zip(ta, tb))
    # the same environment, reset with the same seed again
    assert all(np.array_equal(x, y) for x, y in zip(ta, trajectory(a, actions, 7)))
    # another seed draws another goal
    other = trajectory(a, actions, 8)
    assert not np.array_equal(ta[0], other[0])


def test_seed_stream_continues():
    env = ductile.make("WireShapeGoal-v0")
    _, i0 = env.reset(seed=11)
    assert i0["episode_seed"] == 11
    goals = [env.goal.copy()]
    seeds = [env.reset()[1]["episode_seed"] for _ in range(3)]
    assert len(set(seeds + [11])) == 4
    # the stream is a function of the given seed only
    env2 = ductile.make("WireShapeGoal-v0")
    env2.reset(seed=11)
    assert [env2.reset()[1]["episode_seed"] for _ in range(3)] == seeds
    assert np.array_equal(goals[0], ductile.make("WireShapeGoal-v0").reset(seed=11)[1]["goal"])
    # without any seed the first episode comes from the operating system
    s1 = ductile.make("WireShapeGoal-v0").reset()[1]["episode_seed"]
    s2 = ductile.make("WireShapeGoal-v0").reset()[1]["episode_seed"]
    assert s1 != s2


def test_goal_option():
    env = ductile.make("WireShapeGoal-v0")
    goal = ductile.sine_goal("0.02,8,3")["curvature"]
    obs, info = env.reset(seed=3, options={"goal": goal})
    assert np.array_equal(info["goal"], goal)
    assert np.array_equal(obs[env.goal_offset:], goal)
    # the option is for that episode: the paper task's next reset has its configured goal again
    paper = ductile.make("WireShape-v0")
    configured = paper.reset(seed=0)[1]["goal"]
    assert np.array_equal(paper.reset(options={"goal": goal})[1]["goal"], goal)
    assert np.array_equal(paper.reset()[1]["goal"], configured)


def test_history_in_the_observation():
    """task.history = 2: the last two steps' observations (without the goal) and commanded
    actions, newest first, then the goal; the present part is the observation without history."""
    plain = ductile.make("WireShapeRobust-v0")
    env = ductile.make("WireShapeRobust-v0", config={"task.history": 2})
    p = plain.goal_offset  # the present entries
    b = p + 1  # one step of history: its observation and its (one) action
    assert env.observation_space.shape == (plain.observation_space.shape[0] + 2 * b,)
    assert env.goal_offset == p + 2 * b
    seen, acts = [plain.reset(seed=4)[0]], []
    obs = env.reset(seed=4)[0]
    for t, a in enumerate([None, -1.0, 0.5, -0.25]):
        if a is not None:
            seen.append(plain.step(np.array([a]))[0])
            obs = env.step(np.array([a]))[0]
            acts.append(a)
        assert np.array_equal(obs[:p], seen[t][:p]), t
        for j in range(2):
            s = max(t - 1 - j, 0)
            assert np.array_equal(obs[p + j * b : p + j * b + p], seen[s][:p]), (t, j)
            assert obs[p + j * b + p] == (acts[t - 1 - j] if t - 1 - j >= 0 else 0.0), (t, j)
        assert np.array_equal(obs[env.goal_offset :], seen[t][p:]), t  # the goal


def write_actions(path, actions):
    with open(path, "w") as f:
        f.write(",".join(f"a{i}" for i in range(actions.shape[1])) + "\n")
        for row in actions:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


@pytest.mark.parametrize(
    "task,action,extra",
    [
        ("WireShape-v0", "linear", []),
        ("WireShapeGoal-v0", "linear_angular_compliance", []),
        ("WireShape-v0", "linear", ["wire.radius=0.0004"]),
    ],
)
def test_same_trajectory_as_rollout(exe, root, tmp_path, task, action, extra):
    """Bit for bit: every column of `ductile rollout`'s trajectory.csv."""
    rng = np.random.default_rng(5)
    d = {"linear": 1, "linear_angular_compliance": 3}[action]
    steps = 120
    actions = np.round(rng.uniform(-1, 1, size=(steps, d)), 6)
    write_actions(tmp_path / "actions.csv", actions)
    preset = os.path.join(root, "assets", "tasks", ductile.TASKS[task])
    sets = []
    for s in extra + [f'task.action="{action}"']:
        sets += ["--set", s]
    goal = []
    if task == "WireShape-v0":  # the paper task's default goal, as a file for rollout
        run(exe, "goal", "--sine", "0.03,8,3.5", *sets, "--out", str(tmp_path / "goal.json"))
        goal = ["--goal", str(tmp_path / "goal.json")]
    run(exe, "rollout", "--actions", str(tmp_path / "actions.csv"), "--config", preset, *sets, *goal,
        "--out", str(tmp_path / "r"))
    header, rows = read_csv(tmp_path / "r" / "trajectory.csv")
    col = {h: i for i, h in enumerate(header)}
    config = dict(s.split("=", 1) for s in extra)
    env = ductile.make(task, action=action, config={k: float(v) for k, v in config.items()})
    env.reset(seed=0)  # what rollout starts from
    torque_scale = float(env.unwrapped._core.get("task.torque_scale"))
    n = sum(1 for h in header if h.startswith("kappa_"))
    assert len(rows) == steps
    # bit for bit from builds alike; a portable package against a -march=native executable
    # (the pip-installed wheel in CI) rounds differently, so there to 1e-6 of the scale
    eq = (lambda a, b: a == b) if same_build(exe) else (lambda a, b: abs(a - b) <= 1e-6 * max(1.0, abs(b)))
    for k, row in enumerate(rows):
        obs, reward, term, trunc, info = env.step(actions[k])
        assert eq(reward, row[col["reward"]]), k
        assert eq(info["distance"], row[col["L"]]), k
        assert eq(info["gripper_position"], row[col["gripper_position"]]), k
        for i in range(n):
            assert eq(obs[i], row[col[f"kappa_{i}"]]), (k, i)
        for j, c in enumerate(("F_x", "F_y", "F_z", "tau_x", "tau_y")):
            assert eq(obs[n + j], row[col[c]]), (k, c)
        assert eq(obs[n + 5] * torque_scale, row[col["tau_z"]]), k  # rollout writes tau_z in N m
        for j, c in enumerate(("action", "angular_action", "stiffness_action")[:d]):
            assert actions[k][j] == row[col[c]], (k, c)
        if d >= 2:
            assert eq(obs[n + 6], row[col["grip_angle"]]), k  # the grip's angle follows tau


def test_frames():
    env = ductile.make("WireShape-v0", render_mode="rgb_array", width=320, height=240)
    env.reset(seed=0)
    f0 = env.render()
    assert f0.shape == (240, 320, 3) and f0.dtype == np.uint8
    for _ in range(30):
        env.step(np.array([-1.0], np.float32))
    f1 = env.render()
    assert f1.std() > 10  # a drawing, not a blank image
    assert np.mean(f0 != f1) > 0.01  # the wire moved
    assert ductile.make("WireShape-v0").render() is None  # no render_mode: Gymnasium returns None


def test_contact_info_with_pins(root):
    env = ductile.make("WireShape-v0", config_file=os.path.join(root, "assets", "scenes", "three_pins.toml"))
    env.reset(seed=0)
    touched = False
    for _ in range(60):
        _, _, _, _, info = env.step(np.array([-1.0], dtype=np.float32))
        assert info["contact_forces"].shape == (3, 2) and info["contact_gaps"].shape == (3,)
        assert np.all(info["contact_gaps"] > 0)
        touched = touched or np.abs(info["contact_forces"]).max() > 1e-3
    assert touched
    free = ductile.make("WireShape-v0")
    free.reset(seed=0)
    assert "contact_forces" not in free.step(np.array([0.0], dtype=np.float32))[4]
    with pytest.raises(ValueError, match=r"scene.pins\[2\]"):
        ductile.make("WireShape-v0", config={"scene.pins": [0.05, -0.01, -0.002, 0.3]})


def test_bad_configuration():
    with pytest.raises(ValueError, match="wire.radius"):
        ductile.make("WireShape-v0", config={"wire.radius": -1.0})
    with pytest.raises(ductile.ConfigError, match="wire.nope"):
        ductile.make("WireShape-v0", config={"wire.nope": 1})
    with pytest.raises(ValueError, match="task.action"):
        ductile.make("WireShape-v0", action="sideways")
    with pytest.raises(ValueError, match="sim.dt"):
        ductile.make("WireShape-v0", config={"sim.dt": float("nan")})
    with pytest.raises(ValueError, match="task.mode"):
        ductile.make("WireShape-v0", config={"task.mode": 3})
    with pytest.raises(ValueError, match="unknown environment id"):
        ductile.make("WireShape-v9")
    with pytest.raises(ValueError, match="render_mode"):
        ductile.make("WireShape-v0", render_mode="human")
    with pytest.raises(ValueError, match="width, height"):
        ductile.make("WireShape-v0", render_mode="rgb_array", width=0)
    with pytest.raises(ValueError, match="no_such.toml"):
        ductile.make("WireShape-v0", config_file="/nonexistent/no_such.toml")
    with pytest.raises(ValueError, match="no_such.json"):
        ductile.make("WireShape-v0", goal="/nonexistent/no_such.json")


def test_a_file_of_every_section(exe, tmp_path):
    # `ductile config` prints the learning sections too: the environment takes such a file and
    # uses its wire keys, and refuses an override of a learning key
    text = run(exe, "config", "--set", "wire.radius=4e-4", "--set", "train.steps=7").stdout
    assert "[train]" in text and "[sac]" in text
    (tmp_path / "all.toml").write_text(text)
    env = ductile.make("WireShape-v0", config_file=str(tmp_path / "all.toml"))
    assert 'radius = 4e-04' in env.config_toml()
    with pytest.raises(ductile.ConfigError, match=r"train.steps: .*\[train\] section"):
        ductile.make("WireShape-v0", config={"train.steps": 5})


def test_bad_actions():
    env = ductile.make("WireShape-v0")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((1, 1)))
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan]))
    with pytest.raises(ValueError, match="outside the action space"):
        env.step(np.array([1.0001]))
    with pytest.raises(ValueError):
        env.step(np.array(["a"]))
    # nothing moved: the next valid step is the first
    env.step(np.array([0.0]))
    assert env.unwrapped._core.steps == 1
    with pytest.raises(TypeError):
        env.reset(seed=1.5)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"goall": [0]})
    with pytest.raises(ValueError, match="goal"):
        env.reset(options={"goal": [0.0, 1.0]})
    with pytest.raises(ValueError, match="goal"):
        env.reset(options={"goal": np.full(9, np.nan)})


def test_episode_end_needs_reset():
    env = ductile.make("WireShape-v0", config={"task.episode_steps": 3})
    env.reset(seed=0)
    results = [env.step(np.zeros(1)) for _ in range(3)]
    assert [r[3] for r in results] == [False, False, True]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))
    env.reset()
    env.step(np.zeros(1))


def test_blowup_terminates_with_penalty(root):
    # one Newton iteration per substep cannot follow a full-speed push (the goal file was made
    # with the defaults; the iteration limit does not change shapes, so the goal still fits)
    env = ductile.make("WireShape-v0", goal=os.path.join(root, "assets", "goals", "default.json"),
                       config={"sim.max_iterations": 1, "task.blowup_penalty": 77.0})
    env.reset(seed=0)
    for _ in range(200):
        obs, r, term, trunc, info = env.step(np.array([-1.0]))
        assert np.all(np.isfinite(obs))
        if term:
            assert info["blowup"] and r == -77.0 and info["blowup_kind"] != "none"
            break
    else:
        pytest.fail("no blow-up with one Newton iteration per substep")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0]))
