"""Faults MAVSDK cannot produce, from a small pymavlink fake vehicle: every MISSION_ACK error code,
out-of-range requests, early ACKs, foreign systems; plus the protocol details seen by a vehicle."""
import numpy as np
import pytest
from pymavlink import mavutil

from bpuav_planner.bridge.geodesy import Origin
from bpuav_planner.bridge.mission import FILE_FRAME, MissionOptions, build_mission
from bpuav_planner.bridge.upload import (
    AckLost,
    MissionLink,
    MissionProtocolError,
    MissionRejected,
    MissionTimeout,
    UploadError,
    upload_mission,
)

M = mavutil.mavlink
# 8 items: home, takeoff, speed, 3 waypoints, the waypoint above the goal, land
PLAN = build_mission(np.array([[0, 0, 30.0], [100, 0, 30.0], [200, 100, 40.0], [300, 100, 0.0]]),
                     Origin(47.397742, 8.545594, 488.0), options=MissionOptions(autopilot='ardupilot'))
ERROR_CODES = sorted(code for code in M.enums['MAV_MISSION_RESULT']
                     if code not in (M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_RESULT_ENUM_END))


def upload(vehicle, **kwargs):
    kwargs = {'timeout': 0.3, 'retries': 1, **kwargs}
    return upload_mission(PLAN, f'udpout:127.0.0.1:{vehicle.port}', **kwargs)


def test_every_mav_mission_result_error_code_is_covered():
    assert ERROR_CODES == list(range(1, 16))


@pytest.mark.parametrize('code', ERROR_CODES)
def test_each_error_ack_to_the_count_becomes_a_named_error(fake_vehicle, code):
    vehicle = fake_vehicle('reject', code=code)
    name = M.enums['MAV_MISSION_RESULT'][code].name
    with pytest.raises(MissionRejected, match=rf'{name} \({code}\)') as info:
        upload(vehicle)
    assert (info.value.code, info.value.name) == (code, name)
    assert isinstance(info.value, UploadError)


def test_rejection_in_the_middle_names_the_code_and_progress(fake_vehicle):
    vehicle = fake_vehicle('reject', code=M.MAV_MISSION_INVALID_PARAM7, reject_after=3)
    with pytest.raises(MissionRejected, match=r'after 3 of 8 items: MAV_MISSION_INVALID_PARAM7 \(12\)'):
        upload(vehicle)


def test_out_of_range_request_is_a_protocol_error_and_the_transfer_is_cancelled(fake_vehicle):
    vehicle = fake_vehicle('out_of_range')
    with pytest.raises(MissionProtocolError, match=r'requested item seq 13, outside 0..7'):
        upload(vehicle)
    vehicle.close()
    acks = [m for m in vehicle.seen if m.get_type() == 'MISSION_ACK']
    assert [a.type for a in acks] == [M.MAV_MISSION_OPERATION_CANCELLED]


def test_an_accepting_ack_before_all_items_is_a_partial_upload(fake_vehicle):
    vehicle = fake_vehicle('early_accept')
    with pytest.raises(MissionProtocolError, match='after only 1 of 8 items.*partial upload'):
        upload(vehicle)


def test_a_vehicle_that_never_stops_requesting_is_given_up_on(fake_vehicle):
    vehicle = fake_vehicle('repeat')
    with pytest.raises(MissionProtocolError, match='made 17 requests for a 8-item mission'):
        upload(vehicle)


def test_silent_vehicle_times_out_after_the_retries(fake_vehicle):
    # It heartbeats, so unanswered COUNTs may be a lossy link: each transfer sends the COUNT
    # retries + 1 times, and the transfer is cancelled and begun again `restarts` (2) times.
    vehicle = fake_vehicle('silent')
    with pytest.raises(MissionTimeout, match=r'after 3 tries of 0.1 s \(after 3 transfers from MISSION_COUNT\)'):
        upload(vehicle, timeout=0.1, retries=2)
    vehicle.close()
    kinds = [m.get_type() for m in vehicle.seen if m.get_type() in ('MISSION_COUNT', 'MISSION_ACK')]
    assert kinds == (['MISSION_COUNT'] * 3 + ['MISSION_ACK']) * 3
    assert all(m.type == mavutil.mavlink.MAV_MISSION_OPERATION_CANCELLED for m in vehicle.seen
               if m.get_type() == 'MISSION_ACK')


def test_replies_from_another_system_are_ignored(fake_vehicle):
    vehicle = fake_vehicle('foreign')            # answers correctly, but as system 2
    with pytest.raises(MissionTimeout):
        upload(vehicle, target_system=1, timeout=0.1, retries=1)
    assert upload(vehicle, target_system=2).items == len(PLAN.items)


def test_what_the_vehicle_sees_targets_mission_type_and_int_items_for_legacy_requests(fake_vehicle):
    # A MAVLink 2 vehicle asking with the legacy MISSION_REQUEST (as ArduPilot does) gets MISSION_ITEM_INT,
    # as QGroundControl answers: float MISSION_ITEM would be float32 degrees, up to 0.2 m off here.
    vehicle = fake_vehicle('legacy')
    assert upload(vehicle).items == len(PLAN.items)
    vehicle.close()
    mission = [m for m in vehicle.seen if m.get_type().startswith('MISSION_')]
    assert all(m.get_srcSystem() == 255 and m.get_srcComponent() == M.MAV_COMP_ID_MISSIONPLANNER for m in mission)
    assert all((m.target_system, m.target_component, m.mission_type) == (1, 1, 0) for m in mission)
    assert mission[0].get_type() == 'MISSION_COUNT' and mission[0].count == len(PLAN.items)
    assert not [m for m in mission if m.get_type() == 'MISSION_ITEM']
    items = [m for m in mission if m.get_type() == 'MISSION_ITEM_INT']
    assert [m.seq for m in items] == list(range(len(PLAN.items)))
    for sent, got in zip(PLAN.items, items):
        assert (got.frame, got.command, got.x, got.y) == (sent.frame, sent.command, sent.lat_e7, sent.lon_e7)
    heartbeats = [m for m in vehicle.seen if m.get_type() == 'HEARTBEAT']
    assert heartbeats and heartbeats[0].type == M.MAV_TYPE_GCS
    assert all(m.get_msgbuf()[0] == 0xFD for m in mission)   # MAVLink 2 frames


def test_a_mavlink1_vehicle_gets_float_items_for_its_legacy_requests(fake_vehicle):
    vehicle = fake_vehicle('legacy_v1')
    assert upload(vehicle).items == len(PLAN.items)
    vehicle.close()
    items = [m for m in vehicle.seen if m.get_type() == 'MISSION_ITEM']
    assert [m.seq for m in items] == list(range(len(PLAN.items)))
    assert all(m.get_msgbuf()[0] == 0xFE for m in items)     # MAVLink 1 frames: no mission_type field
    for sent, got in zip(PLAN.items, items):
        assert (got.frame, got.command) == (FILE_FRAME[sent.frame], sent.command)
        assert (got.x, got.y) == (float(np.float32(sent.lat)), float(np.float32(sent.lon)))


def test_lost_final_ack_is_not_success_without_verification(fake_vehicle):
    vehicle = fake_vehicle('no_ack')
    with pytest.raises(AckLost, match='after item 7'):
        upload(vehicle, timeout=0.1, retries=1)


def test_download_errors_are_named(fake_vehicle):
    vehicle = fake_vehicle('silent')
    with MissionLink(f'udpout:127.0.0.1:{vehicle.port}', timeout=0.1, retries=0) as link:
        with pytest.raises(MissionTimeout, match='no MISSION_COUNT'):
            link.download()
