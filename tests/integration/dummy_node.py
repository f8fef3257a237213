"""Test double for the process supervisor: a real rclpy node with configurable bad behaviour."""
import argparse
import os
import signal
import subprocess
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from std_msgs.msg import String

ap = argparse.ArgumentParser()
ap.add_argument("--name", required=True)
ap.add_argument("--exit-after", type=float, default=None, help="exit by itself after this many seconds")
ap.add_argument("--exit-when", default=None, help="exit by itself once this file exists (the test creates it)")
ap.add_argument("--exit-code", type=int, default=0)
ap.add_argument("--ignore-sigint", action="store_true")
ap.add_argument("--child", action="store_true", help="start a long-lived child process")
ap.add_argument("--pid-dir", required=True, help="writes <name>.pids: own pid, then the child's")
args, _ = ap.parse_known_args()


def main():
    if args.ignore_sigint:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    else:
        rclpy.init()
    child = subprocess.Popen(["sleep", "1000"]) if args.child else None
    with open(os.path.join(args.pid_dir, f"{args.name}.pids"), "w") as f:
        f.write(f"{os.getpid()}\n" + (f"{child.pid}\n" if child else ""))
    node = rclpy.create_node(f"dummy_{args.name}")
    pub = node.create_publisher(String, f"/dummy/{args.name}", 10)
    node.create_timer(0.1, lambda: pub.publish(String(data=args.name)))
    t0 = time.monotonic()
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.05)
            if ((args.exit_after is not None and time.monotonic() - t0 > args.exit_after)
                    or (args.exit_when is not None and os.path.exists(args.exit_when))):
                print(f"{args.name}: exiting with code {args.exit_code}", flush=True)
                sys.exit(args.exit_code)
    except (KeyboardInterrupt, ExternalShutdownException):
        print(f"{args.name}: stopped", flush=True)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
