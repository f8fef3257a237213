"""ECU input join by stamp: complete sets only, once, in any arrival order."""
import pytest

from iesp_common.stampjoin import StampJoin


def test_complete_set_once_in_any_order():
    j = StampJoin(("imu", "wheels", "driver"))
    assert j.offer("driver", 5, "d5") is None
    assert j.offer("imu", 5, "i5") is None
    assert j.offer("imu", 5, "again") is None and j.dropped == 1      # duplicate
    assert j.offer("wheels", 5, "w5") == {"driver": "d5", "imu": "i5", "wheels": "w5"}
    assert j.offer("wheels", 5, "late") is None and j.dropped == 2    # stamp already answered


def test_a_set_that_cannot_complete_is_discarded_when_a_newer_one_completes():
    j = StampJoin(("imu", "driver"))
    j.offer("imu", 10, "i10")                 # driver(10) never comes (plant timed out)
    assert j.offer("imu", 15, "i15") is None
    assert j.offer("driver", 15, "d15") == {"imu": "i15", "driver": "d15"}
    assert j.offer("driver", 10, "d10") is None                       # too late now
    assert j._pending == {}


def test_pending_sets_are_bounded_and_names_checked():
    j = StampJoin(("a", "b"), max_pending=3)
    for s in range(10):
        j.offer("a", s, s)
    assert len(j._pending) == 3 and j.dropped == 7
    with pytest.raises(KeyError, match="unknown input 'c'"):
        j.offer("c", 0, None)
