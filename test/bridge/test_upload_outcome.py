"""What an upload reports (bpuav_planner/bridge/upload_outcome.py): names from the MAVLink enums, the error family."""
import pytest
from pymavlink import mavutil

from bpuav_planner.bridge.upload_outcome import (
    AckLost,
    MissionOutcomeUnknown,
    MissionRejected,
    MissionTimeout,
    UploadError,
    Vehicle,
    VehicleNotFound,
)

M = mavutil.mavlink


def test_a_rejection_names_its_result_code_and_the_stage():
    exc = MissionRejected(M.MAV_MISSION_NO_SPACE, 'after 0 of 52 items')
    assert (exc.code, exc.name) == (M.MAV_MISSION_NO_SPACE, 'MAV_MISSION_NO_SPACE')
    assert str(exc).startswith('vehicle rejected the mission after 0 of 52 items: MAV_MISSION_NO_SPACE (4): ')


def test_a_rejection_with_a_code_outside_the_enum_says_so():
    exc = MissionRejected(250, 'after 3 of 8 items')
    assert exc.name == 'unknown MAV_MISSION_RESULT 250' and 'not in the MAVLink enum' in str(exc)


def test_a_vehicle_is_named_by_its_ids_autopilot_and_type():
    v = Vehicle(42, 1, M.MAV_AUTOPILOT_PX4, M.MAV_TYPE_QUADROTOR, True)
    assert str(v) == '42/1 (MAV_AUTOPILOT_PX4, MAV_TYPE_QUADROTOR)'
    assert str(Vehicle(3, 1, 200, 250, False)) == '3/1 (200, 250)'


@pytest.mark.parametrize('error, parent', [(VehicleNotFound, MissionTimeout), (AckLost, MissionTimeout),
                                           (MissionOutcomeUnknown, AckLost), (MissionRejected, UploadError)])
def test_the_errors_nest_as_callers_catch_them(error, parent):
    # the CLI maps MissionOutcomeUnknown to exit 3 before the other UploadErrors (exit 1)
    assert issubclass(error, parent) and issubclass(error, UploadError) and issubclass(error, RuntimeError)
