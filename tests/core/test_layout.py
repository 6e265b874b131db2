"""The named layouts: blocks tile the vector, names are unique, the plant agrees."""

import numpy as np
import pytest

from drake_qmpc.core.layout import (
    LEG_REFERENCE,
    LOG_LAYOUTS,
    SOLVE_INFO,
    STATE,
    VectorLayout,
    plant_state_layout,
)
from tests.table1 import AddTable1


@pytest.mark.parametrize("layout", sorted(set(LOG_LAYOUTS.values()), key=lambda L: L.name))
def test_blocks_tile_the_vector_and_name_every_entry(layout):
    covered = np.zeros(layout.size, int)
    for sl in layout.blocks.values():
        covered[sl] += 1
    assert np.all(covered == 1)
    assert len(layout.columns) == layout.size == len(set(layout.columns))


def test_plant_state_layout_of_any_joint_count():
    L = plant_state_layout([f"j{i}" for i in range(8)])
    assert (L.size, L.q, L.w, L.qd) == (29, slice(7, 15), slice(15, 18), slice(21, 29))
    assert L.columns[7] == "j0" and L.columns[-1] == "j7_dot"
    x = np.arange(L.size, dtype=float)
    np.testing.assert_array_equal(L.unpack(x)["v"], [18.0, 19.0, 20.0])


def test_the_quadruped_layouts():
    assert (STATE.size, STATE.q, STATE.v) == (37, slice(7, 19), slice(22, 25))
    assert LEG_REFERENCE.size == 52 and LEG_REFERENCE.stance == slice(48, 52)
    assert SOLVE_INFO.size == 10 and SOLVE_INFO.columns[4] == "n_solves"


def test_the_plant_has_the_state_layout():
    plant = AddTable1().plant
    names = plant.GetStateNames(add_model_instance_prefix=False)
    assert len(names) == STATE.size
    # Drake names joint coordinates "<joint>_q" / "<joint>_w" or "_v" per dof.
    for i, joint in enumerate(STATE.columns[STATE.q]):
        assert names[STATE.q.start + i].startswith(joint)
    for i, joint in enumerate(STATE.columns[STATE.q]):
        assert names[STATE.qd.start + i].startswith(joint)


def test_bad_layouts_are_refused():
    with pytest.raises(ValueError, match="unique"):
        VectorLayout("v", [("a", ("x",)), ("b", ("x",))])
    with pytest.raises(ValueError, match="taken"):
        VectorLayout("v", [("a", ("x",)), ("a", ("y",))])


def test_the_index_of_a_one_entry_block():
    L = VectorLayout("v", [("a", ("a0", "a1")), ("b", ("b0",))])
    assert L.index("b") == 2
    x = np.arange(3.0)
    assert x[L.index("b")] == 2.0 and np.ndim(x[L.index("b")]) == 0
    for block in ("a", "c"):
        with pytest.raises(ValueError, match=f"{block!r} is not a block of one entry"):
            L.index(block)
