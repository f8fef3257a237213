"""Plain dataclasses exchanged by the ECU cores (ROS-free mirrors of the messages).

Units SI, angles rad, wheel order FL, FR, RL, RR (``iesp_common.wheels``), axes ISO 8855 /
REP-103 (x forward, y left, z up; positive yaw rate and yaw moment counter-clockwise).
"""
from dataclasses import dataclass, field
from typing import Tuple

Quad = Tuple[float, float, float, float]
ZERO4: Quad = (0.0, 0.0, 0.0, 0.0)


@dataclass
class Sensors:
    """What an ESP ECU measures (never the ground-truth state)."""
    yaw_rate: float = 0.0          # rad/s
    ax: float = 0.0                # m/s^2, longitudinal acceleration (accelerometer)
    ay: float = 0.0                # m/s^2, lateral acceleration (accelerometer)
    wheel_speeds: Quad = ZERO4     # rad/s, wheel spin rates
    road_wheel_angle: float = 0.0  # rad, measured mean front road-wheel angle


@dataclass
class DriverInput:
    road_wheel_angle: float = 0.0  # rad, commanded (steering wheel angle / steering ratio)
    throttle: float = 0.0          # 0..1
    brake_pedal: float = 0.0       # 0..1
    clutch: float = 0.0            # 0..1 (1 = disengaged)


@dataclass
class EspCommand:
    """Stability controller -> ABS, every control period."""
    brake_delta: Quad = ZERO4      # N m, signed corrective brake torque per wheel, added to the driver's
    engine_torque_cut: float = 0.0 # %, 0..100, applied as throttle * (1 - cut/100)
    delta_m_yaw: float = 0.0       # N m, corrective yaw moment requested (for logging)


@dataclass
class EspDiagnostics:
    beta_est: float = 0.0          # rad
    beta_ref: float = 0.0          # rad
    psi_dot_ref: float = 0.0       # rad/s, eq. 10
    psi_dot_limit: float = 0.0     # rad/s, eq. 14
    psi_dot_target: float = 0.0    # rad/s, lowest of eq. 9-14 (signed)
    e_beta: float = 0.0            # rad, eq. 15
    e_psi_dot: float = 0.0         # rad/s, eq. 16
    limit: float = 0.0             # rad/s, eq. 17
    v_est: float = 0.0             # m/s
    delta_m_yaw: float = 0.0       # N m
    engine_torque_cut: float = 0.0 # %
    flags: Tuple[str, ...] = ()    # empty when all inputs were valid and nothing saturated


@dataclass
class Truth:
    """The true states a controller estimates, for the in-process diagnostic mode only
    (``iesp_tools.inprocess.run_scenario(..., truth=True)``): given to a controller's ``step``
    (``truth=``) they replace its estimates, so that a failure can be told apart as estimation or
    control. Never on the node graph: an ECU has no ground truth."""
    beta: float = 0.0              # rad, slip angle at the CG, atan2(vy, vx)
    speed: float = 0.0             # m/s, longitudinal speed of the CG (vx: what the speed estimate estimates)
    burst_wheel: int = -1          # index (FL FR RL RR = 0..3) of the tyre that has burst, from its start on; -1: none


@dataclass
class Actuators:
    """ABS -> plant."""
    brake_torque: Quad = ZERO4     # N m, >= 0 per wheel
    throttle: float = 0.0          # 0..1
    flags: Tuple[str, ...] = ()


@dataclass
class AbsDiagnostics:
    v_ref: float = 0.0
    slip: Quad = ZERO4             # longitudinal slip per wheel, > 0 braking
    slip_rate: Quad = ZERO4        # 1/s
    loads: Quad = ZERO4            # N, eq. 4-8
    factor: Quad = (1.0, 1.0, 1.0, 1.0)  # modulator apply factor 0..1
    requested: Quad = ZERO4        # N m, distributor request before modulation
    flags: Tuple[str, ...] = field(default_factory=tuple)
