"""What a receiver tells from the sample indices on one wire (iesp_common.wire), and the wire
flags' place among the run's flags (issue 21 item 4)."""
import pytest

from iesp_common import flags
from iesp_common.wire import SampleOrder


def test_new_duplicate_late_and_gaps():
    o = SampleOrder()
    assert [o.arrive("a", k).verdict for k in (0, 1, 1, 3, 2, 2, 4)] == [
        None, None, flags.DUPLICATE, None, flags.LATE, flags.DUPLICATE, None]
    assert o.missing("a", 6) == [5, 6]          # 2 came late: it came
    assert o.arrive("b", 2).missing == 2        # a topic starts at sample 0
    assert o.arrive("b", 5).missing == 2
    assert SampleOrder(first=None).arrive("c", 7).missing == 0
    assert o.newest == {"a": 4, "b": 5}


def test_forgotten_samples_are_late_not_new():
    o = SampleOrder()
    for k in range(4):
        o.arrive("a", k)
    o.forget_below(3)
    assert not o.seen("a", 2) and o.seen("a", 3)
    assert o.arrive("a", 1).verdict == flags.LATE and o.arrive("a", 3).verdict == flags.DUPLICATE


def test_wire_flags_are_dropped_messages_of_any_source():
    name = flags.wire_flag(flags.MISSING, "/vehicle/imu")
    assert name == "message_missing:/vehicle/imu"
    for source in ("controller", "abs", "driver", "plant"):
        assert flags.flag_kind(source, name) == flags.DROPPED
    assert flags.flag_kind("abs", "dropped_malformed:/esp/command") == flags.DROPPED
    assert flags.flag_kind("abs", "message_missing") is None   # a wire flag names its topic
    with pytest.raises(ValueError, match="unknown wire flag"):
        flags.wire_flag("lost", "/x")
    c = flags.FlagCollector()
    c.ecu_flags("driver", 0.5, [name, name, "low_speed"])   # once per period; operating state not a flag
    c.raise_flag("scenario", flags.wire_flag(flags.DUPLICATE, "/abs/actuators"), flags.DROPPED, 0.25)
    assert [(r["source"], r["name"], r["count"]) for r in c.records()] == [
        ("scenario", "dropped_duplicate:/abs/actuators", 1), ("driver", name, 1)]
