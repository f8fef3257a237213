"""Test double: republishes every message type of iesp_msgs from /rt/in/<Type> to /rt/out/<Type>.

``--direct``: spin with the graph's ``DirectExecutor`` instead of rclpy's default executor."""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

import iesp_msgs.msg

QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_ALL, reliability=QoSReliabilityPolicy.RELIABLE)
TYPES = [getattr(iesp_msgs.msg, n) for n in dir(iesp_msgs.msg) if hasattr(getattr(iesp_msgs.msg, n), "SLOT_TYPES")]


class Echo(Node):
    def __init__(self):
        super().__init__("echo")
        self._keep = []
        for t in TYPES:
            pub = self.create_publisher(t, f"/rt/out/{t.__name__}", QOS)
            self._keep.append(self.create_subscription(t, f"/rt/in/{t.__name__}", pub.publish, QOS))
            self._keep.append(pub)


def main():
    rclpy.init()
    node = Echo()
    try:
        if "--direct" in sys.argv:
            from iesp_common.ros import DirectExecutor
            rclpy.spin(node, DirectExecutor())
        else:
            rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
