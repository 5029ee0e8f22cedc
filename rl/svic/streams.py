"""Each seed's random streams: its simulator members' seeds and its own Generators, read a
block of draws at a time, so a seed's trials do not depend on the batch it runs in."""

import numpy as np

BLOCK = 256         # draws fetched from a seed's stream at a time


def seed_streams(seed):
    """A seed's independent streams: (learning member's seed, greedy member's seed,
    exploration Generator, replay Generator), from `numpy.random.SeedSequence(seed)`'s
    children."""
    children = [np.random.SeedSequence(seed, spawn_key=(i,)) for i in range(4)]
    return (int(children[0].generate_state(1)[0]), int(children[1].generate_state(1)[0]),
            np.random.default_rng(children[2]), np.random.default_rng(children[3]))


class Draws:
    """Uniform [0, 1) draws of B streams, `width` at a time, each fetched from its own
    Generator `BLOCK` rows at a time.

    Attributes:
      generators: the B Generators.
      draws: float64 (B, BLOCK, width), each stream's current block.
      cursor: int64 (B,), the next row of each block (BLOCK: spent).
    """

    STATE = ("draws", "cursor")     # what a checkpoint keeps, beside the generators

    def __init__(self, generators, width):
        self.generators = list(generators)
        self.draws = np.zeros((len(self.generators), BLOCK, width))
        self.cursor = np.full(len(self.generators), BLOCK, np.int64)

    def take(self, mask):
        """The next row (B, width) of each stream in `mask` (B,); the others' cursors
        stay (their rows are returned but not consumed)."""
        for b in np.flatnonzero(mask & (self.cursor >= BLOCK)):
            self.generators[b].random(out=self.draws[b])
            self.cursor[b] = 0
        row = self.draws[np.arange(len(self.generators)), np.minimum(self.cursor, BLOCK - 1)]
        self.cursor += mask
        return row
