"""Wheel order used everywhere in the project (cores, messages, parameter files, plots).

The same indices are the constants of ``iesp_msgs/msg/WheelSpeeds`` (FL=0, FR=1, RL=2, RR=3);
a test checks that the two agree.
"""

FL, FR, RL, RR = 0, 1, 2, 3
WHEEL_NAMES = ("FL", "FR", "RL", "RR")
N_WHEELS = 4
FRONT = (FL, FR)
REAR = (RL, RR)
LEFT = (FL, RL)
RIGHT = (FR, RR)


def wheel_index(name):
    """Index of a wheel given its name ('FL', 'FR', 'RL', 'RR', any case)."""
    try:
        return WHEEL_NAMES.index(str(name).upper())
    except ValueError:
        raise ValueError(f"unknown wheel {name!r}: expected one of {', '.join(WHEEL_NAMES)}") from None
