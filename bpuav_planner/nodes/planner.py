"""The ``planner`` program: stop signals first, then the node (docs/node.md, Shutdown).

``planner`` (the console script) and ``python -m bpuav_planner.nodes.planner`` start here. The
handlers go in before the node's module, and with it rclpy, numpy and numba, is imported, so a
SIGINT or SIGTERM at any moment after the interpreter started ends the program cleanly.
"""
import sys
from typing import Optional, Sequence

from bpuav_planner.nodes.stop_signals import StopSignals


def main(args: Optional[Sequence[str]] = None) -> int:
    """Console script ``planner``: :func:`bpuav_planner.nodes.planner_node.main` under early stop signals."""
    signals = StopSignals()
    from bpuav_planner.nodes.planner_node import main as node_main
    return node_main(args, signals)


if __name__ == '__main__':
    sys.exit(main())
