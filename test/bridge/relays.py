"""UDP relays GCS <-> vehicle on 127.0.0.1 that drop datagrams by a rule: seeded random, periodic, or chosen.

Each relay binds a front socket (the bridge connects to ``port``) and forwards to the
vehicle's port; the first datagram from the front names the GCS. Every wait is bounded by
a 20 ms select, and the thread stops on ``close()``.
"""
from __future__ import annotations

import random
import select
import socket
import threading

#: MAVLink message ids of the mission protocol (COUNT, REQUEST_INT, ITEM_INT, ACK, ...).
MISSION_IDS = {39, 40, 43, 44, 47, 51, 73}


def mavlink_msgid(packet: bytes) -> int:
    """The message id of a MAVLink 2 or 1 frame, -1 for anything else."""
    if len(packet) > 10 and packet[0] == 0xFD:
        return packet[7] | packet[8] << 8 | packet[9] << 16
    if len(packet) > 6 and packet[0] == 0xFE:
        return packet[5]
    return -1


class UdpRelay(threading.Thread):
    """The forwarding loop; a subclass says which datagrams pass (``passes``) and calls ``start()``."""

    def __init__(self, vehicle_port: int):
        super().__init__(daemon=True)
        self.vehicle = ('127.0.0.1', vehicle_port)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(('127.0.0.1', 0))
        self.port = self.front.getsockname()[1]
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(('127.0.0.1', 0))
        self.gcs = None
        self.stop = threading.Event()

    def passes(self, direction: str, packet: bytes) -> bool:
        """Whether ``packet`` going ``direction`` ('up' GCS -> vehicle, 'down') is forwarded."""
        raise NotImplementedError

    def run(self):
        while not self.stop.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.02)
            for sock in ready:
                try:
                    packet, addr = sock.recvfrom(65536)
                except OSError:
                    continue
                if sock is self.front:
                    self.gcs = addr
                    if self.passes('up', packet):
                        self.back.sendto(packet, self.vehicle)
                elif self.gcs is not None and self.passes('down', packet):
                    self.front.sendto(packet, self.gcs)

    def close(self):
        self.stop.set()
        self.join(2.0)
        self.front.close()
        self.back.close()


class RandomLossRelay(UdpRelay):
    """Drops each datagram with probability ``loss`` per direction.

    One ``random.Random(seed)`` per direction, so a run is reproducible given the
    packet order. Every datagram is subject to loss (heartbeats too), as on a
    real radio link. Counts what it forwarded and dropped.
    """

    def __init__(self, vehicle_port, loss=0.2, seed=0):
        super().__init__(vehicle_port)
        self.loss = loss
        self.rng = {'up': random.Random(seed * 2 + 1), 'down': random.Random(seed * 2 + 2)}
        self.forwarded = {'up': 0, 'down': 0}
        self.dropped = {'up': 0, 'down': 0}
        self.start()

    def passes(self, direction, packet):
        if self.rng[direction].random() < self.loss:
            self.dropped[direction] += 1
            return False
        self.forwarded[direction] += 1
        return True


class LossyRelay(UdpRelay):
    """Drops mission packets by a fixed rule: a deterministic fraction 1/period.

    Packet k (1-based, counted per direction over mission-protocol packets only, so
    heartbeat timing does not shift the count) is dropped when ``k % period == phase``.
    """

    def __init__(self, vehicle_port, period=4, phase=2):
        super().__init__(vehicle_port)
        self.period, self.phase = period, phase
        self.counts = {'up': 0, 'down': 0}
        self.dropped = {'up': 0, 'down': 0}
        self.start()

    def passes(self, direction, packet):
        if mavlink_msgid(packet) not in MISSION_IDS:
            return True
        self.counts[direction] += 1
        if self.counts[direction] % self.period == self.phase:
            self.dropped[direction] += 1
            return False
        return True


class DropRelay(UdpRelay):
    """Drops chosen datagrams: ``drop`` holds (direction, msgid, k) triples, meaning "the k-th
    (1-based) message with this id going ``direction``"."""

    def __init__(self, vehicle_port, drop):
        super().__init__(vehicle_port)
        self.drop = set(drop)
        self.counts = {}
        self.dropped = []
        self.start()

    def passes(self, direction, packet):
        key = (direction, mavlink_msgid(packet))
        self.counts[key] = self.counts.get(key, 0) + 1
        if key + (self.counts[key],) in self.drop:
            self.dropped.append(key + (self.counts[key],))
            return False
        return True


class FilterRelay(UdpRelay):
    """Drops the datagrams ``drop(direction, packet)`` picks, for rules a count cannot express
    (say, "the vehicle's OPERATION_CANCELLED"); records what it dropped."""

    def __init__(self, vehicle_port, drop):
        super().__init__(vehicle_port)
        self.drop = drop
        self.dropped = []
        self.start()

    def passes(self, direction, packet):
        if self.drop(direction, packet):
            self.dropped.append((direction, mavlink_msgid(packet)))
            return False
        return True
