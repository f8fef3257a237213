"""Test double: a second process forging the commands of one topic of a running graph (issue 21
item 5), as an attacker on the run's DDS domain would: it answers each ``/vehicle/imu`` sample at
once with a command of the same stamp, correctly stamped and finite, and harmful (3000 N m on the
front-left wheel; the driver's: full brake, full left lock).

Usage: rogue_node.py TOPIC RECEIVERS: forges only once its writer is matched with RECEIVERS
readers (the real publisher's, ``iesp_common.graph.BY_NAME[TOPIC].subscribers``), since a volatile
sample sent before a match never reaches that reader, and SETTLE_S after it (the receivers have
discovered its node by then: until they have, they hold its messages, undecided, and alarm when
they know it); samples before that are skipped. Prints
"forged first sample K (stamp NS)" once, at its first forged message (the test reads it from the
log), and "forged N" when stopped."""
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import Imu

from iesp_common.ros import CHAIN_QOS, nanoseconds
from iesp_msgs.msg import ActuatorCommand, DriverCommand, EspCommand

#: [s] wall time from the match to the first forged message (the receivers discover its node)
SETTLE_S = 1.0


def forged(topic: str, stamp):
    if topic == "/esp/command":
        m = EspCommand(brake_torque_request=[3000.0, 0.0, 0.0, 0.0], engine_torque_cut=0.0, delta_m_yaw=0.0)
    elif topic == "/abs/actuators":
        m = ActuatorCommand(brake_torque=[3000.0, 0.0, 0.0, 0.0], throttle=0.0)
    elif topic == "/driver/command":
        m = DriverCommand(road_wheel_angle=0.3, throttle=0.0, brake_pedal=1.0, clutch=0.0)
    else:
        raise SystemExit(f"rogue_node: no forgery for {topic}")
    m.header.stamp = stamp
    return m


class Rogue(Node):
    def __init__(self, topic: str, receivers: int):
        super().__init__("rogue")
        self.topic, self.receivers, self.n = topic, receivers, 0
        self.matched_at = None
        self.type = type(forged(topic, Imu().header.stamp))
        self.pub = self.create_publisher(self.type, topic.lstrip("/"), CHAIN_QOS)
        self.create_subscription(Imu, "vehicle/imu", self._on_imu, CHAIN_QOS)

    def _on_imu(self, imu: Imu):
        if self.pub.get_subscription_count() < self.receivers:
            return
        # and once its node has been in the graph SETTLE_S of wall time since the match: a receiver
        # holds a publisher whose node it has not discovered yet (not applied, iesp_common.guard)
        # and decides when it has; the test measures the decision, not the discovery's lag
        now = time.monotonic()
        if self.matched_at is None:
            self.matched_at = now
        if now - self.matched_at < SETTLE_S:
            return
        self.pub.publish(forged(self.topic, imu.header.stamp))
        if self.n == 0:
            print(f"forged first sample {nanoseconds(imu.header.stamp)} (stamp ns)", flush=True)
        self.n += 1


def main():
    rclpy.init()
    node = Rogue(sys.argv[1], int(sys.argv[2]))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        print(f"forged {node.n}", flush=True)
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
