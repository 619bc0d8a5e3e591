"""Connection strings and target ids, checked before any socket opens (bpuav_planner/bridge/link_settings.py)."""
import subprocess
import sys

import numpy as np
import pytest

from bpuav_planner.bridge.link_settings import (
    ConnectionStringError,
    UploadSettingError,
    check_target,
    parse_connection,
)


@pytest.mark.parametrize('text, kind', [('udpin:0.0.0.0:14550', 'udpin'), ('udpout:127.0.0.1:14550', 'udpout'),
                                        ('tcp:localhost:5760', 'tcp'), ('tcpin:127.0.0.1:5760', 'tcpin'),
                                        ('serial:/dev/ttyUSB0:921600', 'serial'), ('/dev/ttyACM0', 'serial')])
def test_connection_strings(text, kind):
    assert parse_connection(text)[0] == kind
    if kind == 'serial':
        assert parse_connection(text)[1].startswith('/dev/tty')


@pytest.mark.parametrize('text', ['', 'udp:1.2.3.4', 'udpin:127.0.0.1:70000', 'http://x', '/dev/ttyUSB0:fast',
                                  'udpout:127.0.0.1:'])
def test_bad_connection_strings_are_named_errors(text):
    with pytest.raises(ConnectionStringError, match='^connection:') as info:
        parse_connection(text)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize('system, component', [(None, None), (1, 1), (255, 0), (np.uint8(42), None), (None, 255)])
def test_target_ids_in_range_pass(system, component):
    check_target(system, component)


@pytest.mark.parametrize('system, component, field', [(0, None, 'target_system'), (256, None, 'target_system'),
                                                      (-1, 1, 'target_system'), (True, None, 'target_system'),
                                                      (1.0, None, 'target_system'), (1, -1, 'target_component'),
                                                      (1, 256, 'target_component'), (None, '1', 'target_component')])
def test_target_ids_out_of_range_name_the_field(system, component, field):
    with pytest.raises(UploadSettingError, match=f'^{field}: must be an integer in') as info:
        check_target(system, component)
    assert info.value.field == field and isinstance(info.value, ValueError)


def test_the_settings_load_without_pymavlink():
    # the CLI and the bridge node check these before an upload pulls pymavlink in
    code = ('import sys, bpuav_planner.bridge.link_settings as s; s.parse_connection("udpin:0.0.0.0:14550"); '
            'sys.exit(1 if "pymavlink" in sys.modules else 0)')
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0
