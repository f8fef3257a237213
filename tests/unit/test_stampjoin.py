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


def test_an_optional_input_given_up_on_is_lost_until_it_sends_again():
    """Issue 21 item 3: the ABS's /esp/command (optional) of a lost controller."""
    j = StampJoin(("imu", "driver", "esp"), optional=("esp",))
    j.offer("imu", 0, "i0")
    assert j.waiting() is None                       # a required input is still missing
    with pytest.raises(KeyError, match="lacks required"):
        j.expire(0)
    j.offer("driver", 0, "d0")
    assert j.waiting() == (0, ("esp",))
    assert j.expire(0) == [(0, {"imu": "i0", "driver": "d0"})] and j.lost == {"esp"}
    # lost: the next set completes without it, at once
    j.offer("imu", 1, "i1")
    assert j.offer("driver", 1, "d1") == {"imu": "i1", "driver": "d1"}
    # it sends again (late, for sample 1): dropped as late, but awaited again from sample 2 on
    assert j.offer("esp", 1, "e1") is None and j.dropped == 1 and j.lost == set()
    j.offer("imu", 2, "i2")
    assert j.offer("driver", 2, "d2") is None and j.waiting() == (2, ("esp",))
    assert j.offer("esp", 2, "e2") == {"imu": "i2", "driver": "d2", "esp": "e2"}


def test_expiring_completes_newer_sets_that_only_lacked_the_lost_input():
    j = StampJoin(("imu", "esp"), optional=("esp",))
    j.offer("imu", 0, "i0")
    j.offer("imu", 1, "i1")
    assert j.expire(0) == [(0, {"imu": "i0"}), (1, {"imu": "i1"})] and j.last == 1
    with pytest.raises(KeyError, match="not among the inputs"):
        StampJoin(("imu",), optional=("esp",))
