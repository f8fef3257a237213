"""The publisher guard's decisions (issue 21 item 5; iesp_common.guard), with a fake graph and clock."""
from iesp_common import flags
from iesp_common.guard import REJOIN_SILENCE_S, RETRY_S, SOLE_WAIT_S, UNDECIDED_S, PublisherGuard

CTRL, ROGUE, NEW = b"c" * 16, b"r" * 16, b"n" * 16
EXPECTED = ("controller", "/")
ALARM = "foreign_publisher:/esp/command"


class FakeGraph:
    def __init__(self, **pubs):
        self.pubs = {}   # gid -> node

    def __call__(self):
        return list(self.pubs.items())


def guard_with(*pubs):
    graph = FakeGraph()
    graph.pubs.update(pubs)
    return PublisherGuard("/esp/command", EXPECTED, graph), graph


def test_the_expected_publisher_is_applied_and_a_second_node_refused_with_an_alarm():
    g, graph = guard_with((CTRL, EXPECTED), (ROGUE, ("rogue", "/")))
    assert g.offer(CTRL, "c0", 0.0) == ["c0"]
    assert g.offer(ROGUE, "r0", 0.001) == [] and g.refused == 1
    assert g.offer(CTRL, "c1", 0.005) == ["c1"]
    assert g.offer(ROGUE, "r1", 0.006) == [] and g.refused == 2
    assert g.take_alarms() == [ALARM] and g.take_alarms() == []   # once per take, not per message
    assert g.offer(ROGUE, "r2", 0.011) == [] and g.take_alarms() == [ALARM]
    assert g.first_alarm == 0.001 and g.publisher_count() == 1


def test_a_forged_message_that_comes_first_is_refused_when_the_expected_node_is_in_the_graph():
    g, graph = guard_with((CTRL, EXPECTED), (ROGUE, ("rogue", "/")))
    assert g.offer(ROGUE, "r0", 0.0) == [] and g.take_alarms() == [ALARM]
    assert g.offer(CTRL, "c0", 0.001) == ["c0"]


def test_an_unknown_publisher_is_held_in_order_until_its_node_is_known_then_applied():
    g, graph = guard_with()
    assert g.offer(CTRL, "c0", 0.0) == [] and g.offer(CTRL, "c1", 0.005) == []   # not in the graph yet
    assert g.poll(0.007) == [] and g.undecided() == [CTRL]
    graph.pubs[CTRL] = EXPECTED
    assert g.poll(0.009) == ["c0", "c1"] and g.undecided() == []
    assert g.offer(CTRL, "c2", 0.010) == ["c2"] and g.refused == 0


def test_an_unknown_publisher_held_while_nothing_is_trusted_is_refused_once_known_as_foreign():
    g, graph = guard_with()
    assert g.offer(ROGUE, "r0", 0.0) == []                  # unknown: never applied
    graph.pubs[CTRL] = EXPECTED
    assert g.offer(CTRL, "c0", 0.002) == ["c0"]
    graph.pubs[ROGUE] = ("rogue", "/")
    assert g.poll(0.004) == [] and g.refused == 1 and g.take_alarms() == [ALARM]


def test_a_publisher_that_never_shows_in_the_graph_is_foreign_after_the_undecided_limit():
    g, graph = guard_with((CTRL, EXPECTED))
    g.offer(CTRL, "c0", 0.0)
    assert g.offer(ROGUE, "r0", 0.0) == []
    assert g.poll(UNDECIDED_S - RETRY_S) == [] and g.refused == 0
    assert g.poll(UNDECIDED_S) == [] and g.refused == 1 and g.take_alarms() == [ALARM]


def test_a_sole_publisher_of_another_node_is_trusted_after_the_sole_wait_only():
    g, graph = guard_with((ROGUE, ("probe", "/")))
    assert g.offer(ROGUE, "p0", 0.0) == []
    assert g.poll(SOLE_WAIT_S - RETRY_S) == []
    assert g.poll(SOLE_WAIT_S) == ["p0"] and g.offer(ROGUE, "p1", SOLE_WAIT_S + 0.005) == ["p1"]
    assert g.refused == 0 and g.take_alarms() == []


