"""examples/record_video.py writes an MP4 with imageio and ffmpeg (skipped without them, unless
DUCTILE_REQUIRE_VIDEO=1)."""

import os
import shutil
import subprocess
import sys

import pytest

from conftest import CHECKPOINTS, ROOT

if os.environ.get("DUCTILE_REQUIRE_VIDEO") != "1":
    pytest.importorskip("imageio", reason="imageio is not installed (Debian: python3-imageio)")
    if shutil.which("ffmpeg") is None:
        pytest.skip("ffmpeg is not installed", allow_module_level=True)


def frames_of(path):
    p = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                        "stream=nb_read_frames,width,height", "-of", "csv=p=0", path], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return [int(v) for v in p.stdout.strip().split(",")]


@pytest.mark.parametrize("policy", [False, True])
def test_record_video_writes_every_frame(tmp_path, policy):
    out = tmp_path / "v.mp4"
    args = [sys.executable, os.path.join(ROOT, "examples", "record_video.py"), str(out), "--steps", "12", "--size", "96x64"]
    if policy:
        args += ["--policy", os.path.join(CHECKPOINTS, "sac_250k_seed_100_best.safetensors"), "--goal-index", "3"]
    p = subprocess.run(args, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "13 frames of 96x64" in p.stdout
    assert frames_of(str(out)) == [96, 64, 13]
