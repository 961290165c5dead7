import numpy as np
import pytest

from hrl_from_scratch.envs import (
    DROP,
    LEFT,
    NO_PACKET,
    PICK,
    RIGHT,
    TABLE2_LAYOUT,
    TABLE4_LAYOUT,
    Discrete,
    Layout,
    MultiBinary,
    Taxi1D,
    all_layouts,
    observation_code,
    start_cells,
)

TABLE3_POSITIONS = [1, 2, 3, 4, 5, 6, 7, 7, 6, 5, 4, 3, 2, 1, 1]
TABLE3_OBS = ["0000", "0000", "0000", "0000", "0000", "0000", "0100", "0000", "0000", "0000",
              "0000", "0000", "0000", "0010", "0110"]
TABLE3_ACTIONS = [1, 1, 1, 1, 1, 1, 2, 0, 0, 0, 0, 0, 0, 3]


def bits(obs):
    return "".join(str(int(b)) for b in obs)


def expected_bits(info):
    pos, L = info["pos"], info["length"]
    on_ground = info["packet"] == pos
    return [float(pos == 0), float(on_ground), float(info["base"] == pos), float(pos == L - 1)]


@pytest.mark.parametrize("start", ["on_base", "random"])
@pytest.mark.parametrize("length", [4, 7, 12])
def test_observation_bits_match_the_oracle_state_on_random_rollouts(start, length):
    rng = np.random.default_rng(length)
    env = Taxi1D(length, start=start, p_no_packet=0.2)
    seen_carried = 0
    for episode in range(30):
        obs, info = env.reset(seed=episode)
        done = False
        while not done:
            assert obs.tolist() == expected_bits(info)
            assert obs in env.observation_space
            if info["carrying"]:
                seen_carried += 1
                assert info["packet"] == NO_PACKET and obs[1] == 0.0   # never seen when carried
            obs, _, terminated, truncated, info = env.step(int(rng.integers(4)))
            done = terminated or truncated
        assert obs.tolist() == expected_bits(info)
    assert seen_carried > 0


def test_table2_layout_replays_table3():
    env = Taxi1D(10)
    obs, info = env.reset(options={"layout": TABLE2_LAYOUT})
    positions, observations, rewards = [info["pos"]], [bits(obs)], []
    for a in TABLE3_ACTIONS:
        obs, r, terminated, truncated, info = env.step(a)
        positions.append(info["pos"])
        observations.append(bits(obs))
        rewards.append(r)
    assert positions == TABLE3_POSITIONS
    # Table 3 prints 0000 for the first cell although the cart stands on the base (Fig. 25 and
    # Table 5 show the base bit): every later observation matches.
    assert observations[0] == "0010" and observations[1:] == TABLE3_OBS[1:]
    assert terminated and not truncated
    assert rewards == [-0.05] * 13 + [1.0 - 0.05]
    assert info["packet"] == 1 and not info["carrying"]


def test_delivery_reward_and_penalty_are_arguments():
    env = Taxi1D(10, delivery_reward=2.0, step_penalty=-0.1)
    env.reset(options={"base": 1, "cart": 1, "packet": 2})
    rewards = [env.step(a)[1] for a in (RIGHT, PICK, LEFT)]
    _, r, terminated, _, _ = env.step(DROP)
    assert rewards == [-0.1] * 3 and r == pytest.approx(1.9) and terminated


def test_edges_hold_and_pick_drop_rules():
    env = Taxi1D(5)
    obs, info = env.reset(options={"base": 1, "cart": 0, "packet": 4})
    assert bits(obs) == "1000"
    obs, _, _, _, info = env.step(LEFT)
    assert info["pos"] == 0 and bits(obs) == "1000"           # left edge holds
    obs, _, _, _, info = env.step(PICK)                        # nothing to pick here
    assert not info["carrying"] and info["packet"] == 4
    obs, _, term, _, info = env.step(DROP)                     # drop while empty: nothing
    assert not term and info["packet"] == 4
    for _ in range(4):
        obs, *_ , info = env.step(RIGHT)
    assert info["pos"] == 4 and bits(obs) == "0101"
    obs, *_, info = env.step(RIGHT)
    assert info["pos"] == 4 and bits(obs) == "0101"           # right edge holds
    obs, *_, info = env.step(PICK)
    assert info["carrying"] and bits(obs) == "0001"           # carried packet is not seen
    obs, *_, info = env.step(LEFT)
    obs, _, term, _, info = env.step(DROP)                     # drop off the base: on the ground
    assert not term and info["packet"] == 3 and bits(obs) == "0100"


def test_no_packet_episodes_end_only_by_truncation():
    env = Taxi1D(10, p_no_packet=1.0, max_steps=17)
    obs, info = env.reset(options={"layout": TABLE4_LAYOUT})
    assert info["layout"].packet is None and info["packet"] == NO_PACKET
    rng = np.random.default_rng(0)
    for t in range(1, 18):
        obs, r, terminated, truncated, info = env.step(int(rng.integers(4)))
        assert not terminated and truncated == (t == 17) and r == -0.05
    with pytest.raises(RuntimeError, match="reset"):
        env.step(RIGHT)
    obs, info = env.reset(seed=3)
    assert info["layout"].packet is None


def test_seeding_reproduces_episodes_exactly():
    def run(seed):
        env = Taxi1D(8, start="random", p_no_packet=0.3)
        rng = np.random.default_rng(99)
        out = [env.reset(seed=seed)[1]["layout"]]
        for _ in range(200):
            obs, r, te, tr, info = env.step(int(rng.integers(4)))
            out.append((obs.tobytes(), r, te, tr))
            if te or tr:
                out.append(env.reset()[1]["layout"])
        return out

    assert run(5) == run(5)
    assert run(5) != run(6)


