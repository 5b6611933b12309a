"""The vehicles' generators: the blocks of standard normals the compiled step draws, and the resets'
scalar draws.

Each vehicle draws its sensor and current noise from its own ``numpy.random.Generator``, a block of
``NOISE_BLOCK`` rows at a time, and all the vehicles of a vector env run out on the same step: NumPy's
``standard_normal`` took 6.9 ms for 1024 blocks of 768 values here, every 256 steps, ~27 us a step on
average, a tenth of the step. numba's port of NumPy's ziggurat draws the same values from the same bit
generator (its state advanced alike; ``tests/test_noise.py`` checks the values and the state after every
kind of NumPy bit generator) in 2.0 ms (``python scripts/vector_step_parts.py``), and inside the
compiled step the refill runs on the stepping threads without the GIL.

:class:`Generators` is the task's list of generators: assigning one (a reset with a seed) writes its bit
generator's state address and function pointers into an int64 table (N, RNG_WIDTH) the compiled code
reads (:func:`draw_block`, the kernel's field ``rng``). The list holds the generators, so every address
in the table stays valid while the table is in use. The draw builds numba's own model of a NumPy bit
generator (``numba.np.random.generator_core``: the state pointer and the three function pointers, as
numba 0.68 defines them) over these addresses; ``tests/test_noise.py`` fails if a numba
release changes it.

A reset draws a few dozen scalars a vehicle (its mission, current, parameters); ``rng.uniform(a, b)`` cost
0.96 us a call here against 0.21 us for ``rng.random()`` (``python scripts/reset_rows.py``), most of it
argument handling. :func:`uniform` and :func:`choose` give the same values from the same draws
(``rng.random()``).
"""

from __future__ import annotations

import bisect
import ctypes
import math
from collections.abc import Iterable
from typing import Any

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.random.distributions import random_standard_normal

from buv_gym.envs.layout import NOISE_BLOCK


def uniform(rng: np.random.Generator, low: float, high: float) -> float:
    """``rng.uniform(low, high)`` of two scalars: the same value from the same draw (NumPy's
    ``low + (high - low) U`` with ``U = rng.random()``; ``tests/test_noise.py`` compares them) at a quarter of
    the call's cost, which the resets' dozens of scalar draws a vehicle pay."""
    lo, hi = float(low), float(high)
    span = hi - lo
    if not 0.0 <= span < math.inf:
        raise ValueError(f"a uniform draw needs finite bounds low <= high, got {low!r} and {high!r}")
    return lo + span * rng.random()


def choice_cdf(weights: Iterable[float]) -> list[float]:
    """The cumulative distribution ``rng.choice(n, p=w / w.sum())`` draws its index from (normalised as
    NumPy normalises it), for :func:`choose`."""
    w = np.asarray(list(weights), dtype=np.float64)
    cdf = np.cumsum(w / w.sum())
    cdf /= cdf[-1]
    return cdf.tolist()


def choose(rng: np.random.Generator, cdf: list[float]) -> int:
    """``rng.choice(len(cdf), p=...)`` of the weights of :func:`choice_cdf`: the same index from the same
    draw, without its checks of ``p`` (the caller's weights are checked once)."""
    return bisect.bisect_right(cdf, rng.random())


# per generator: the state's address, then next_uint64, next_uint32 and next_double (function pointers)
RNG_WIDTH = 4
_BIT_GENERATOR = types.NumPyRandomBitGeneratorType("bit_generator")


# NumPy's C interface of a bit generator: a capsule named "BitGenerator" holding a ``bitgen_t``, whose
# first four members are the state pointer and next_uint64, next_uint32, next_double
_capsule_pointer = ctypes.pythonapi.PyCapsule_GetPointer
_capsule_pointer.restype = ctypes.c_void_p
_capsule_pointer.argtypes = [ctypes.py_object, ctypes.c_char_p]


