"""Test double between the plant and the ECUs: relays the plant's IMU (remapped to
/vehicle/imu_raw) onto /vehicle/imu, with a NaN yaw rate at samples FROM .. FROM + N - 1, the very
fault the in-process test injects through the sensor model (tests/unit/test_flags.py).

Usage: nan_imu_relay.py FROM N SUBSCRIBERS PERIOD_NS [DUP_FROM DUP_N]: holds the relayed messages
until /vehicle/imu has SUBSCRIBERS matched readers (the ECUs' and the recorder's), then relays in
order; samples DUP_FROM .. DUP_FROM + DUP_N - 1 are sent twice (the same message: a duplicate)."""
import math
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import Imu

from iesp_common.ros import CHAIN_QOS, nanoseconds


class NanImuRelay(Node):
    def __init__(self, first: int, n: int, subscribers: int, period_ns: int, dup_first: int = 0, dup_n: int = 0):
        super().__init__("nan_imu_relay")
        self.first, self.n, self.subscribers, self.period_ns = first, n, subscribers, period_ns
        self.dup_first, self.dup_n = dup_first, dup_n
        self.held = []
        self.pub = self.create_publisher(Imu, "vehicle/imu", CHAIN_QOS)
        self.create_subscription(Imu, "vehicle/imu_raw", self._on_imu, CHAIN_QOS)
        self.create_timer(0.005, self._flush)

    def _on_imu(self, msg: Imu):
        k = round(nanoseconds(msg.header.stamp) / self.period_ns)
        if self.first <= k < self.first + self.n:
            msg.angular_velocity.z = math.nan
        self.held.append(msg)
        if self.dup_first <= k < self.dup_first + self.dup_n:
            self.held.append(msg)
        self._flush()

    def _flush(self):
        if self.pub.get_subscription_count() < self.subscribers:
            return
        while self.held:
            self.pub.publish(self.held.pop(0))


def main():
    rclpy.init()
    node = NanImuRelay(*map(int, sys.argv[1:7]))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
