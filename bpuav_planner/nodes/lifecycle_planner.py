"""The planner as a managed (lifecycle) node with the bond Nav2's lifecycle_manager expects (docs/node.md, Lifecycle).

``planner --lifecycle`` runs it; the transitions map onto :class:`PlannerNode`'s interface steps.
"""
from typing import Optional

from rclpy.lifecycle import LifecycleNodeMixin, LifecycleState, TransitionCallbackReturn

from bpuav_planner.nodes.bond import DEFAULT_HEARTBEAT_TIMEOUT_S as BOND_HEARTBEAT_TIMEOUT_S
from bpuav_planner.nodes.bond import Bond
from bpuav_planner.nodes.bond import status_type as bond_status_type
from bpuav_planner.nodes.planner_node import PlannerNode


class LifecyclePlannerNode(LifecycleNodeMixin, PlannerNode):
    """The planner as a managed node that ``lifecycle_manager`` can drive (docs/node.md, Lifecycle).

    unconfigured: parameters only; configure: topics, service and worker threads (inputs are
    taken); activate: plans and get_plan; deactivate: the running plan is cancelled, inputs still
    taken, get_plan refused as inactive; cleanup: everything but the parameters destroyed;
    shutdown: as cleanup, from any state.
    """

    def __init__(self, node_name: str = 'planner', **kwargs) -> None:
        PlannerNode.__init__(self, node_name, managed=True, **kwargs)
        LifecycleNodeMixin.__init__(self, enable_communication_interface=True)
        self.bond: Optional[Bond] = None

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._start_interfaces()
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._activate()
        self._create_bond()
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._destroy_bond()
        self._deactivate()
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop_interfaces()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._destroy_bond()
        self._stop_interfaces()
        return TransitionCallbackReturn.SUCCESS

    def _create_bond(self) -> None:
        """The bond lifecycle_manager waits for after activating this node, as Nav2's servers make it."""
        period = self.settings.bond_heartbeat_period
        if period <= 0.0 or self.bond is not None:
            return
        if bond_status_type() is None:
            self.get_logger().warning('no bond to lifecycle_manager: bond.msg is not installed (bash .ci/setup '
                                      "builds it); set the manager's bond_timeout to 0")
            return
        self.bond = Bond(self, self.get_name(), period, BOND_HEARTBEAT_TIMEOUT_S)
        self.bond.start()

    def _destroy_bond(self) -> None:
        if self.bond is not None:
            self.bond.destroy()
            self.bond = None
