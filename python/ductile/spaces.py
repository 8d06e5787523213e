"""Action and observation spaces: Gymnasium's ``Box`` and ``Dict`` (``gymnasium.spaces``) when
Gymnasium is installed, else equivalent plain classes with the same attributes (``shape``,
``dtype``, ``low``, ``high``; ``spaces``) and methods (``sample``, ``contains``, ``seed``)."""

from __future__ import annotations

import numpy as np

try:  # Gymnasium is optional: Debian 12 does not package it
    import gymnasium as _gym

    HAVE_GYMNASIUM = True
except ImportError:  # pragma: no cover - depends on the machine
    _gym = None
    HAVE_GYMNASIUM = False


class PlainBox:
    """A box in R^n: what Gymnasium's ``Box`` offers, without Gymnasium."""

    def __init__(self, low, high, shape, dtype):
        self.dtype = np.dtype(dtype)
        self.shape = tuple(int(s) for s in shape)
        self.low = np.full(self.shape, low, dtype=self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype)
        self._np_random = None

    def seed(self, seed=None):
        self._np_random = np.random.default_rng(seed)
        return [seed]

    @property
    def np_random(self):
        if self._np_random is None:
            self.seed()
        return self._np_random

    def is_bounded(self, manner="both"):
        below = bool(np.all(np.isfinite(self.low)))
        above = bool(np.all(np.isfinite(self.high)))
        return {"both": below and above, "below": below, "above": above}[manner]

    def sample(self):
        """Uniform in a bounded box; normal where a side is unbounded (as Gymnasium samples)."""
        out = np.empty(self.shape, dtype=np.float64)
        lo, hi = self.low.astype(np.float64), self.high.astype(np.float64)
        both = np.isfinite(lo) & np.isfinite(hi)
        out[both] = self.np_random.uniform(lo[both], hi[both])
        out[~both] = self.np_random.normal(size=int(np.count_nonzero(~both)))
        return out.astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (
            x.shape == self.shape
            and bool(np.all(np.isfinite(x)) or not self.is_bounded())
            and bool(np.all(x >= self.low))
            and bool(np.all(x <= self.high))
        )

    __contains__ = contains

    def __eq__(self, other):
        return (
            isinstance(other, PlainBox)
            and self.shape == other.shape
            and self.dtype == other.dtype
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def box(low, high, shape, dtype):
    """Gymnasium's Box when available, else PlainBox."""
    if HAVE_GYMNASIUM:
        return _gym.spaces.Box(low=low, high=high, shape=tuple(shape), dtype=dtype)
    return PlainBox(low, high, shape, dtype)


class PlainDict:
    """A dict of spaces: what Gymnasium's ``Dict`` offers for sampling and checks, without Gymnasium."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)
        self.shape = None
        self.dtype = None

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def items(self):
        return self.spaces.items()

    def seed(self, seed=None):
        return [s.seed(None if seed is None else seed + i) for i, s in enumerate(self.spaces.values())]

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(s.contains(x[k]) for k, s in self.spaces.items())

    __contains__ = contains

    def __eq__(self, other):
        return isinstance(other, PlainDict) and self.spaces == other.spaces

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k!r}: {s}" for k, s in self.spaces.items()) + ")"


def dict_space(spaces):
    """Gymnasium's Dict when available (it sorts the keys), else PlainDict."""
    if HAVE_GYMNASIUM:
        return _gym.spaces.Dict(dict(spaces))
    return PlainDict(spaces)
