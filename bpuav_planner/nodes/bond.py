"""The bond a Nav2 ``lifecycle_manager`` keeps with each server it activated (docs/node.md, Bond).

Both sides of a bond publish ``bond/msg/Status`` heartbeats on the topic ``bond`` with the same
``id`` (the server's node name) and each its own ``instance_id``. A side is *formed* once it hears
its sister alive, and *broken* when the sister says it is dead, or stays silent for the heartbeat
timeout. lifecycle_manager waits for the bond after activating a server and brings the whole
group down when one breaks; without a bond it refuses to start the group (unless its
``bond_timeout`` is 0).

:class:`BondStateMachine` is bondcpp's state machine (``BondSM.sm``) as a table, without ROS;
:class:`Bond` drives it with an rclpy node's timers, publisher and subscription as bondcpp's
``Bond`` does (connect, heartbeat, disconnect and dead-publish timers).
"""
import threading
import uuid
from typing import Callable, Dict, Optional, Tuple

from rclpy.qos import QoSProfile

TOPIC = 'bond'
# bond/msg/Constants.msg.
DEAD_PUBLISH_PERIOD_S = 0.05
DEFAULT_CONNECT_TIMEOUT_S = 10.0
DEFAULT_HEARTBEAT_TIMEOUT_S = 4.0
DEFAULT_DISCONNECT_TIMEOUT_S = 2.0

WAITING, ALIVE, AWAIT_SISTER_DEATH, DEAD = 'WaitingForSister', 'Alive', 'AwaitSisterDeath', 'Dead'
SISTER_ALIVE, SISTER_DEAD, CONNECT_TIMEOUT, HEARTBEAT_TIMEOUT, DISCONNECT_TIMEOUT, DIE = (
    'SisterAlive', 'SisterDead', 'ConnectTimeout', 'HeartbeatTimeout', 'DisconnectTimeout', 'Die')

# (state, event) -> (next state, actions), BondSM.sm row by row; a missing pair changes nothing.
TRANSITIONS: Dict[Tuple[str, str], Tuple[str, Tuple[str, ...]]] = {
    (WAITING, SISTER_ALIVE): (ALIVE, ('connected',)),
    (WAITING, SISTER_DEAD): (DEAD, ('connected', 'sister_died', 'death')),
    (WAITING, CONNECT_TIMEOUT): (DEAD, ('death',)),
    (WAITING, DIE): (DEAD, ('death',)),
    (ALIVE, SISTER_ALIVE): (ALIVE, ('heartbeat',)),
    (ALIVE, SISTER_DEAD): (DEAD, ('sister_died', 'death')),
    (ALIVE, HEARTBEAT_TIMEOUT): (DEAD, ('death',)),
    (ALIVE, DIE): (AWAIT_SISTER_DEATH, ('start_dying',)),
    (AWAIT_SISTER_DEATH, SISTER_DEAD): (DEAD, ('death',)),
    (AWAIT_SISTER_DEATH, DISCONNECT_TIMEOUT): (DEAD, ('death',)),
}


class BondStateMachine:
    """One side's bond state (bondcpp ``BondSM.sm``); :meth:`fire` returns the actions to run."""

    def __init__(self) -> None:
        self.state = WAITING
        self.sister_died_first = False

    def fire(self, event: str) -> Tuple[str, ...]:
        """Apply ``event``; the actions of the transition taken (none where the table has no row)."""
        self.state, actions = TRANSITIONS.get((self.state, event), (self.state, ()))
        if 'sister_died' in actions:
            self.sister_died_first = True
        return actions


def status_type() -> Optional[type]:
    """``bond.msg.Status``, or None where the interface is not installed (.ci/build_nav2_msgs.sh builds it)."""
    try:
        from bond.msg import Status
    except ImportError:
        return None
    return Status


