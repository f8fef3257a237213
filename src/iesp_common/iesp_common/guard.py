"""Which publisher of a command topic a receiver applies: the publisher guard (issue 21 item 5), ROS-free.

A receiver of ``/driver/command``, ``/esp/command`` or ``/abs/actuators`` applies the messages of
one publisher only: a publisher (a DDS writer, known by its GID) of the node that
``iesp_common.graph.TOPICS`` names as the topic's publisher. A publisher of any other node while
that one is there (a second process forging commands, "a rogue publisher") is *foreign*: its
messages are refused, and the receiver raises the security alarm ``foreign_publisher:<topic>``
(``iesp_common.flags.foreign_publisher``).

The decision for each message (``PublisherGuard.offer``), from the message's publisher GID and the
publishers the graph shows on the topic (``lookup()``: (gid, node) pairs, node = (name,
namespace), what rclpy's ``get_publishers_info_by_topic`` gives):

* a trusted publisher: applied; a foreign one: refused;
* a publisher the graph does not show yet (discovery lag): *undecided*: its messages are held in
  order and it is asked about again (``poll``, every ``RETRY_S``) until its node is known, at
  most ``UNDECIDED_S`` (then foreign: a DDS writer that is no ROS node of this graph). Nothing of
  an unknown publisher is ever applied;
* a publisher of the expected node: trusted when no trusted publisher is in the graph any more
  (the first one, or a node restarted after its old publisher left the graph, issue 21 item 3),
  or when every trusted one still in the graph has sent nothing for ``REJOIN_SILENCE_S`` (a node
  killed and restarted at once: a SIGKILLed participant stays in the DDS graph for its lease,
  about 20 s with Fast DDS's defaults); the old one is then *retired* (a later message of it is
  refused, without an alarm); foreign while a trusted one of the graph is sending (two writers
  with one name);
* a publisher of another node: foreign when the expected node has a publisher in the graph or
  one is trusted; else (nothing trusted, it is the topic's only publisher: an external
  controller, a test probe, the replay tool) trusted once it has been alone for ``SOLE_WAIT_S``
  (its messages held until then): a forged message that comes first and alone, before the real
  publisher is discovered, must not win (a race found in CI).

``offer`` and ``poll`` return the messages to apply now, in order; ``alarms`` collects the topic's
alarm names raised since the last ``take_alarms``. Time is the caller's (monotonic seconds).
"""
from __future__ import annotations

from collections.abc import Callable, Iterable

from .flags import foreign_publisher

#: the topics whose receivers guard their publisher (the brake path and the driver's controls)
GUARDED_TOPICS = ("/driver/command", "/esp/command", "/abs/actuators")
#: s a sole publisher of another node than the expected one is held before it is trusted
SOLE_WAIT_S = 2.0
#: s a publisher whose node the graph does not show is held before it is taken for foreign
UNDECIDED_S = 5.0
#: s a trusted publisher still in the graph must have been silent for a new one of its node to take over
REJOIN_SILENCE_S = 1.0
#: s between two looks at the graph while a publisher is undecided or waiting alone
RETRY_S = 0.002

TRUSTED, FOREIGN, UNDECIDED, RETIRED = "trusted", "foreign", "undecided", "retired"


