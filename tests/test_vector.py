import numpy as np
import pytest

from hrl_from_scratch.envs import (
    NO_PACKET,
    RIGHT,
    TABLE2_LAYOUT,
    TABLE4_LAYOUT,
    Layout,
    Taxi1D,
    VectorTaxi,
    layouts_from_info,
    track_seeds,
)

LENGTHS = [4, 6, 6, 10, 15, 7]
STATE_KEYS = ("pos", "carrying", "packet", "base", "length", "elapsed", "cart0", "packet0")


def oracle_actions(info):
    """Shortest-path actions from the oracle's view (random-free; right when there is no packet)."""
    pos, carrying, packet, base = (info[k] for k in ("pos", "carrying", "packet", "base"))
    target = np.where(carrying, base, np.where(packet == NO_PACKET, pos + 1, packet))
    move = np.where(target < pos, 0, 1)
    return np.where(~carrying & (packet == pos), 2, np.where(carrying & (pos == base), 3, move))


@pytest.mark.parametrize("auto_reset", [False, True])
@pytest.mark.parametrize("start", ["on_base", "random"])
def test_vector_equals_single_envs_bit_for_bit(start, auto_reset):
    kw = dict(start=start, p_no_packet=0.2, delivery_reward=1.5, step_penalty=-0.03)
    vec = VectorTaxi(LENGTHS, auto_reset=auto_reset, seed=7, **kw)
    singles = [Taxi1D(L, **kw) for L in LENGTHS]
    seeds = track_seeds(7, len(LENGTHS))
    obs, info = vec.reset()
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=seeds[i])
        assert o.tobytes() == obs[i].tobytes() and inf["layout"] == vec.layouts[i]
    rng = np.random.default_rng(1)
    ended = {"term": 0, "trunc": 0}
    # mostly oracle moves, some random ones, so that deliveries, truncations and resets happen
    for _ in range(150):
        explore = rng.random(len(LENGTHS)) < 0.4
        actions = np.where(explore, rng.integers(4, size=6), oracle_actions(info))
        obs, reward, term, trunc, info = vec.step(actions)
        for i, env in enumerate(singles):
            if env.finished and not auto_reset:
                assert info["done"][i] and reward[i] == 0.0 and not term[i] and not trunc[i]
                continue
            o, r, te, tr, inf = env.step(int(actions[i]))
            assert (r, te, tr) == (reward[i], term[i], trunc[i])
            ended["term"] += te
            ended["trunc"] += tr
            if auto_reset and (te or tr):
                assert o.tobytes() == info["final_obs"][i].tobytes()
                assert all(inf[k] == info["final"][k][i] for k in ("pos", "carrying", "packet",
                                                                    "base"))
                o, inf = env.reset()
                assert info["reset"][i] and inf["layout"] == vec.layouts[i]
            assert o.tobytes() == obs[i].tobytes()
            assert all(inf[k] == info[k][i] for k in STATE_KEYS)
    assert ended["term"] >= 2 and ended["trunc"] >= 1, ended
    if auto_reset:
        assert not vec.done.any()


def test_finished_tracks_are_frozen_no_ops():
    vec = VectorTaxi(10, 2, seed=0)
    vec.reset(options={"layouts": [Layout(10, 1, 1, 2), TABLE4_LAYOUT]})
    for a in (RIGHT, 2, 0):
        obs, r, term, trunc, info = vec.step(np.array([a, RIGHT]))
    obs, r, term, trunc, info = vec.step(np.array([3, RIGHT]))
    assert term.tolist() == [True, False] and r[0] == pytest.approx(0.95)
    frozen = obs[0].copy()
    for _ in range(5):
        obs, r, term, trunc, info = vec.step(np.array([RIGHT, RIGHT]))
        assert obs[0].tobytes() == frozen.tobytes() and r[0] == 0.0
        assert not term[0] and not trunc[0] and info["done"].tolist() == [True, False]
        assert info["elapsed"][0] == 4 and info["pos"][0] == 1
    assert r[1] == -0.05 and info["pos"][1] == 9
    while not vec.done.all():
        obs, r, term, trunc, info = vec.step(np.array([0, 0]))
    assert trunc[1] and info["elapsed"][1] == 40


