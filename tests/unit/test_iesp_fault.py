"""Tyre-fault detector (fault.py) on synthetic wheel speeds, and its use by the IESP."""
import math

from iesp_controller.fault import FaultParams, TyreFaultDetector
from iesp_controller.iesp import Iesp
from iesp_common.signals import DriverInput, Sensors

R, TF, TR, DT = 0.31, 1.552, 1.551, 0.005


def run(det, wheels_of_t, t_end, yaw=0.0, ax=0.0, braked=(False,) * 4):
    first = None
    for k in range(int(t_end / DT)):
        t = k * DT
        got = det.update(wheels_of_t(t), yaw, ax, 0.0, 25.0, DT, [], braked)
        if got is not None and first is None:
            first = (t, got)
    return first


def test_sound_car_no_fault_in_a_turn():
    det = TyreFaultDetector(FaultParams(), R, TF, TR)
    yaw = -0.27  # right turn at 25 m/s: left wheels faster by yaw * track / 2
    w = lambda t: tuple((25.0 + s * yaw * h) / R for s, h in ((-1, TF / 2), (1, TF / 2), (-1, TR / 2), (1, TR / 2)))
    assert run(det, w, 5.0, yaw=yaw) is None


def test_deflating_rear_wheel_over_reads_and_is_detected():
    det = TyreFaultDetector(FaultParams(), R, TF, TR)
    # rolling radius 0.31 -> 0.26 over 3 s from t = 1 s: the wheel spins faster
    def w(t):
        r = R - 0.05 * min(max(t - 1.0, 0.0) / 3.0, 1.0)
        return (25 / R, 25 / R, 25 / R, 25 / r)
    first = run(det, w, 5.0)
    assert first is not None and first[1] == 3 and 1.5 < first[0] < 2.5
    assert det.rear and not det.front


def test_stopped_wheel_is_detected_and_a_braked_one_is_not():
    stopped = lambda t: (25 / R, 25 / R, 25 / R, 0.0 if t > 1.0 else 25 / R)
    det = TyreFaultDetector(FaultParams(), R, TF, TR)
    assert run(det, stopped, 2.0)[1] == 3
    det = TyreFaultDetector(FaultParams(), R, TF, TR)
    assert run(det, stopped, 2.0, braked=(False, False, False, True)) is None   # ABS / ESP brake slip
    det = TyreFaultDetector(FaultParams(), R, TF, TR)
    assert run(det, stopped, 2.0, ax=-5.0) is None                             # hard braking


def test_driven_wheel_traction_slip_is_not_a_fault():
    det = TyreFaultDetector(FaultParams(), R, TF, TR, driven=(0, 1))
    w = lambda t: (25 / R, 1.08 * 25 / R, 25 / R, 25 / R)   # inner front wheel spinning 8 %
    assert run(det, w, 5.0, ax=1.3) is None


def test_fault_latched_until_standstill():
    det = TyreFaultDetector(FaultParams(), R, TF, TR)
    run(det, lambda t: (25 / R, 25 / R, 25 / R, 0.0), 1.0)
    assert det.faulty == 3
    det.update((25 / R,) * 4, 0.0, 0.0, 0.0, 25.0, DT, [])
    assert det.faulty == 3
    det.update((0.0,) * 4, 0.0, 0.0, 0.0, 0.0, DT, [])
    assert det.faulty is None


def test_iesp_leaves_the_faulty_wheel_out_of_the_speed_and_flags_it():
    esp = Iesp()
    drv = DriverInput(road_wheel_angle=0.0, throttle=0.2)
    for k in range(400):
        rr = 25 / R if k < 100 else 0.0
        cmd, diag = esp.step(Sensors(wheel_speeds=(25 / R, 25 / R, 25 / R, rr)), drv, DT)
    assert "tyre_fault_3" in diag.flags
    assert math.isclose(diag.v_est, 25.0, rel_tol=0.01)
