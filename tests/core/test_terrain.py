"""Terrain as boxes: the features' heights and normals, height maps from files, the layout."""

import math

import numpy as np
import pytest

from drake_qmpc.core.terrain import Rough, Slope, Stairs, layout, rough_heights


def test_a_slope_rises_at_its_angle_holds_a_plateau_and_comes_down():
    m = layout(slopes=[Slope(angle=15.0, start=1.0, length=2.0, plateau=1.0)]).map()
    top = 2.0 * math.tan(math.radians(15.0))
    x = np.array([0.5, 1.5, 2.0, 3.5, 4.5, 6.5])
    tan = math.tan(math.radians(15.0))
    np.testing.assert_allclose(m.height(x, 0 * x), [0.0, 0.5 * tan, tan, top, 1.5 * tan, 0.0],
                               atol=1e-9)
    h, n = m.query(2.0, 0.0)
    assert math.degrees(math.acos(n[2])) == pytest.approx(15.0) and n[0] < 0  # faces -x, uphill +x
    _h, n = m.query(4.5, 0.0)
    assert n[0] > 0  # the way down
    # Outside its width, the flat ground.
    assert m.height(2.0, 2.0) == 0.0


def test_a_slope_turned_by_its_heading():
    m = layout(slopes=[Slope(angle=10.0, heading=90.0, start=1.0, length=1.0, plateau=0.0,
                             down=False)]).map()
    assert m.height(0.0, 1.5) == pytest.approx(0.5 * math.tan(math.radians(10.0)))
    assert m.height(1.5, 0.0) == 0.0


def test_stairs_go_up_by_their_rise_and_down_after_the_landing():
    m = layout(stairs=[Stairs(rise=0.08, run=0.25, count=5, start=1.0, landing=1.0)]).map()
    x = 1.0 + 0.25 * np.arange(5) + 0.125
    np.testing.assert_allclose(m.height(x, 0 * x), 0.08 * np.arange(1, 6))
    assert m.height(2.75, 0.0) == pytest.approx(0.4)  # the landing
    x_down = 3.25 + 0.25 * np.arange(4) + 0.125
    np.testing.assert_allclose(m.height(x_down, 0 * x_down), 0.08 * np.arange(4, 0, -1))
    assert m.height(4.5, 0.0) == 0.0


def test_rough_ground_from_a_seed_keeps_its_amplitude_and_the_ground_around_it():
    r = Rough(amplitude=0.03, tile=0.1, area=[1.0, 3.0, -0.5, 0.5], seed=4)
    h = rough_heights(r)
    assert h.shape == (20, 10) and abs(h.mean()) < 1e-12 and np.abs(h).max() == pytest.approx(0.03)
    assert not np.array_equal(h, rough_heights(Rough(**{**r.__dict__, "seed": 5})))
    built = layout(rough=[r])
    assert built.half_space_z < -0.03
    m = built.map()
    assert m.height(1.05, -0.45) == pytest.approx(h[0, 0])
    assert m.height(0.5, 0.0) == 0.0 and m.height(3.5, 2.0) == 0.0  # the flat slabs


def test_a_height_map_from_npy_and_png_files(tmp_path):
    field = np.outer(np.linspace(-0.02, 0.02, 30), np.ones(10))
    np.save(tmp_path / "h.npy", field)
    r = Rough(tile=0.1, area=[0.0, 3.0, 0.0, 1.0], file=str(tmp_path / "h.npy"))
    r.validate()
    h = rough_heights(r)
    assert h[0, 0] < h[-1, 0] and np.ptp(h) == pytest.approx(0.04)
    from matplotlib.image import imsave
    img = np.tile(np.linspace(0, 1, 30), (10, 1))  # brighter to the right (+x)
    imsave(tmp_path / "h.png", img, cmap="gray")
    h = rough_heights(Rough(amplitude=0.05, tile=0.1, area=[0.0, 3.0, 0.0, 1.0],
                            file=str(tmp_path / "h.png")))
    assert h[-1, 5] - h[0, 5] == pytest.approx(0.1, abs=0.01)


@pytest.mark.parametrize("feature, message", [
    (Slope(angle=50.0), "angle must be in (0, 40]"),
    (Stairs(count=0), "count must be an integer"),
    (Rough(tile=0.001), "tile must be in"),
    (Rough(file="/nonexistent.npy"), "no such height map"),
])
def test_bad_features_are_refused_naming_the_field(feature, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("]", r"\]")):
        feature.validate()
