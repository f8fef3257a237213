"""The plant's lockstep gate: advance only on a complete set of commands for sample k; fail-safe."""
import pytest

from iesp_vehicle_sim.lockstep import FAILSAFE_HOLD, FAILSAFE_NONE, FAILSAFE_RELEASE, SAFE, LockstepGate

DRV = {"road_wheel_angle": -0.03, "throttle": 0.2, "brake_pedal": 0.0, "clutch": 0.0}
ACT = {"brake_torque": (100.0, 100.0, 50.0, 50.0), "throttle": 0.2}


def test_waits_for_every_input_of_the_same_sample_in_any_order():
    g = LockstepGate(timeout=1.0)
    g.begin(7, wall_now=0.0)
    assert g.poll(0.1) is None
    assert g.offer("actuators", 7, ACT) and not g.ready()
    assert g.poll(0.2) is None
    assert not g.offer("driver", 6, DRV)          # answers an older sample: dropped
    assert not g.offer("actuators", 7, ACT)       # duplicate: dropped
    assert g.dropped == 2
    assert g.offer("driver", 7, DRV) and g.ready()
    d = g.poll(0.3)
    assert d.failsafe == FAILSAFE_NONE and d.missing == () and d.commands == {"driver": DRV, "actuators": ACT}


def test_timeout_holds_then_releases_the_missing_input_which_is_lost_until_it_answers_again():
    g = LockstepGate(timeout=0.5, release_after=3)
    g.begin(0, 0.0)
    g.offer("driver", 0, DRV), g.offer("actuators", 0, ACT)
    assert g.poll(0.0).failsafe == FAILSAFE_NONE
    decisions = []
    g.begin(1, wall_now=10.0)                      # the ABS stops answering from sample 1
    g.offer("driver", 1, DRV)
    assert g.poll(10.49) is None                   # still within the timeout
    decisions.append(g.poll(10.5))
    assert decisions[0].lost == ("actuators",)
    for k in range(2, 6):                          # lost: not awaited, the driver's command alone decides
        g.begin(k, wall_now=10.0 * k)
        assert g.offer("driver", k, DRV) and g.ready()
        decisions.append(g.poll(10.0 * k))
    assert [d.missing for d in decisions] == [("actuators",)] * 5
    assert all(d.lost == ("actuators",) for d in decisions)
    # missing since sample 1: held for 3 periods (samples 1, 2, 3), then released
    assert [d.failsafe for d in decisions] == [FAILSAFE_HOLD, FAILSAFE_HOLD, FAILSAFE_HOLD, FAILSAFE_RELEASE, FAILSAFE_RELEASE]
    assert decisions[0].commands["actuators"] == ACT                       # hold = last received
    assert decisions[-1].commands["actuators"]["brake_torque"] == SAFE["actuators"]["brake_torque"]
    assert decisions[-1].commands["actuators"]["throttle"] == 0.0
    assert decisions[-1].commands["driver"] == DRV                          # the present input is used as is
    assert g.timeouts == 1                                                   # one wait, not one per period
    # it answers again (late, for sample 5: dropped), and is awaited again from then on
    g.begin(6, 100.0)
    assert not g.offer("actuators", 5, ACT) and g.lost == set()
    g.offer("driver", 6, DRV)
    assert not g.ready() and g.poll(100.1) is None
    g.offer("actuators", 6, ACT)
    d = g.poll(100.2)
    assert d.failsafe == FAILSAFE_NONE and d.lost == () and d.missing == ()


def test_the_first_period_waits_its_own_timeout():
    g = LockstepGate(timeout=0.5, first_timeout=30.0)
    g.begin(0, 0.0)
    g.offer("driver", 0, DRV)
    assert g.poll(29.9) is None and g.poll(30.0).missing == ("actuators",)
    g.begin(1, 40.0)
    g.offer("actuators", 1, ACT)
    assert g.poll(40.5).missing == ("driver",)


def test_unknown_input_and_bad_settings_are_refused():
    g = LockstepGate()
    g.begin(0, 0.0)
    with pytest.raises(KeyError, match="unknown lockstep input 'brakes'"):
        g.offer("brakes", 0, {})
    with pytest.raises(ValueError, match="timeout and first_timeout must be > 0"):
        LockstepGate(timeout=0.0)
    with pytest.raises(ValueError, match="whole number of periods"):
        LockstepGate(release_after=2.5)
