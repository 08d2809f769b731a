"""Generators made from seed sequences, for runs that must see the same random draws.

Every random draw in tsrrlca comes from a :class:`numpy.random.Generator` passed in; the runs
of one task (discrete, continuous, the demonstrator, the flat baseline) each take a generator
made afresh from the task's seed sequence, so that they all see the same sensor noise.
"""

from __future__ import annotations

import numpy as np


def fresh_generator(seed: np.random.SeedSequence) -> np.random.Generator:
    """A generator of ``seed`` as it was before any spawning: ``Generator.spawn`` (each run
    spawns its noise) advances the seed sequence the generator was made from, so a second
    ``default_rng(seed)`` would not give the same noise."""
    return np.random.default_rng(
        np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key, pool_size=seed.pool_size)
    )


def generator_pair(
    seed: int, spawn_key: tuple[int, ...]
) -> tuple[np.random.Generator, np.random.Generator]:
    """The two generators of the first two children of
    ``SeedSequence(seed, spawn_key=spawn_key)``, in spawn order (independent streams of one
    draw, e.g. a task and its sensor noise)."""
    first, second = np.random.SeedSequence(seed, spawn_key=spawn_key).spawn(2)
    return np.random.default_rng(first), np.random.default_rng(second)
