"""The PyTorch examples run (skipped with a message when python3-torch is not installed)."""

import glob
import os
import subprocess
import sys

import pytest

from conftest import CHECKPOINTS, EXE, ROOT

torch = pytest.importorskip("torch", reason="PyTorch is not installed (Debian package python3-torch): examples skipped")

EXAMPLES = os.path.join(ROOT, "examples")


def test_checkpoint_to_torch_matches_eval():
    ck = sorted(glob.glob(os.path.join(CHECKPOINTS, "sac_*.safetensors")))[0]
    goal = os.path.join(ROOT, "assets", "goals", "test", "goal_0003.json")
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, "checkpoint_to_torch.py"), ck, "--goal", goal,
                        "--ductile", EXE], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "250 steps" in p.stdout and "within 1e-06" in p.stdout


def test_checkpoint_to_torch_fails_a_wrong_mapping(monkeypatch):
    """The check can fail: the actor loaded without the transpose of one square layer."""
    sys.path.insert(0, EXAMPLES)
    try:
        import checkpoint_to_torch as ex
    finally:
        sys.path.remove(EXAMPLES)
    import ductile

    ck = ductile.load_checkpoint(sorted(glob.glob(os.path.join(CHECKPOINTS, "sac_*.safetensors")))[0])
    good = ex.Actor.from_checkpoint(ck).double()
    bad = ex.Actor.from_checkpoint(ck).double()
    with torch.no_grad():
        bad.layers[1].weight.copy_(bad.layers[1].weight.T.clone())
    obs = torch.randn(16, good.layers[0].in_features, dtype=torch.float64) * 0.1
    want = torch.from_numpy(ck.policy(obs.float().numpy()).astype("float64"))
    assert torch.max(torch.abs(good(obs) - want)) < 1e-5
    assert torch.max(torch.abs(bad(obs) - want)) > 1e-3


def test_sac_trains_briefly(tmp_path):
    sys.path.insert(0, EXAMPLES)
    try:
        import sac_continuous
    finally:
        sys.path.remove(EXAMPLES)
    rows = sac_continuous.main(["--env-id", "WireShapeGoal-v0", "--total-timesteps", "600", "--learning-starts",
                                "300", "--eval-every", "600", "--eval-episodes", "1", "--batch-size", "32",
                                "--hidden", "32", "--out", str(tmp_path)])
    assert len(rows) == 1 and rows[0]["env_steps"] == 600
    assert rows[0]["alpha"] < 1.0  # the temperature was updated
    assert (tmp_path / "progress.csv").read_text().startswith("env_steps,")


def test_checkpoint_to_torch_applies_observation_normalisation(tmp_path):
    """A run with train.normalize_obs: the example reads obs_norm.* and matches eval's actions."""
    run_dir = tmp_path / "run"
    p = subprocess.run([EXE, "train", "--algo", "td3", "--env", "wire", "--steps", "60", "--config",
                        os.path.join(ROOT, "assets", "tasks", "goal_conditioned.toml"), "--set", "train.normalize_obs=true",
                        "--set", "td3.min_steps_learn=30", "--set", "td3.hidden1=32", "--set", "td3.hidden2=32",
                        "--set", "train.eval_interval=60", "--set", "train.eval_episodes=1", "--out", str(run_dir)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    import ductile

    ck = ductile.load_checkpoint(str(run_dir / "final.safetensors"))
    assert "obs_norm.mean" in ck.tensors and float(ck.tensors["obs_norm.count"][0]) == 60.0
    goal = os.path.join(ROOT, "assets", "goals", "test", "goal_0003.json")
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, "checkpoint_to_torch.py"), str(run_dir / "final.safetensors"),
                        "--goal", goal, "--ductile", EXE], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "within 1e-06" in p.stdout
