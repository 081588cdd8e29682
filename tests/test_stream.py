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


def numpy_streams(seed, runs):
    """The oracle: every run's PCG64 state from NumPy's own SeedSequence.spawn and PCG64."""
    rows = []
    for child in np.random.SeedSequence(seed).spawn(runs):
        pcg = np.random.PCG64(child).state["state"]
        rows.append([pcg["state"] % 2**64, pcg["state"] >> 64, pcg["inc"] % 2**64, pcg["inc"] >> 64])
    return np.array(rows, dtype=np.uint64)


# Seeds of one to seven 32-bit words: below, at and beyond the pool size of four words.
@pytest.mark.parametrize("seed", [0, 1, 5, 2**32 - 1, 2**32, 2**64 + 5, 2**96 + 1, 2**127, 2**128 + 3, 2**200 + 12345])
def test_seed_streams_equal_numpys_spawned_pcg64(seed):
    from rlbook.run import seed_streams

    got = seed_streams(seed, 37)
    assert got.dtype == np.uint64 and got.shape == (37, 4) and got.flags.c_contiguous
    np.testing.assert_array_equal(got, numpy_streams(seed, 37))


def test_seed_streams_give_the_generators_draws_and_do_not_depend_on_the_run_count():
    from rlbook.run import seed_streams

    streams = seed_streams(2024, 300)
    np.testing.assert_array_equal(streams[:7], seed_streams(2024, 7))
    for r in (0, 1, 299):
        stream = Stream(np.random.default_rng(0))
        stream.state = streams[r].copy()
        expected = np.random.default_rng(np.random.SeedSequence(2024).spawn(300)[r]).random(100)
        np.testing.assert_array_equal(draw(stream, 100), expected)