def _bit_generator_entries(rng: np.random.Generator) -> list[int]:
    """The table row of ``rng``: its bit generator's state address and three function pointers."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"a vehicle's generator must be a numpy.random.Generator, got {type(rng).__name__}")
    bitgen = _capsule_pointer(rng.bit_generator.capsule, b"BitGenerator")
    return [v or 0 for v in (ctypes.c_void_p * RNG_WIDTH).from_address(bitgen)]


class Generators(list):
    """A list of ``numpy.random.Generator``, one per vehicle, with the int64 table (N, RNG_WIDTH) of their
    bit generators that compiled code draws from; assigning an item rewrites its row of the table.

    Each vehicle needs a bit generator of its own: two vehicles on one would draw from the same state on
    two stepping threads at once (and not reproduce single envs), so a generator, or a bit generator,
    already another vehicle's is refused (ValueError naming both)."""

    def __init__(self, rngs: Iterable[np.random.Generator]) -> None:
        super().__init__(rngs)
        self.table = np.zeros((len(self), RNG_WIDTH), dtype=np.int64)
        self._owner: dict[int, int] = {}  # a bit generator's state address -> its vehicle
        for e, rng in enumerate(self):
            entries = _bit_generator_entries(rng)
            self._claim(entries[0], e)
            self.table[e] = entries

    def _claim(self, state: int, e: int) -> None:
        other = self._owner.get(state)
        if other is not None and other != e:
            raise ValueError(f"vehicles {other} and {e} would share one bit generator: each vehicle draws from its own")
        self._owner[state] = e

    def __setitem__(self, index: Any, value: Any) -> None:
        if isinstance(index, slice):
            raise TypeError("assign the vehicles' generators one at a time")
        e = range(len(self))[index]  # (IndexError out of range; a negative index counts from the end)
        if super().__getitem__(e) is value:  # (the single env assigns its generator at every reset)
            return
        entries = _bit_generator_entries(value)
        self._claim(entries[0], e)
        old = int(self.table[e, 0])
        if self._owner.get(old) == e and old != entries[0]:
            del self._owner[old]
        super().__setitem__(e, value)
        self.table[e] = entries

    def __reduce__(self) -> tuple[Any, ...]:
        # the addresses are rebuilt from the generators (a copy's bit generators live elsewhere)
        return (Generators, (list(self),))

    def _refuse(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("the vehicles' generators are one per vehicle: assign them by index")

    append = extend = insert = pop = remove = clear = __delitem__ = __iadd__ = __imul__ = _refuse  # type: ignore[assignment]


def _bit_generator_typing(typingctx: Any, state: Any, next_uint64: Any, next_uint32: Any, next_double: Any) -> Any:
    """numba's bit generator over a state address and its three function pointers (no Python object)."""
    sig = _BIT_GENERATOR(state, next_uint64, next_uint32, next_double)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        bg = cgutils.create_struct_proxy(_BIT_GENERATOR)(context, builder)
        bg.parent = context.get_constant_null(types.pyobject)
        bg.state_address = args[0]
        bg.state = args[0]
        bg.fnptr_next_uint64 = args[1]
        bg.fnptr_next_uint32 = args[2]
        bg.fnptr_next_double = args[3]
        bg.bit_generator = context.get_constant(types.uintp, 0)
        return bg._getvalue()

    return sig, codegen


_bit_generator: Any = intrinsic(_bit_generator_typing)


@njit(cache=True, nogil=True)
def draw_block(e: int, rng: np.ndarray, noise: np.ndarray, noise_idx: np.ndarray, cols: np.ndarray) -> None:
    """A new block of standard normals for vehicle ``e`` from its generator (row ``e`` of ``rng``): row by
    row, the columns ``cols`` in order (the values NumPy's ``standard_normal((NOISE_BLOCK, len(cols)))``
    gives); the other columns stay as they are. The block's next row is 0."""
    bg = _bit_generator(rng[e, 0], rng[e, 1], rng[e, 2], rng[e, 3])
    nc = cols.shape[0]
    for i in range(NOISE_BLOCK):
        for j in range(nc):
            noise[e, i, cols[j]] = random_standard_normal(bg)
    noise_idx[e] = 0


@njit(cache=True, nogil=True)
def draw_blocks(idx: np.ndarray, rng: np.ndarray, noise: np.ndarray, noise_idx: np.ndarray, cols: np.ndarray) -> None:
    """:func:`draw_block` of each vehicle of ``idx``, in order."""
    for e in idx:
        draw_block(e, rng, noise, noise_idx, cols)
