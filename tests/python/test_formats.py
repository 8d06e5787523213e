"""A checkpoint read with Python's standard library from docs/formats.md alone: the layout, the
tensor table, the checksum, and the documented actor evaluated by hand against the C++ policy.
Nothing here imports ductile's readers, so a format change the docs do not follow fails."""

import json
import os
import struct

import pytest

from conftest import run

FNV_BASIS = 14695981039346656037  # FNV-1a 64, as docs/formats.md states it
FNV_PRIME = 1099511628211
DTYPES = {"F32": ("<f", 4), "F64": ("<d", 8), "U8": ("<B", 1)}


def fnv1a(data, h=FNV_BASIS):
    for b in data:
        h = ((h ^ b) * FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return h


def read_documented(path):
    raw = open(path, "rb").read()
    n = struct.unpack("<Q", raw[:8])[0]
    header_bytes = raw[8:8 + n]
    header = json.loads(header_bytes)
    meta = header.pop("__metadata__")
    assert (n + 8) % 8 == 0, "the data section starts on a multiple of 8"
    assert meta["format"] == "ductile-checkpoint" and meta["version"] == "2"
    # the checksum: FNV-1a 64 of the file with its 16 digits read as '0'
    key = b'"checksum":"'
    assert header_bytes.count(key) == 1
    at = 8 + header_bytes.index(key) + len(key)
    assert raw[at:at + 16].decode() == meta["checksum"]
    zeroed = raw[:at] + b"0" * 16 + raw[at + 16:]
    assert format(fnv1a(zeroed), "016x") == meta["checksum"]
    # the tensor table: byte ranges that tile the data section
    data = raw[8 + n:]
    ranges, tensors = [], {}
    for name, t in header.items():
        assert set(t) == {"dtype", "shape", "data_offsets"}
        fmt, size = DTYPES[t["dtype"]]
        count = 1
        for d in t["shape"]:
            count *= d
        b, e = t["data_offsets"]
        assert e - b == count * size
        ranges.append((b, e))
        tensors[name] = (t["shape"], list(struct.unpack("<" + fmt[1] * count, data[b:e])))
    ranges.sort()
    assert ranges[0][0] == 0 and ranges[-1][1] == len(data)
    assert all(a[1] == b[0] for a, b in zip(ranges, ranges[1:]))
    return raw, meta, tensors


def actor(tensors, obs):
    """docs/formats.md: tanh(relu(relu(s W0 + b0) W1 + b1) W2 + b2), W stored [in, out] row-major."""
    x = list(obs)
    for layer in range(3):
        (rows, cols), w = tensors[f"actor.{layer}.weight"]
        _, b = tensors[f"actor.{layer}.bias"]
        assert rows == len(x)
        y = [b[j] + sum(x[i] * w[i * cols + j] for i in range(rows)) for j in range(cols)]
        x = [max(v, 0.0) for v in y] if layer < 2 else y
    import math

    return [math.tanh(v) for v in x]


@pytest.fixture(scope="module")
def run_dir(exe, tmp_path_factory):
    d = tmp_path_factory.mktemp("formats") / "run"
    run(exe, "train", "--algo", "td3", "--env", "pendulum", "--steps", "150", "--set", "td3.hidden1=5",
        "--set", "td3.hidden2=4", "--set", "td3.min_steps_learn=50", "--set", "train.eval_interval=150",
        "--set", "train.eval_episodes=1", "--out", str(d))
    return d


@pytest.mark.parametrize("name", ["final.safetensors", "latest.safetensors"])
def test_a_checkpoint_read_from_the_documentation(run_dir, name):
    _, meta, tensors = read_documented(os.path.join(run_dir, name))
    assert meta["algo"] == "td3" and meta["env"] == "pendulum"
    assert int(meta["obs_dim"]) == 3 and int(meta["act_dim"]) == 1
    assert tensors["actor.0.weight"][0] == [3, 5]  # [in, out]
    assert tensors["actor.2.weight"][0] == [4, 1]


def test_the_documented_actor_is_the_policy(run_dir):
    ductile = pytest.importorskip("ductile")
    path = os.path.join(run_dir, "final.safetensors")
    _, _, tensors = read_documented(path)
    policy = ductile.load_checkpoint(path).policy
    for obs in ([0.3, -0.8, 1.5], [1.0, 0.0, -7.0], [-0.2, 0.9, 0.1]):
        assert policy(obs)[0] == pytest.approx(actor(tensors, obs)[0], rel=1e-5, abs=1e-6)


def test_an_edit_anywhere_breaks_the_checksum(run_dir, exe, tmp_path):
    raw, meta, _ = read_documented(os.path.join(run_dir, "final.safetensors"))
    n = struct.unpack("<Q", raw[:8])[0]
    for at in (8 + raw[8:8 + n].index(b'"step":"') + 8, len(raw) - 1):  # a header field, a weight
        edited = bytearray(raw)
        edited[at] ^= 0x01
        bad = tmp_path / f"edited_{at}.safetensors"
        bad.write_bytes(bytes(edited))
        p = run(exe, "eval", "--policy", str(bad), "--json", check=False)
        assert p.returncode == 2 and "checksum mismatch" in p.stderr, p.stderr
