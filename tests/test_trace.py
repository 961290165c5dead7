import json
import re

import numpy as np
import pytest
from agentviz_examples import delivery_trace, spike, table3_trace, table5_trace

from hrl_from_scratch.agents.trace import Layout, Trace


def test_table3_derived_events():
    tr = table3_trace()
    assert tr.T == 14 and tr.n_layers == 2
    assert tr.layout == Layout(10, 1, 1, 7)
    assert tr.success
    assert tr.pickup_step == 6  # the pick at position 7
    assert tr.turn_steps.tolist() == [7]  # the first left after the pickup
    assert tr.edge_turn_steps.tolist() == []
    assert tr.base_pass_steps.tolist() == []  # starts on the base, ends dropping there


def test_table5_patrol_events():
    tr = table5_trace()
    assert not tr.success and tr.truncated
    assert tr.layout.packet is None and tr.pickup_step is None
    assert tr.turn_steps.tolist() == [8, 17]  # right edge (9), then left edge (0)
    assert tr.edge_turn_steps.tolist() == [8, 17]
    assert tr.base_pass_steps.tolist() == [6, 10]  # over the base at 7, both ways


def test_turns_skip_pick_and_drop_and_a_non_edge_turn_is_not_an_edge_turn():
    tr = delivery_trace(3, spike(8, 3))
    assert tr.turn_steps.tolist() == [4]  # right, right, right, pick, LEFT
    assert tr.edge_turn_steps.tolist() == []


def test_success_needs_the_drop_on_the_base_while_carrying():
    tr = delivery_trace(3, spike(8, 3))
    assert tr.success
    d = tr.to_dict()
    d["terminated"] = np.array(False)
    d["truncated"] = np.array(True)
    assert not Trace.from_dict(d).success
    d = tr.to_dict()
    d["layout"] = np.array([12, 5, 0, 3])  # the drop at cell 0 is no longer on the base
    assert not Trace.from_dict(d).success


def test_a_pick_on_an_empty_cell_is_not_the_pickup():
    tr = delivery_trace(3, spike(8, 3))
    d = tr.to_dict()
    d["actions"][1] = 2  # pick at cell 1, where no packet is seen
    assert Trace.from_dict(d).pickup_step == 3


@pytest.mark.parametrize("make", [table3_trace, table5_trace])
def test_dict_round_trip_through_npz_and_json(make, tmp_path):
    tr = make()
    path = tmp_path / "trace.npz"
    np.savez(path, **tr.to_dict())
    with np.load(path, allow_pickle=False) as f:
        back = Trace.from_dict(dict(f))
    from_json = Trace.from_dict(json.loads(json.dumps(tr.to_dict(as_lists=True))))
    for other in (back, from_json):
        assert other.layout == tr.layout
        assert other.terminated == tr.terminated and other.truncated == tr.truncated
        for name in ("positions", "observations", "actions", "has_packet", "z", "Q", "V",
                     "p_next_obs", "p_reward", "rewards"):
            np.testing.assert_array_equal(getattr(other, name), getattr(tr, name))


def test_optional_fields_may_be_none_and_round_trip():
    d = table3_trace().to_dict()
    for name in ("z", "p_next_obs", "p_reward"):
        del d[name]
    tr = Trace.from_dict(d)
    assert tr.z is None and tr.n_layers == 0 and tr.p_reward is None
    assert "z" not in tr.to_dict()


@pytest.mark.parametrize("name, value, message", [
    ("Q", np.zeros((14, 3)), "Q: expected shape (14, 4)"),
    ("z", np.zeros(14), "z: expected shape (14, any)"),
    ("V", np.zeros(13), "V: expected shape (14,), got (13,)"),
    ("actions", np.full(14, 4), "actions: expected integers in [0, 3]"),
    ("positions", np.full(14, 10), "positions: expected integers in [0, 9]"),
    ("observations", np.full((14, 4), 2), "observations: expected values in {0, 1}"),
    ("positions", np.ones(14), "positions: expected an integer array"),
    ("rewards", np.full(14, np.nan), "rewards: expected finite values"),
    ("terminated", 1, "terminated: expected a bool"),
    ("layout", (10, 1, 10, 7), "layout.cart: expected an integer in [0, 9]"),
])
def test_bad_fields_are_refused_by_name(name, value, message):
    fields = {k: getattr(table3_trace(), k) for k in Trace.__dataclass_fields__}
    fields[name] = value
    with pytest.raises(ValueError, match=re.escape(message)):
        Trace(**fields)


def test_layout_accepts_any_object_with_the_named_fields():
    class EnvLayout:  # e.g. the taxi env's own record, fields in another order
        cart, length, packet, base = 1, 10, None, 7
    fields = {k: getattr(table5_trace(), k) for k in Trace.__dataclass_fields__}
    fields["layout"] = EnvLayout()
    assert Trace(**fields).layout == Layout(10, 7, 1, None)
