"""``python -m bpuav_planner``: the README's main job, the planner on the embedded default city."""
import sys

from bpuav_planner.nodes.demo import main

if __name__ == '__main__':
    sys.exit(main())
