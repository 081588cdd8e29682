"""The kernels' random stream: exactly NumPy's Generator.random(), and it hands its state back."""

import numpy as np
import pytest
from numba import njit

from rlbook.fast.core import Stream


@njit(cache=True)
def draw(stream, n):
    out = np.empty(n)
    for i in range(n):
        out[i] = stream.random()
    return out


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**63 + 7])
def test_compiled_stream_equals_generator(seed):
    expected = np.random.default_rng(seed).random(1000)
    stream = Stream(np.random.default_rng(seed))
    np.testing.assert_array_equal(draw(stream, 1000), expected)


def test_python_stream_equals_generator():
    expected = np.random.default_rng(3).random(50)
    stream = Stream(np.random.default_rng(3))
    assert [stream.random() for _ in range(50)] == expected.tolist()


def test_restore_continues_the_generator_where_the_kernel_stopped():
    reference = np.random.default_rng(9)
    first, rest = reference.random(10), reference.random(5)
    gen = np.random.default_rng(9)
    stream = Stream(gen)
    np.testing.assert_array_equal(draw(stream, 10), first)
    assert stream.restore() is gen
    np.testing.assert_array_equal(gen.random(5), rest)


def test_spawned_seed_sequences_work():
    children = np.random.SeedSequence(4).spawn(3)
    for child in children:
        expected = np.random.default_rng(child).random(20)
        np.testing.assert_array_equal(draw(Stream(np.random.default_rng(child)), 20), expected)


def test_other_bit_generators_are_refused():
    with pytest.raises(TypeError, match="PCG64"):
        Stream(np.random.Generator(np.random.MT19937(0)))