def test_each_episode_ends_exactly_once():
    vec = VectorTaxi([6, 8, 10], seed=2)
    vec.reset()
    ends = np.zeros(3, dtype=int)
    rng = np.random.default_rng(0)
    while not vec.done.all():
        _, _, term, trunc, _ = vec.step(rng.integers(4, size=3))
        ends += term | trunc
    assert ends.tolist() == [1, 1, 1]


def test_reset_options_replay_layouts_and_change_lengths():
    vec = VectorTaxi(10, 2, seed=0)
    obs, info = vec.reset(options={"layouts": [TABLE2_LAYOUT, None]})
    assert vec.layouts[0] == TABLE2_LAYOUT and layouts_from_info(info) == vec.layouts
    assert info["packet0"][0] == 7
    obs, info = vec.reset(options={"lengths": [6, 15]})
    assert info["length"].tolist() == [6, 15] and vec.max_steps.tolist() == [24, 60]
    assert [lay.length for lay in vec.layouts] == [6, 15]
    _, info = vec.reset(options={"layouts": [TABLE4_LAYOUT, TABLE4_LAYOUT], "lengths": [10, 10]})
    assert info["packet0"].tolist() == [NO_PACKET, NO_PACKET]


def test_seed_reproduces_and_reseeding_restarts_the_streams():
    def layouts(vec, n):
        out = []
        for _ in range(n):
            vec.reset()
            out += vec.layouts
        return out

    a = layouts(VectorTaxi(10, 4, seed=3), 5)
    assert a == layouts(VectorTaxi(10, 4, seed=3), 5)
    assert a != layouts(VectorTaxi(10, 4, seed=4), 5)
    vec = VectorTaxi(10, 4, seed=3)
    layouts(vec, 2)
    vec.reset(seed=3)
    assert vec.layouts == a[:4]


def test_batch_arrays_have_the_documented_shapes_and_types():
    vec = VectorTaxi(10, 5, seed=0)
    obs, info = vec.reset()
    assert obs.shape == (5, 4) and obs.dtype == np.float64
    obs, r, term, trunc, info = vec.step(np.zeros(5, dtype=np.int64))
    assert r.shape == (5,) and r.dtype == np.float64
    assert term.dtype == bool and trunc.dtype == bool and info["done"].dtype == bool
    assert all(v.shape == (5,) for v in info.values())
    info["pos"][0] = 99                  # returned arrays are copies, not the env's state
    assert vec.step(np.zeros(5, dtype=np.int64))[4]["pos"][0] != 99


@pytest.mark.parametrize("actions, match", [
    (np.zeros(3, dtype=np.int64), "shape"), (np.zeros(4), "integer"),
    (np.array([0, 1, 2, 4]), r"\[0, 3\]"), ([0, 1, 2, 3], "NumPy array"),
])
def test_invalid_actions_raise(actions, match):
    vec = VectorTaxi(6, 4, seed=0)
    vec.reset()
    with pytest.raises(ValueError, match=match):
        vec.step(actions)


@pytest.mark.parametrize("kwargs, name", [
    (dict(length=3), "length"), (dict(length=[6, 3]), r"length\[1\]"),
    (dict(length=[6, 6], num_envs=3), "num_envs"), (dict(length=6, num_envs=0), "num_envs"),
    (dict(length=[]), "length"), (dict(start="x"), "start"), (dict(auto_reset="yes"), "auto_reset"),
])
def test_bad_constructor_arguments_raise(kwargs, name):
    with pytest.raises(ValueError, match=name):
        VectorTaxi(**kwargs)


def test_bad_reset_options_raise():
    vec = VectorTaxi(10, 2, seed=0)
    with pytest.raises(ValueError, match="layouts"):
        vec.reset(options={"layouts": [TABLE2_LAYOUT]})
    with pytest.raises(ValueError, match=r"layouts'\]\[1\]"):
        vec.reset(options={"layouts": [None, Layout(6, 1, 1, 3)]})
    with pytest.raises(ValueError, match="options"):
        vec.reset(options={"length": [6, 6]})
    with pytest.raises(RuntimeError, match="reset"):
        VectorTaxi(10, 2, seed=0).step(np.zeros(2, dtype=np.int64))
