"""The common part of the emulated vehicles: a udpin MAVLink endpoint with heartbeats and a poll loop.

The autopilots' mission servers built on it (ardupilot_vehicle.py, px4_vehicle.py) follow
their source function by function; this part is what both share. Loopback UDP only; every
thread stops on ``close()`` and waits at most 20 ms per poll.
"""
from __future__ import annotations

import math
import os
import socket
import threading
import time

os.environ.setdefault('MAVLINK20', '1')

import numpy as np  # noqa: E402
from pymavlink import mavutil  # noqa: E402

M = mavutil.mavlink


def free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def f32(value: float) -> float:
    return float(np.float32(value))


class MissionServer(threading.Thread):
    """A udpin pymavlink endpoint with a 1 Hz (``heartbeat_period``) HEARTBEAT and a 20 ms poll loop."""

    autopilot = M.MAV_AUTOPILOT_GENERIC

    def __init__(self, sysid=1, compid=1, heartbeat_period=1.0):
        super().__init__(daemon=True)
        self.port = free_udp_port()
        self.sysid, self.compid = sysid, compid
        self.conn = mavutil.mavlink_connection(f'udpin:127.0.0.1:{self.port}', source_system=sysid,
                                               source_component=compid)
        self.heartbeat_period = heartbeat_period
        self.stop = threading.Event()
        self.seen = []
        self.lock = threading.Lock()
        self._last_hb = -math.inf

    def now(self) -> float:
        return time.monotonic()

    def run(self):
        while not self.stop.is_set():
            if self.now() - self._last_hb >= self.heartbeat_period and self._peer_known():
                self.conn.mav.heartbeat_send(M.MAV_TYPE_QUADROTOR, self.autopilot, 0, 0, M.MAV_STATE_STANDBY)
                self._last_hb = self.now()
            msg = self.conn.recv_match(blocking=True, timeout=0.02)
            with self.lock:
                if msg is not None and msg.get_type() != 'BAD_DATA':
                    self.seen.append(msg)
                    self.handle(msg)
                self.update()

    def _peer_known(self) -> bool:
        # a udpin socket can only send once it heard someone (mavutil keeps the last sender)
        return bool(self.conn.clients)

    def for_us(self, msg) -> bool:
        return getattr(msg, 'target_system', 0) in (0, self.sysid) and \
            getattr(msg, 'target_component', 0) in (0, self.compid, M.MAV_COMP_ID_MISSIONPLANNER)

    def handle(self, msg):
        raise NotImplementedError

    def update(self):
        pass

    def close(self):
        self.stop.set()
        self.join(2.0)
        self.conn.close()
