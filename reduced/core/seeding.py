"""Seeds for replica streams: one child SeedSequence per replica (private)."""

from dataclasses import dataclass

import numpy as np

from ._rng import seed_states


@dataclass(frozen=True)
class SeedInfo:
    """Where the replica streams came from: replica i used
    ``SeedSequence(entropy, spawn_key=spawn_key + (first_child + i,))``."""

    entropy: object
    spawn_key: tuple
    first_child: int

    def replica(self, i):
        """The SeedSequence of replica ``i``."""
        return np.random.SeedSequence(self.entropy, spawn_key=self.spawn_key + (self.first_child + i,))


def replica_states(rng, n_replicas):
    """(states (n_replicas, 4) uint64, SeedInfo) from ``rng``: None (fresh entropy), an
    int seed, a SeedSequence (spawned from, so repeated calls continue its stream) or a
    numpy Generator (its bit generator's SeedSequence is spawned from)."""
    if rng is None:
        ss = np.random.SeedSequence()
    elif isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        if rng < 0:
            raise ValueError(f"rng must be a non-negative int seed, got {rng!r}")
        ss = np.random.SeedSequence(int(rng))
    elif isinstance(rng, np.random.SeedSequence):
        ss = rng
    elif isinstance(rng, np.random.Generator):
        ss = getattr(rng.bit_generator, "seed_seq", None)
        if not isinstance(ss, np.random.SeedSequence):
            raise ValueError("rng: this Generator's bit generator has no SeedSequence")
    else:
        raise ValueError(f"rng must be None, an int, a SeedSequence or a Generator, got {rng!r}")
    first = ss.n_children_spawned
    children = ss.spawn(n_replicas)
    return seed_states(children), SeedInfo(ss.entropy, tuple(ss.spawn_key), first)
