"""Nav2's lifecycle_manager, emulated in rclpy for the tests (no Nav2 on PyPI).

Written from ros-navigation/navigation2, branch jazzy, nav2_lifecycle_manager/src/lifecycle_manager.cpp
and nav2_util/src/lifecycle_service_client.cpp; each method names the function it follows. The bond
is the project's own (bpuav_planner/nodes/bond.py), standing where the manager uses bondcpp's Bond.
"""
import threading
import time
from typing import Dict, List, Sequence

from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.node import Node

from bpuav_planner.nodes.bond import Bond

# LifecycleManager's constructor: the state each transition must end in, checked through get_state.
TRANSITION_STATE = {
    Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
    Transition.TRANSITION_CLEANUP: State.PRIMARY_STATE_UNCONFIGURED,
    Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
    Transition.TRANSITION_DEACTIVATE: State.PRIMARY_STATE_INACTIVE,
    Transition.TRANSITION_UNCONFIGURED_SHUTDOWN: State.PRIMARY_STATE_FINALIZED,
}
BOND_HEARTBEAT_PERIOD_S = 0.10      # createBondConnection: setHeartbeatPeriod(0.10)
BOND_CHECK_PERIOD_S = 0.2           # createBondTimer: 200ms
SERVICE_TIMEOUT_S = 5.0             # LifecycleServiceClient::change_state: wait_for_service(5s)


class LifecycleManager(Node):
    """``node_names`` brought up in order and down in reverse, with a bond per active node.

    Its own executor must spin it (the bond and the bond timer run there); :meth:`startup` and
    :meth:`shutdown` block the calling thread as the manager's service thread blocks.
    """

    def __init__(self, node_names: Sequence[str], bond_timeout: float = 4.0, **kwargs) -> None:
        super().__init__('lifecycle_manager', **kwargs)
        self.node_names: List[str] = list(node_names)
        self.bond_timeout = float(bond_timeout)
        self.bond_map: Dict[str, Bond] = {}
        self.messages: List[str] = []
        self.errors: List[str] = []
        self.active = False
        self._lock = threading.Lock()
        # createLifecycleServiceClients: <node>/change_state and <node>/get_state.
        self._change = {n: self.create_client(ChangeState, f'{n}/change_state') for n in self.node_names}
        self._get = {n: self.create_client(GetState, f'{n}/get_state') for n in self.node_names}
        self._bond_timer = None

    def _call(self, client, request):
        if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
            raise RuntimeError(f'{client.srv_name} is not available!')
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(SERVICE_TIMEOUT_S):
            raise RuntimeError(f'{client.srv_name} did not answer')
        return future.result()

    def create_bond_connection(self, node_name: str) -> bool:
        """createBondConnection: a bond per node, formed within half the bond timeout, else an error."""
        if node_name in self.bond_map or self.bond_timeout <= 0.0:
            return True
        bond = Bond(self, node_name, BOND_HEARTBEAT_PERIOD_S, self.bond_timeout)
        self.bond_map[node_name] = bond
        bond.start()
        deadline = time.monotonic() + self.bond_timeout / 2
        while not bond.is_formed() and time.monotonic() < deadline:   # Bond::waitUntilFormed, at 100 Hz
            time.sleep(0.01)
        if not bond.is_formed():
            self.errors.append(f'Server {node_name} was unable to be reached after {self.bond_timeout:.2f}s by '
                               'bond. This server may be misconfigured.')
            return False
        self.messages.append(f'Server {node_name} connected with bond.')
        return True

    def change_state_for_node(self, node_name: str, transition: int) -> bool:
        """changeStateForNode: ChangeState, then GetState must show the target state; bonds on (de)activate."""
        ok = self._call(self._change[node_name], ChangeState.Request(transition=Transition(id=transition))).success
        if not ok or self._call(self._get[node_name], GetState.Request()).current_state.id != \
                TRANSITION_STATE[transition]:
            self.errors.append(f'Failed to change state for node: {node_name}')
            return False
        if transition == Transition.TRANSITION_ACTIVATE:
            return self.create_bond_connection(node_name)
        if transition == Transition.TRANSITION_DEACTIVATE:
            bond = self.bond_map.pop(node_name, None)
            if bond is not None:
                bond.destroy()
        return True

    def change_state_for_all_nodes(self, transition: int) -> bool:
        """changeStateForAllNodes: configure/activate in order, the others in reverse; stop at a failure."""
        up = transition in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE)
        for name in (self.node_names if up else reversed(self.node_names)):
            try:
                if not self.change_state_for_node(name, transition):
                    return False
            except RuntimeError as exc:
                self.errors.append(f'Failed to change state for node: {name}. Exception: {exc}.')
                return False
        return True

    def startup(self) -> bool:
        """startup: configure all, activate all, then the bond timer."""
        if not (self.change_state_for_all_nodes(Transition.TRANSITION_CONFIGURE)
                and self.change_state_for_all_nodes(Transition.TRANSITION_ACTIVATE)):
            self.errors.append('Failed to bring up all requested nodes. Aborting bringup.')
            return False
        self.active = True
        if self.bond_timeout > 0.0:
            self._bond_timer = self.create_timer(BOND_CHECK_PERIOD_S, self.check_bond_connections)
        return True

    def shutdown(self) -> None:
        """shutdownAllNodes: deactivate, cleanup and shut down, in reverse order."""
        self.active = False
        if self._bond_timer is not None:
            self.destroy_timer(self._bond_timer)
            self._bond_timer = None
        for transition in (Transition.TRANSITION_DEACTIVATE, Transition.TRANSITION_CLEANUP,
                           Transition.TRANSITION_UNCONFIGURED_SHUTDOWN):
            self.change_state_for_all_nodes(transition)

    def check_bond_connections(self) -> None:
        """checkBondConnections: a broken bond is a server down; the whole group is taken down."""
        if not self.active or not self.bond_map:
            return
        for name in self.node_names:
            bond = self.bond_map.get(name)
            if bond is not None and bond.is_broken():
                self.errors.append(f'CRITICAL FAILURE: SERVER {name} IS DOWN after not receiving a heartbeat '
                                   f'for {int(self.bond_timeout * 1000)} ms. Shutting down related nodes.')
                self.active = False
                for b in self.bond_map.values():
                    b.destroy()
                self.bond_map.clear()
                return
