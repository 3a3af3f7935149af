"""Gymnasium-style spaces built from the server's EnvSpec (BoxSpace messages).

When the ``gymnasium`` package is importable, :func:`box_from_proto` returns a real
``gymnasium.spaces.Box`` (so Gymnasium's wrappers and env checker accept it); otherwise it
returns :class:`Box`, which has the same interface for what atom_gym needs: ``shape``,
``dtype``, ``low``, ``high``, ``contains()``, ``sample()``, ``seed()``, ``np_random``,
``is_bounded()``. Sampling follows Gymnasium's rule: uniform on bounded dimensions, a normal
distribution on unbounded ones and shifted exponentials on half-bounded ones.
"""

import numpy as np

from atom_gym import _proto

try:
    import gymnasium as _gymnasium
    from gymnasium import spaces as _gym_spaces
except ImportError:
    _gymnasium = None
    _gym_spaces = None

GYMNASIUM_AVAILABLE = _gymnasium is not None

_DTYPES = {
    _proto.env_pb2.DTYPE_FLOAT32: np.float32,
    _proto.env_pb2.DTYPE_FLOAT64: np.float64,
}


class Box:
    """A box in R^n: arrays of ``shape`` and ``dtype`` with element-wise bounds.

    Args:
        low, high: bounds, scalars or arrays of ``shape`` (``-inf`` / ``inf`` = unbounded).
        shape: tuple of ints; inferred from low/high when omitted.
        dtype: a NumPy floating dtype.
        seed: seed of :attr:`np_random` (int, None or a numpy Generator).
    """

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if not np.issubdtype(self.dtype, np.floating):
            raise TypeError(f"Box: dtype must be floating, got {self.dtype}")
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.shape = tuple(int(d) for d in shape)
        if any(d < 0 for d in self.shape):
            raise ValueError(f"Box: negative dimension in shape {self.shape}")
        low = np.broadcast_to(np.asarray(low, dtype=np.float64), self.shape)
        high = np.broadcast_to(np.asarray(high, dtype=np.float64), self.shape)
        if np.isnan(low).any() or np.isnan(high).any():
            raise ValueError("Box: NaN bounds")
        if (low > high).any():
            raise ValueError("Box: low > high")
        self.low = low.astype(self.dtype)
        self.high = high.astype(self.dtype)
        self.low.setflags(write=False)
        self.high.setflags(write=False)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        """The space's numpy Generator (created unseeded on first use)."""
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        """Seeds :attr:`np_random`; returns ``[seed]`` like Gymnasium."""
        if isinstance(seed, np.random.Generator):
            self._np_random = seed
            return [None]
        if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed: expected a non-negative int or None, got {seed!r}")
        seed_seq = np.random.SeedSequence(seed)
        self._np_random = np.random.Generator(np.random.PCG64(seed_seq))
        return [seed_seq.entropy if seed is None else int(seed)]

    def is_bounded(self, manner="both"):
        below = bool(np.all(np.isfinite(self.low)))
        above = bool(np.all(np.isfinite(self.high)))
        if manner == "both":
            return below and above
        if manner == "below":
            return below
        if manner == "above":
            return above
        raise ValueError(f"manner: 'both', 'below' or 'above', got {manner!r}")

    def sample(self, mask=None):
        """A random element (seeded by :meth:`seed`), of ``dtype``, within the bounds."""
        if mask is not None:
            raise ValueError("Box.sample: masks are not supported")
        rng = self.np_random
        low = self.low.astype(np.float64)
        high = self.high.astype(np.float64)
        lo_ok, hi_ok = np.isfinite(low), np.isfinite(high)
        out = np.empty(self.shape, dtype=np.float64)
        both = lo_ok & hi_ok
        out[both] = rng.uniform(low[both], high[both])
        neither = ~lo_ok & ~hi_ok
        out[neither] = rng.normal(size=int(neither.sum()))
        lower = lo_ok & ~hi_ok
        out[lower] = low[lower] + rng.exponential(size=int(lower.sum()))
        upper = ~lo_ok & hi_ok
        out[upper] = high[upper] - rng.exponential(size=int(upper.sum()))
        # Rounding to a narrower dtype must not leave the box.
        return np.clip(out.astype(self.dtype), self.low, self.high)

    def contains(self, x):
        """True if x has this shape, a dtype that casts safely to ``dtype``, and lies within."""
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self.shape
                    and np.all(x >= self.low) and np.all(x <= self.high))

    def __contains__(self, x):
        return self.contains(x)

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def box_from_proto(proto, what="space", seed=None):
    """A Box (gymnasium's when available) from an atom.v1.BoxSpace; ValueError if malformed."""
    shape = tuple(int(d) for d in proto.shape)
    if not shape or any(d < 0 for d in shape):
        raise ValueError(f"{what}.shape: invalid {shape}")
    dtype = _DTYPES.get(proto.dtype)
    if dtype is None:
        raise ValueError(f"{what}.dtype: unsupported {proto.dtype}")
    size = int(np.prod(shape))
    if len(proto.low) != size or len(proto.high) != size:
        raise ValueError(f"{what}: low/high have {len(proto.low)}/{len(proto.high)} entries, "
                         f"expected {size}")
    low = np.asarray(proto.low, dtype=np.float64).reshape(shape).astype(dtype)
    high = np.asarray(proto.high, dtype=np.float64).reshape(shape).astype(dtype)
    if GYMNASIUM_AVAILABLE:
        return _gym_spaces.Box(low=low, high=high, shape=shape, dtype=dtype, seed=seed)
    return Box(low, high, shape=shape, dtype=dtype, seed=seed)
