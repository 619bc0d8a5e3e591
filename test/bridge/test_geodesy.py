"""Map frame <-> WGS84 (bridge geodesy): exact pymap3d conversion, 1 cm round trips."""
import math

import numpy as np
import pymap3d
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bpuav_planner.bridge.geodesy import Origin, OriginError, enu_to_geodetic, geodetic_to_enu

ZURICH = Origin(47.397742, 8.545594, 488.0)

coords = st.floats(-10000.0, 10000.0, allow_nan=False)
origins = st.builds(Origin, st.floats(-80.0, 80.0), st.floats(-179.0, 179.0), st.floats(-100.0, 3000.0))


@settings(max_examples=60, deadline=None)
@given(origins, st.lists(st.tuples(coords, coords, st.floats(0.0, 500.0)), min_size=1, max_size=8))
def test_round_trip_within_1cm_also_through_1e7_integers(origin, points):
    xyz = np.array(points)
    lat, lon, alt = enu_to_geodetic(xyz, origin)
    assert np.abs(geodetic_to_enu(lat, lon, alt, origin) - xyz).max() < 1e-4
    lat_i, lon_i = np.round(lat * 1e7) / 1e7, np.round(lon * 1e7) / 1e7   # what MISSION_ITEM_INT carries
    assert np.linalg.norm(geodetic_to_enu(lat_i, lon_i, alt, origin) - xyz, axis=1).max() < 0.01


def test_horizontal_position_is_the_tangent_plane_point_and_altitude_is_z():
    xyz = np.array([[3000.0, 4000.0, 120.0], [0.0, 0.0, 30.0]])
    lat, lon, alt = enu_to_geodetic(xyz, ZURICH)
    ref_lat, ref_lon, _ = pymap3d.enu2geodetic(xyz[:, 0], xyz[:, 1], 0.0 * xyz[:, 2], ZURICH.lat, ZURICH.lon,
                                               ZURICH.alt)
    np.testing.assert_array_equal(lat, ref_lat)
    np.testing.assert_array_equal(lon, ref_lon)
    np.testing.assert_array_equal(alt, xyz[:, 2])
    assert (lat[1], lon[1]) == pytest.approx((ZURICH.lat, ZURICH.lon), abs=1e-12)


def test_exact_method_differs_from_flat_earth_where_it_matters():
    # 5 km east at 47°: the geodesic distance back from the origin must be 5 km to < 1 mm (tangent plane).
    lat, lon, _ = enu_to_geodetic(np.array([[5000.0, 0.0, 0.0]]), ZURICH)
    e, n, u = pymap3d.geodetic2enu(lat[0], lon[0], ZURICH.alt, ZURICH.lat, ZURICH.lon, ZURICH.alt)
    assert math.hypot(e, n) == pytest.approx(5000.0, abs=0.01)
    assert u == pytest.approx(-5000.0 ** 2 / (2 * 6.38e6), rel=0.01)   # the curvature drop the altitude ignores


@pytest.mark.parametrize('args, field', [((91.0, 0.0), 'lat'), ((0.0, 181.0), 'lon'), ((math.nan, 0.0), 'lat'),
                                         ((0.0, 0.0, math.inf), 'alt'), (('47', 8.0), 'lat')])
def test_origin_rejects_bad_fields_by_name(args, field):
    with pytest.raises(OriginError, match=f'origin.{field}') as info:
        Origin(*args)
    assert info.value.field == field and isinstance(info.value, ValueError)


def test_origin_of_accepts_tuples():
    assert Origin.of((1.0, 2.0)) == Origin(1.0, 2.0, 0.0)
    assert Origin.of(ZURICH) is ZURICH
    with pytest.raises(OriginError, match='expected'):
        Origin.of((1.0, 2.0, 3.0, 4.0))