@pytest.mark.parametrize("start", ["on_base", "random"])
@pytest.mark.parametrize("length", [4, 6, 10, 15])
def test_start_distribution_covers_exactly_the_documented_layouts(start, length):
    env = Taxi1D(length, start=start)
    env.reset(seed=0)
    drawn = {env.reset()[1]["layout"] for _ in range(3000)}
    assert drawn == set(all_layouts(length, start))
    for lay in drawn:
        assert lay.base in start_cells(length) and lay.packet != lay.base
        assert lay.cart == lay.base if start == "on_base" else lay.cart in start_cells(length)
    assert list(start_cells(10)) == [1, 2, 3] and list(start_cells(4)) == [1]


def test_p_no_packet_gives_about_that_share():
    env = Taxi1D(10, p_no_packet=0.25)
    env.reset(seed=1)
    share = np.mean([env.reset()[1]["layout"].packet is None for _ in range(4000)])
    assert abs(share - 0.25) < 0.03


def test_render_ansi_is_the_one_line_picture():
    env = Taxi1D(10, render_mode="ansi")
    env.reset(options={"layout": TABLE2_LAYOUT})
    assert env.render() == "| . BC . . . . . P . . |"
    for a in [RIGHT] * 6 + [PICK]:
        env.step(a)
    assert env.render() == "| . B . . . . . C+ . . |"
    with pytest.raises(ValueError, match="render_mode"):
        Taxi1D(10).render()


def test_observation_codes_follow_table2():
    env = Taxi1D(10)
    codes = []
    for cell in range(10):
        obs, _ = env.reset(options={"base": 1, "cart": cell, "packet": 7})
        codes.append(int(observation_code(obs)))
    assert codes == [1, 4, 0, 0, 0, 0, 0, 2, 0, 8]


@pytest.mark.parametrize("bad", [4, -1, 1.0, "left", None, True])
def test_invalid_actions_raise(bad):
    env = Taxi1D(6)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(bad)


def test_numpy_integer_actions_are_accepted():
    env = Taxi1D(6)
    env.reset(seed=0)
    env.step(np.int64(1))
    env.step(np.array(0))


@pytest.mark.parametrize("kwargs, name", [
    (dict(length=3), "length"), (dict(length=10.0), "length"), (dict(start="far"), "start"),
    (dict(p_no_packet=1.5), "p_no_packet"), (dict(max_steps=0), "max_steps"),
    (dict(render_mode="human"), "render_mode"),
])
def test_bad_constructor_arguments_raise(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Taxi1D(**kwargs)


@pytest.mark.parametrize("options, name", [
    ({"layout": Layout(10, 1, 1, 10)}, "packet"), ({"layout": Layout(10, 1, 1, 1)}, "packet"),
    ({"layout": Layout(6, 1, 1, 3)}, "length"), ({"base": 10, "cart": 1}, "base"),
    ({"base": 1, "cart": -1}, "cart"), ({"base": 1}, "options"), ({"speed": 2}, "options"),
])
def test_layouts_that_do_not_fit_raise(options, name):
    with pytest.raises(ValueError, match=name):
        Taxi1D(10).reset(options=options)


def test_stepping_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        Taxi1D(6).step(RIGHT)


def test_local_spaces():
    rng = np.random.default_rng(0)
    d, m = Discrete(4), MultiBinary(4)
    assert d.n == 4 and d.shape == () and m.shape == (4,) and m.n == 4
    assert all(d.sample(rng) in d for _ in range(20)) and 4 not in d and -1 not in d
    assert np.int64(3) in d and 2.0 not in d and True not in d
    assert all(m.sample(rng) in m for _ in range(20))
    assert np.array([0.0, 1.0, 0.0, 0.0]) in m
    assert np.array([0.0, 0.5, 0.0, 0.0]) not in m and np.zeros(3) not in m
    with pytest.raises(ValueError, match="rng"):
        d.sample(0)


def test_gymnasium_env_checker_and_make():
    gymnasium = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from hrl_from_scratch.envs import register_gymnasium

    env_id = register_gymnasium()
    assert env_id == "hrl_from_scratch/Taxi1D-v0" and register_gymnasium() == env_id
    env = gymnasium.make(env_id, length=8, render_mode="ansi")
    check_env(env.unwrapped)
    obs, info = env.reset(seed=11)
    ours = Taxi1D(8)
    obs2, info2 = ours.reset(seed=11)
    assert np.array_equal(obs, obs2) and info["layout"] == info2["layout"]
    for a in (RIGHT, RIGHT, PICK, LEFT):
        assert np.array_equal(env.step(a)[0], ours.step(a)[0])
    assert isinstance(env.render(), str)


def test_no_effect_marks_exactly_the_actions_that_leave_the_world_unchanged():
    from hrl_from_scratch.envs.taxi_rules import DROP, LEFT, PICK, RIGHT, no_effect, transition
    rng = np.random.default_rng(0)
    n = 2000
    length = rng.integers(4, 16, n)
    pos = rng.integers(0, length)
    carrying = rng.random(n) < 0.5
    packet = np.where(carrying, -1, rng.integers(0, length))
    base = rng.integers(0, length)
    action = rng.choice([LEFT, RIGHT, PICK, DROP], n)
    new = transition(pos, carrying, packet, base, length, action)
    unchanged = (new[0] == pos) & (new[1] == carrying) & (new[2] == packet)
    np.testing.assert_array_equal(no_effect(pos, carrying, packet, length, action), unchanged)
