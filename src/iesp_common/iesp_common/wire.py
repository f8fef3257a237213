"""What a receiver can tell about one wire from the sample indices it receives, ROS-free.

In the lockstep chain every topic carries one message per sample, k = 0, 1, 2, ... (the stamp
t_k / T), in order. ``SampleOrder`` keeps, per topic, the samples seen and the newest, and sorts
each arrival into: new (applied), a duplicate (a sample seen before), late (older than the newest,
never seen) and, for a new one, how many samples are missing before it (a gap: messages lost on the
way, malformed ones the DDS layer discarded, or never sent by a sender that skipped a sample).
The receivers turn these into their flags (``iesp_common.flags.WIRE_FLAGS``).
"""
from __future__ import annotations

from dataclasses import dataclass

from .flags import DUPLICATE, LATE


@dataclass(frozen=True)
class Arrival:
    verdict: str | None      # None: a new sample (apply it); DUPLICATE or LATE: drop it
    missing: int = 0         # new sample: samples of the topic missing just before it


class SampleOrder:
    """Per topic, the samples received so far. ``first``: the sample index a topic starts at (a
    topic whose first message is sample 3 misses 0, 1 and 2); None: the first message starts it."""

    def __init__(self, first: int | None = 0):
        self.first = first
        self.newest: dict = {}     # topic -> newest sample index
        self._seen: dict = {}      # topic -> set of the sample indices received

    def arrive(self, topic: str, k: int) -> Arrival:
        seen = self._seen.setdefault(topic, set())
        if k in seen:
            return Arrival(DUPLICATE)
        newest = self.newest.get(topic)
        seen.add(k)   # a late one too: it came (not missing), a second copy of it is a duplicate
        if newest is not None and k < newest:
            return Arrival(LATE)
        self.newest[topic] = k
        before = newest + 1 if newest is not None else (k if self.first is None else self.first)
        return Arrival(None, max(k - before, 0))

    def seen(self, topic: str, k: int) -> bool:
        return k in self._seen.get(topic, ())

    def missing(self, topic: str, last: int) -> list:
        """The samples ``first`` .. ``last`` of ``topic`` never received (first: 0 when None)."""
        seen = self._seen.get(topic, set())
        return [j for j in range(self.first or 0, last + 1) if j not in seen]

    def forget_below(self, k: int) -> None:
        """Forget the samples before k (a receiver that needs no older ones; duplicates of them are
        then seen as late)."""
        for topic, seen in self._seen.items():
            self._seen[topic] = {j for j in seen if j >= k}
