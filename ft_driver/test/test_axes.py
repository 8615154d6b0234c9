"""The axis-order/sign parameter: parsing, the 24 rotations, inverse and composition, and what
the map does to a wrench (pressing stays +z where the map says so)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ft_driver.axes import AxisMap

ROTATIONS = AxisMap.all_rotations()
MAPS = st.sampled_from(ROTATIONS)
VALS = st.floats(-1e3, 1e3)
WRENCH = st.tuples(VALS, VALS, VALS, VALS, VALS, VALS)


def test_there_are_24_distinct_rotations_all_with_determinant_one() -> None:
    assert len({str(m) for m in ROTATIONS}) == 24
    assert all(m.determinant() == 1 for m in ROTATIONS)


@pytest.mark.parametrize(('text', 'w', 'want'), [
    ('x,y,z', (1, 2, 3, 4, 5, 6), (1, 2, 3, 4, 5, 6)),
    ('-y,x,z', (1, 2, 3, 4, 5, 6), (-2, 1, 3, -5, 4, 6)),
    ('x,-y,-z', (1, 2, 3, 4, 5, 6), (1, -2, -3, 4, -5, -6)),
    (' +z , x, y', (1, 2, 3, 4, 5, 6), (3, 1, 2, 6, 4, 5))])
def test_documented_examples(text: str, w, want) -> None:
    assert AxisMap.parse(text).wrench(w) == want


@pytest.mark.parametrize('bad', ['x,y', 'x,y,z,x', 'x,x,z', 'x,y,w', '--x,y,z', 'xy,z,y', '',
                                 'x,y,-z', '-x,-y,-z', 'y,x,z'])
def test_bad_strings_and_reflections_are_refused(bad: str) -> None:
    with pytest.raises(ValueError, match='axes'):
        AxisMap.parse(bad)


@settings(deadline=None)
@given(MAPS)
def test_text_round_trip(m: AxisMap) -> None:
    assert AxisMap.parse(str(m)) == m


@settings(deadline=None)
@given(MAPS, WRENCH)
def test_inverse_undoes_the_map(m: AxisMap, w) -> None:
    assert m.inverse().wrench(m.wrench(w)) == pytest.approx(w)
    assert m.then(m.inverse()) == AxisMap.identity() == m.inverse().then(m)


@settings(deadline=None)
@given(MAPS, MAPS, WRENCH)
def test_composition_is_applying_one_after_the_other(a: AxisMap, b: AxisMap, w) -> None:
    assert a.then(b).wrench(w) == pytest.approx(b.wrench(a.wrench(w)))


@settings(deadline=None)
@given(MAPS, WRENCH)
def test_norms_are_kept_and_force_and_torque_map_alike(m: AxisMap, w) -> None:
    out = m.wrench(w)
    assert sum(v * v for v in out[:3]) == pytest.approx(sum(v * v for v in w[:3]))
    assert out[3:] == m.vector(w[3:])


@settings(deadline=None)
@given(MAPS, st.tuples(VALS, VALS, VALS), st.tuples(VALS, VALS, VALS))
def test_torque_handedness_is_kept(m: AxisMap, r, f) -> None:
    """A rotation keeps r x f = M: the map of the torque of a force is the torque of the mapped
    force (what a reflection would break)."""
    def cross(a, b):
        return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    assert m.vector(cross(r, f)) == pytest.approx(cross(m.vector(r), m.vector(f)), abs=1e-6)


@settings(deadline=None)
@given(MAPS, st.floats(0.1, 50.0))
def test_a_mount_read_through_its_own_map_gives_pressing_as_plus_z(m: AxisMap, fz: float) -> None:
    """The emulator turns a probe load into sensor axes with mount.inverse(); a driver whose
    ``axes`` equals the mount reads the load back: pressing (+z in the probe) reads +z."""
    sensor = m.inverse().wrench((0.0, 0.0, fz, 0.0, 0.0, 0.0))
    assert m.wrench(sensor) == pytest.approx((0.0, 0.0, fz, 0.0, 0.0, 0.0))