class Bond:
    """One side of a bond on ``node`` (bondcpp ``Bond``: ``start``, ``break_bond``, ``is_formed``/``is_broken``).

    ``heartbeat_period`` is how often this side says it is alive; ``heartbeat_timeout`` how long it
    waits for the sister's word before it counts the bond broken. Callbacks run on ``node``'s executor.
    """

    def __init__(self, node, bond_id: str, heartbeat_period: float,
                 heartbeat_timeout: float = DEFAULT_HEARTBEAT_TIMEOUT_S,
                 connect_timeout: float = DEFAULT_CONNECT_TIMEOUT_S,
                 disconnect_timeout: float = DEFAULT_DISCONNECT_TIMEOUT_S,
                 on_broken: Optional[Callable[[], None]] = None, status=None) -> None:
        self._node, self.id, self.instance_id = node, bond_id, str(uuid.uuid4())
        self.heartbeat_period, self.heartbeat_timeout = float(heartbeat_period), float(heartbeat_timeout)
        self._connect_timeout, self._disconnect_timeout = float(connect_timeout), float(disconnect_timeout)
        self._on_broken = on_broken
        self._status = status_type() if status is None else status
        if self._status is None:
            raise RuntimeError('bond.msg.Status is not installed (run bash .ci/setup)')
        self._sm = BondStateMachine()
        self._lock = threading.Lock()
        self._timers: Dict[str, object] = {}
        self.sister_instance_id = ''
        # bondcpp's QoS: KeepLast(5) out, depth 100 in, reliable and volatile.
        self._pub = node.create_publisher(self._status, TOPIC, QoSProfile(depth=5))
        self._sub = node.create_subscription(self._status, TOPIC, self._on_status, QoSProfile(depth=100))
        self._started = False

    @property
    def state(self) -> str:
        """The state machine's state (WaitingForSister, Alive, AwaitSisterDeath, Dead)."""
        return self._sm.state

    def is_formed(self) -> bool:
        """The sister has been heard (bondcpp: no longer WaitingForSister)."""
        return self._sm.state != WAITING

    def is_broken(self) -> bool:
        """Dead: the sister died, went silent, or this side broke the bond and the sister answered."""
        return self._sm.state == DEAD

    def start(self) -> None:
        """Start the connect, publishing and disconnect timers (bondcpp ``Bond::start``)."""
        self._timer('connect', self._connect_timeout, lambda: self._fire_once('connect', CONNECT_TIMEOUT))
        self._timer('publish', self.heartbeat_period, self._do_publishing)
        self._started = True

    def break_bond(self) -> None:
        """Say this side is dead (bondcpp ``Bond::breakBond``): dying heartbeats until the sister answers."""
        with self._lock:
            if self._sm.state == DEAD:
                return
            actions = self._sm.fire(DIE)
        self._run(actions)
        self._publish(False)

    def destroy(self) -> None:
        """Break the bond, then drop the timers, publisher and subscription."""
        if self._started:
            self.break_bond()
        for name in list(self._timers):
            self._cancel(name)
        self._node.destroy_subscription(self._sub)
        self._node.destroy_publisher(self._pub)

    def _on_status(self, msg) -> None:
        # Only the sister's messages: same bond id, another instance (bondcpp Bond::bondStatusCB).
        if not self._started or msg.id != self.id or msg.instance_id == self.instance_id:
            return
        if not self.sister_instance_id:
            self.sister_instance_id = msg.instance_id
        with self._lock:
            actions = self._sm.fire(SISTER_ALIVE if msg.active else SISTER_DEAD)
            ack = not msg.active and self._sm.sister_died_first
        self._run(actions)
        if ack:
            self._publish(False)            # the immediate acknowledgement of the sister's death

    def _fire_once(self, timer: str, event: str) -> None:
        self._cancel(timer)
        with self._lock:
            actions = self._sm.fire(event)
        self._run(actions)

    def _run(self, actions: Tuple[str, ...]) -> None:
        for action in actions:
            if action == 'connected':
                self._cancel('connect')
                self._reset_heartbeat_timer()
            elif action == 'heartbeat':
                self._reset_heartbeat_timer()
            elif action == 'start_dying':
                self._cancel('heartbeat')
                self._timer('disconnect', self._disconnect_timeout,
                            lambda: self._fire_once('disconnect', DISCONNECT_TIMEOUT))
                self._timer('dead_publish', DEAD_PUBLISH_PERIOD_S, self._do_publishing)
            elif action == 'death':
                self._cancel('heartbeat')
                self._cancel('disconnect')
                if self._on_broken is not None:
                    self._on_broken()

    def _reset_heartbeat_timer(self) -> None:
        self._timer('heartbeat', self.heartbeat_timeout, lambda: self._fire_once('heartbeat', HEARTBEAT_TIMEOUT))

    def _do_publishing(self) -> None:
        state = self._sm.state
        if state in (WAITING, ALIVE):
            self._publish(True)
        elif state == AWAIT_SISTER_DEATH:
            self._publish(False)
        else:
            self._cancel('publish')
            self._cancel('dead_publish')

    def _publish(self, active: bool) -> None:
        msg = self._status()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        msg.id, msg.instance_id, msg.active = self.id, self.instance_id, active
        msg.heartbeat_timeout, msg.heartbeat_period = self.heartbeat_timeout, self.heartbeat_period
        self._pub.publish(msg)

    def _timer(self, name: str, period: float, callback: Callable[[], None]) -> None:
        self._cancel(name)
        self._timers[name] = self._node.create_timer(period, callback)

    def _cancel(self, name: str) -> None:
        timer = self._timers.pop(name, None)
        if timer is not None:
            self._node.destroy_timer(timer)
