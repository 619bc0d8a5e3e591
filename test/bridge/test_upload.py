"""Upload over MAVLink 2 against MAVSDK's MissionRawServer (a real vehicle-side implementation)."""
import math
from dataclasses import replace

import numpy as np
import pytest
from pymavlink import mavutil

from bpuav_planner.bridge.geodesy import Origin
from bpuav_planner.bridge.mission import MissionItem, MissionOptions, build_mission
from bpuav_planner.bridge.upload import (
    MissionLink,
    MissionTimeout,
    UploadError,
    VerificationError,
    items_match,
    upload_mission,
    verify_mission,
)

ORIGIN = Origin(47.397742, 8.545594, 488.0)
PATH = np.column_stack([np.arange(12) * 100.0, np.r_[0, 1, 2, 3, 3, 3, 2, 1, 1, 2, 3, 4] * 100.0,
                        np.r_[45.8, 45.8, 60, 60, 52, 30, 30, 41, 41, 41, 20, 0]])
UHPS = np.array([[300.0, 300.0, 0.0]])


def plan_for(autopilot, path=PATH):
    return build_mission(path, ORIGIN, UHPS, MissionOptions(autopilot=autopilot, hover_time=15.0))


def same_as_received(sent: MissionItem, got) -> bool:
    """MAVSDK's MissionItem (x, y int 1e-7 deg) against what MISSION_ITEM_INT carried."""
    return items_match(sent, MissionItem(got.seq, got.frame, got.command, got.current, got.autocontinue,
                                         got.param1, got.param2, got.param3, got.param4, got.x / 1e7,
                                         got.y / 1e7, got.z)) and got.current == sent.current \
        and got.mission_type == 0


def test_mavlink2_dialect_is_loaded():
    assert mavutil.mavlink.WIRE_PROTOCOL_VERSION == '2.0'


@pytest.mark.parametrize('autopilot', ['ardupilot', 'px4'])
def test_vehicle_receives_exactly_the_items_sent(mavsdk_vehicle, autopilot):
    plan = plan_for(autopilot)
    report = upload_mission(plan, f'udpout:127.0.0.1:{mavsdk_vehicle.port}', timeout=0.5)
    assert report.items == len(plan.items) and report.retransmissions == 0 and not report.verified
    assert mavsdk_vehicle.received.wait(2.0)
    got = mavsdk_vehicle.items
    assert len(got) == len(plan.items)
    assert all(same_as_received(a, b) for a, b in zip(plan.items, got))
    assert (got[0].command == 16) == (autopilot == 'ardupilot')


@pytest.mark.parametrize('autopilot', ['ardupilot', 'px4'])
def test_verification_downloads_the_mission_back(mavsdk_vehicle, autopilot):
    plan = plan_for(autopilot)
    report = upload_mission(plan, f'udpout:127.0.0.1:{mavsdk_vehicle.port}', timeout=0.5, verify=True)
    assert report.verified
    with MissionLink(f'udpout:127.0.0.1:{mavsdk_vehicle.port}', timeout=0.5) as link:
        down = link.download()
    assert [it.command for it in down] == [it.command for it in plan.items]


def test_udpin_waits_for_the_vehicle_heartbeat(mavsdk_vehicle, udp_port):
    # The GCS listens; MAVSDK is told to send to it (udpout from the vehicle side).
    port = udp_port
    assert int(mavsdk_vehicle.mavsdk.add_any_connection(f'udpout://127.0.0.1:{port}')) == 0
    report = upload_mission(plan_for('px4'), f'udpin:127.0.0.1:{port}', timeout=1.5, retries=1)
    assert report.items == len(plan_for('px4').items)


def test_no_vehicle_times_out_fast_with_a_clear_error(udp_port):
    with pytest.raises(MissionTimeout, match=r'no MISSION_REQUEST for MISSION_COUNT from vehicle 1/1 .* '
                                             r'after 3 tries of 0.1 s') as info:
        upload_mission(plan_for('px4'), f'udpout:127.0.0.1:{udp_port}', target_system=1, timeout=0.1, retries=2)
    assert 'transfers' not in str(info.value)       # never heard: no restarts, 0.3 s in all


def test_no_vehicle_on_udpin_times_out_waiting_for_its_heartbeat(udp_port):
    with pytest.raises(MissionTimeout, match='no HEARTBEAT from vehicle 1/1'):
        upload_mission(plan_for('px4'), f'udpin:127.0.0.1:{udp_port}', target_system=1, timeout=0.1, retries=1)


def test_lossy_link_retries_still_succeed(mavsdk_vehicle, lossy_relay):
    # A quarter of all mission packets lost in each direction (every 4th, from the 2nd on); the
    # GCS timeout is above MAVSDK's own 0.5 s re-request timer, so neither side starves the other.
    relay = lossy_relay(mavsdk_vehicle.port, period=4, phase=2)
    plan = build_mission(PATH[-6:] - [PATH[-6, 0], PATH[-6, 1], 0], ORIGIN,
                         options=MissionOptions(autopilot='px4'))
    report = upload_mission(plan, f'udpout:127.0.0.1:{relay.port}', timeout=0.6, retries=3, verify=True)
    assert report.verified and report.retransmissions > 0
    assert relay.dropped['up'] > 0 and relay.dropped['down'] > 0
    assert mavsdk_vehicle.received.wait(2.0)
    assert all(same_as_received(a, b) for a, b in zip(plan.items, mavsdk_vehicle.items))


def test_verify_mission_compares_everything_but_the_home_slot():
    plan = plan_for('ardupilot')
    moved_home = [replace(plan.items[0], lat=0.0)] + list(plan.items[1:])
    verify_mission(plan.items, moved_home, home_at_seq0=True)
    with pytest.raises(VerificationError, match='item 0 differs'):
        verify_mission(plan.items, moved_home, home_at_seq0=False)
    wrong_alt = list(plan.items[:3]) + [replace(plan.items[3], alt=1.0)] + list(plan.items[4:])
    with pytest.raises(VerificationError, match='item 3 differs'):
        verify_mission(plan.items, wrong_alt, home_at_seq0=True)
    with pytest.raises(VerificationError, match='downloaded 2 items'):
        verify_mission(plan.items, list(plan.items[:2]), home_at_seq0=True)
    assert issubclass(VerificationError, UploadError)
    nan_item = plan.items[1]
    assert math.isnan(nan_item.param4) and items_match(nan_item, nan_item)
