"""The ``scenario_publisher`` executable: a scenario as the planner's latched input topics.

Publishes the embedded default city (``model.default_scenario()``, i.e. the ``paper`` preset),
another preset, or a scenario file, as ``risk_map/{population,traffic,buildings}``, ``start``,
``goal`` and ``uhps`` (all latched), so ``scenario_publisher`` + ``planner`` is a full demo.
Start and goal are the centres of the scenario's start and goal cells (z = 0); UHPs keep
their altitude (conversion of :func:`msg_adapters.grid.model_to_map`).
"""
import sys
from typing import Dict, Mapping, Optional, Sequence

import numpy as np
import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from bpuav_planner.model import Scenario, load_preset, load_scenario
from bpuav_planner.nodes.parameters import PRESETS
from bpuav_planner.nodes.topics import GOAL, LATCHED, LAYER_TOPICS, START, UHPS
from msg_adapters.grid import DEFAULT_SCALES, GridMeta, encode_layer, model_to_map
from msg_adapters.poses import encode_pose_array, encode_pose_stamped


def scenario_meta(scn: Scenario, frame_id: str = 'map', origin_x: float = 0.0, origin_y: float = 0.0) -> GridMeta:
    """The map metadata a scenario is published with (resolution = cell size)."""
    nx, ny = scn.shape
    return GridMeta(float(scn.cell_size), int(nx), int(ny), float(origin_x), float(origin_y), frame_id)


def scenario_messages(scn: Scenario, meta: GridMeta, scales: Mapping[str, float] = DEFAULT_SCALES,
                      stamp=None) -> Dict[str, object]:
    """Topic -> message for every planner input of ``scn`` (raises ``GridError`` if a scale is too small)."""
    out: Dict[str, object] = {topic: encode_layer(getattr(scn, name), meta, scales[name], name, stamp)
                              for name, topic in LAYER_TOPICS.items()}
    cell = float(scn.cell_size)
    for topic, ij in ((START, scn.start), (GOAL, scn.goal)):
        xyz = model_to_map(meta, np.array([ij[0] * cell, ij[1] * cell, 0.0]))
        out[topic] = encode_pose_stamped(xyz, meta.frame_id, stamp=stamp)
    out[UHPS] = encode_pose_array(model_to_map(meta, np.asarray(scn.uhps)), meta.frame_id, stamp)
    return out


class ScenarioPublisher(Node):
    """Publishes one scenario on the planner's input topics, latched (module docstring)."""

    def __init__(self, node_name: str = 'scenario_publisher', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        p = lambda name, value, text: self.declare_parameter(  # noqa: E731
            name, value, ParameterDescriptor(description=text, read_only=True)).value
        path = p('scenario_file', '', 'scenario file (.npz of model.save_scenario); empty = preset')
        preset = p('preset', 'paper', 'preset when no file is given: ' + ', '.join(PRESETS))
        meta_args = (p('frame_id', 'map', 'frame of every message'), p('origin_x', 0.0, 'map origin x [m]'),
                     p('origin_y', 0.0, 'map origin y [m]'))
        scales = {name: p(f'scale_{name}', DEFAULT_SCALES[name], f'{name} units per OccupancyGrid unit')
                  for name in LAYER_TOPICS}
        scn = load_scenario(path) if path else load_preset(preset)
        self.meta = scenario_meta(scn, *meta_args)
        self.messages = scenario_messages(scn, self.meta, scales, self.get_clock().now().to_msg())
        self._pubs = []
        for topic, msg in self.messages.items():
            pub = self.create_publisher(type(msg), topic, LATCHED)
            pub.publish(msg)
            self._pubs.append(pub)
        self.get_logger().info(f'published {scn.name or path or preset!r}: {self.meta.width}x{self.meta.height} '
                               f'cells of {self.meta.resolution:g} m in {self.meta.frame_id!r}')


def main(args: Optional[Sequence[str]] = None) -> int:
    """Console script ``scenario_publisher``: publish, then keep the latched topics alive."""
    rclpy.init(args=list(sys.argv if args is None else args))
    node = None
    try:
        node = ScenarioPublisher()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