def test_a_sole_forged_message_before_the_real_publisher_is_discovered_does_not_win():
    """The CI race: the rogue's message came first and alone; the real driver was discovered later."""
    g, graph = guard_with((ROGUE, ("rogue", "/")))
    assert g.offer(ROGUE, "r0", 0.0) == []
    assert g.poll(0.010) == []
    graph.pubs[CTRL] = EXPECTED            # discovered within the sole wait
    assert g.poll(0.012) == [] and g.refused == 1 and g.take_alarms() == [ALARM]
    assert g.offer(CTRL, "c0", 0.013) == ["c0"]


def test_a_restarted_node_is_trusted_once_its_old_publisher_has_left_the_graph():
    g, graph = guard_with((CTRL, EXPECTED))
    assert g.offer(CTRL, "c0", 0.0) == ["c0"] and g.offer(CTRL, "c1", 0.995) == ["c1"]
    graph.pubs[NEW] = EXPECTED             # same node name while the old publisher is still there, sending
    assert g.offer(NEW, "n0", 1.0) == [] and g.take_alarms() == [ALARM]
    assert g.offer(CTRL, "c2", 1.005) == ["c2"]
    g2, graph2 = guard_with((CTRL, EXPECTED))
    g2.offer(CTRL, "c0", 0.0)
    del graph2.pubs[CTRL]                  # killed: its lease ran out
    graph2.pubs[NEW] = EXPECTED
    assert g2.offer(NEW, "n0", 30.0) == ["n0"] and g2.take_alarms() == [] and g2.refused == 0


def test_another_node_after_the_expected_one_has_left_is_still_foreign():
    g, graph = guard_with((CTRL, EXPECTED))
    g.offer(CTRL, "c0", 0.0)
    del graph.pubs[CTRL]
    graph.pubs[ROGUE] = ("rogue", "/")
    assert g.offer(ROGUE, "r0", 1.0) == [] and g.refused == 1


def test_the_namespace_is_part_of_the_node():
    g, graph = guard_with((CTRL, EXPECTED), (ROGUE, ("controller", "/car2")))
    assert g.offer(CTRL, "c0", 0.0) == ["c0"] and g.offer(ROGUE, "r0", 0.001) == [] and g.refused == 1


def test_the_alarm_is_a_security_alarm_flag_of_any_source_and_makes_the_run_exit_4():
    c = flags.FlagCollector()
    for source in ("controller", "abs", "plant"):
        c.ecu_flags(source, 0.005, [flags.foreign_publisher("/esp/command"), "low_speed"])
    c.raise_flag("run", flags.foreign_publisher("/abs/actuators"), flags.SECURITY_ALARM, 0.01)
    records = c.records()
    assert [(r["source"], r["kind"]) for r in records] == [
        ("plant", "security_alarm"), ("controller", "security_alarm"), ("abs", "security_alarm"),
        ("run", "security_alarm")]
    assert flags.exit_code(records) == flags.EXIT_SECURITY_ALARM == 4


def test_a_node_restarted_at_once_takes_over_from_its_silent_old_publisher_still_in_the_graph():
    """A SIGKILLed controller stays in the DDS graph for its lease (about 20 s): the restarted one
    is trusted once the old one has been silent for REJOIN_SILENCE_S; the old one is retired."""
    g, graph = guard_with((CTRL, EXPECTED))
    assert g.offer(CTRL, "c0", 0.0) == ["c0"]
    graph.pubs[NEW] = EXPECTED
    assert g.offer(NEW, "n0", REJOIN_SILENCE_S + 2.0) == ["n0"] and g.take_alarms() == [] and g.refused == 0
    assert g.offer(CTRL, "stale", REJOIN_SILENCE_S + 2.1) == [] and g.retired_refused == 1 and g.take_alarms() == []
    graph.pubs[ROGUE] = ("rogue", "/")
    assert g.offer(ROGUE, "r0", REJOIN_SILENCE_S + 2.2) == [] and g.take_alarms() == [ALARM]
