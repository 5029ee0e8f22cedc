"""Each seed's random streams (`rl.svic.streams`): its own, whatever the batch, read a
block at a time."""

import numpy as np

from rl.svic.streams import BLOCK, Draws, seed_streams


def test_a_seed_s_streams_are_its_own_and_independent():
    learning, greedy, exploration, replay = seed_streams(5)
    again = seed_streams(5)
    assert (learning, greedy) == again[:2] and learning != greedy
    assert isinstance(learning, int) and isinstance(greedy, int)
    np.testing.assert_array_equal(exploration.random(4), again[2].random(4))
    assert not np.array_equal(seed_streams(5)[2].random(4), seed_streams(5)[3].random(4))
    assert seed_streams(6)[:2] != (learning, greedy)


def test_draws_consume_only_the_streams_asked_for():
    draws = Draws([np.random.default_rng(s) for s in (1, 2)], 2)
    blocks = [np.random.default_rng(s).random((BLOCK, 2)) for s in (1, 2)]
    first = draws.take(np.array([True, False]))
    np.testing.assert_array_equal(first[0], blocks[0][0])
    np.testing.assert_array_equal(draws.cursor, [1, BLOCK])
    second = draws.take(np.array([True, True]))
    np.testing.assert_array_equal(second, [blocks[0][1], blocks[1][0]])
    np.testing.assert_array_equal(draws.cursor, [2, 1])


def test_draws_fetch_the_next_block_when_one_is_spent():
    generator = np.random.default_rng(3)
    expected = np.random.default_rng(3).random((2 * BLOCK, 1))
    draws = Draws([generator], 1)
    rows = [draws.take(np.array([True]))[0] for _ in range(BLOCK + 3)]
    np.testing.assert_array_equal(np.array(rows), expected[:BLOCK + 3])