class PublisherGuard:
    """The publisher guard of one topic's receiver.

    ``expected``: (node name, namespace) of the topic's publisher; ``lookup()``: the topic's
    publishers in the graph now, as (gid, (node name, namespace)) pairs (gid: bytes)."""

    def __init__(self, topic: str, expected: tuple, lookup: Callable[[], Iterable]):
        self.topic, self.expected, self.lookup = topic, tuple(expected), lookup
        self.state: dict = {}       # gid -> TRUSTED / FOREIGN / UNDECIDED
        self.nodes: dict = {}       # gid -> its node, once known
        self._held: dict = {}       # gid -> [message, ...] held while undecided, in order
        self._since: dict = {}      # gid -> when first held (undecided / waiting alone)
        self._alone: dict = {}      # gid -> since when it has been the topic's only publisher
        self._last: dict = {}       # gid -> when its last message came (trusted publishers)
        self.refused = 0            # messages refused (foreign publishers)
        self.retired_refused = 0    # messages refused from a retired publisher (a node's old one)
        self.alarms: list = []      # alarm names not yet taken
        self.first_alarm = None     # time of the first alarm

    # -- decisions -----------------------------------------------------------------------------
    def offer(self, gid: bytes, message, now: float) -> list:
        """The messages to apply now (in order) after ``message`` from ``gid`` came in."""
        state = self.state.get(gid)
        if state == TRUSTED:
            self._last[gid] = now
            return [message]
        if state == FOREIGN:
            self._refuse(1, now)
            return []
        if state == RETIRED:
            self.retired_refused += 1
            return []
        self._held.setdefault(gid, []).append(message)
        self._since.setdefault(gid, now)
        self.state[gid] = UNDECIDED
        return self._decide(gid, now, dict(self.lookup()))

    def poll(self, now: float) -> list:
        """Ask the graph again about every undecided publisher; the messages to apply now."""
        if not self.undecided():
            return []
        graph = dict(self.lookup())
        out = []
        for gid in list(self.undecided()):
            out += self._decide(gid, now, graph)
        return out

    def undecided(self) -> list:
        return [g for g, s in self.state.items() if s == UNDECIDED]

    def _decide(self, gid, now, graph: dict) -> list:
        node = graph.get(gid, self.nodes.get(gid))
        if node is None:
            if now - self._since[gid] >= UNDECIDED_S:
                return self._foreign(gid, now)
            return []
        self.nodes[gid] = node
        trusted_there = [g for g, s in self.state.items() if s == TRUSTED and g in graph]
        if node == self.expected:
            if any(now - self._last.get(g, now) < REJOIN_SILENCE_S for g in trusted_there):
                return self._foreign(gid, now)      # a second writer of the node while its first one sends
            for g in trusted_there:                 # silent (its process gone, its lease not yet over)
                self.state[g] = RETIRED
            return self._trust(gid, now)
        if any(s == TRUSTED for s in self.state.values()) or self.expected in graph.values():
            return self._foreign(gid, now)
        others = [g for g in graph if g != gid and self.state.get(g) != FOREIGN]
        if others:      # not alone: wait for the others to be told apart (or the expected one)
            self._alone.pop(gid, None)
            return self._foreign(gid, now) if now - self._since[gid] >= UNDECIDED_S else []
        alone = self._alone.setdefault(gid, now)
        return self._trust(gid, now) if now - alone >= SOLE_WAIT_S else []

    def _trust(self, gid, now) -> list:
        self.state[gid] = TRUSTED
        self._last[gid] = now
        self._since.pop(gid, None)
        self._alone.pop(gid, None)
        return self._held.pop(gid, [])

    def _foreign(self, gid, now) -> list:
        self.state[gid] = FOREIGN
        self._since.pop(gid, None)
        self._alone.pop(gid, None)
        self._refuse(len(self._held.pop(gid, [])), now)
        # the trusted publishers' held messages are never behind a foreign one's
        return []

    def _refuse(self, n: int, now: float) -> None:
        if n <= 0:
            return
        self.refused += n
        name = foreign_publisher(self.topic)
        if name not in self.alarms:
            self.alarms.append(name)
        if self.first_alarm is None:
            self.first_alarm = now

    # -- reporting -----------------------------------------------------------------------------
    def take_alarms(self) -> list:
        """The alarm names raised since the last call (each once)."""
        out, self.alarms = self.alarms, []
        return out

    def publisher_count(self) -> int:
        """Publishers of the topic in the graph that are not known to be foreign."""
        return sum(1 for g in dict(self.lookup()) if self.state.get(g) != FOREIGN)

    def describe(self, gid) -> str:
        node = self.nodes.get(gid)
        who = "an unknown DDS writer" if node is None else f"node {node[1].rstrip('/')}/{node[0]}"
        return f"{self.topic}: publisher {bytes(gid).hex()} ({who})"
