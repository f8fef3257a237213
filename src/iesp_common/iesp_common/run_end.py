"""A run's end condition: the one definition used by the scenario node, the in-process mode and the
plant (which stops advancing there, so that a run's bag ends at the scenario's end)."""

#: s from the start before the speed-based end can apply (a car starting slowly is not at its end)
SPEED_END_AFTER_S = 0.5


def run_finished(k: int, control_period: float, n_periods: int, stop_below_speed: float | None, speed: float) -> bool:
    """The end condition at sample k (time k T) with the car at ``speed`` m/s: ``n_periods``
    reached, or (from SPEED_END_AFTER_S on) the car slower than ``stop_below_speed`` (None: no
    speed-based end)."""
    return k >= n_periods or (stop_below_speed is not None and k * control_period >= SPEED_END_AFTER_S
                              and speed < stop_below_speed)
