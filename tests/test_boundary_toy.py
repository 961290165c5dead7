"""Tests of the boundary toy: data, its word structure and rule, the metric, the readout's
gradient, and that a short training lowers the next-symbol loss."""

import numpy as np
import pytest
from tool_module import load_tool

from hrl_from_scratch.core.gradcheck import TOL_STEP, check_function
from hrl_from_scratch.tasks.boundary_toy import (
    VOCAB,
    WORDS,
    Readout,
    boundary_f1,
    make_batch,
    mean_by_position,
    next_word,
    train,
    word_positions,
)


def parse(symbols):
    """Split a stream into words left to right (no word is a prefix of another, so at most one
    matches); return the end flags and the word indices of the complete words."""
    ends, ids, t = np.zeros(len(symbols), bool), [], 0
    while t < len(symbols):
        rest = tuple(symbols[t:])
        match = [k for k, w in enumerate(WORDS) if rest[:len(w)] == w]
        if not match:  # the stream is cut inside a word
            assert any(w[:len(rest)] == rest for w in WORDS), (t, rest[:4])
            break
        assert len(match) == 1
        ends[t + len(WORDS[match[0]]) - 1] = True
        ids.append(match[0])
        t += len(WORDS[match[0]])
    return ends, ids


@pytest.mark.parametrize("rule", ["iid", "sum"])
def test_batch_is_words_with_their_ends(rule):
    data = make_batch(np.random.default_rng(0), 5, 30, rule=rule)
    assert data.x.shape == (30, 5, VOCAB) and data.target.shape == (30, 5)
    sym = data.x.argmax(-1)
    assert np.all(data.x.sum(-1) == 1.0)
    assert np.array_equal(sym[1:], data.target[:-1])
    for b in range(5):
        stream = np.concatenate([sym[:, b], data.target[-1:, b]])
        assert np.array_equal(parse(stream)[0][:-1], data.ends[:, b])
    assert 0.2 < data.ends.mean() < 0.4


def test_only_the_last_symbol_tells_a_word_from_its_partner():
    """Each word shares all but its last symbol with another; no word is a prefix of another;
    every last symbol also occurs inside or at the start of a word, so no symbol marks an end."""
    for w in WORDS:
        assert sum(v[:-1] == w[:-1] for v in WORDS) == 2
        assert not any(v != w and v[:len(w)] == w for v in WORDS)
    inner = {s for w in WORDS for s in w[:-1]}
    assert all(w[-1] in inner for w in WORDS)


def test_sum_rule():
    rng = np.random.default_rng(1)
    assert next_word(rng, [2, 3], 4, "sum", 1.0) == 1
    assert next_word(rng, [0, 1, 1], 4, "sum", 1.0) == 2
    data = make_batch(np.random.default_rng(2), 20, 200, rule="sum")
    sym = np.concatenate([data.x.argmax(-1), data.target[-1:]])
    follows = [ids[n] == (ids[n - 1] + ids[n - 2]) % 4
               for b in range(20) for ids in [parse(sym[:, b])[1]] for n in range(2, len(ids))]
    assert abs(np.mean(follows) - (0.8 + 0.2 / 4)) < 0.03


def test_boundary_f1():
    ends = np.array([0, 1, 0, 1, 0, 1], bool)
    assert boundary_f1(ends.astype(float), ends) == (1.0, 1.0, 1.0)
    p, r, f1 = boundary_f1(np.array([0, 1, 1, 0, 0, 0.0]), ends)
    assert (p, r) == (0.5, 1 / 3) and np.isclose(f1, 0.4)
    assert boundary_f1(np.zeros(6), ends)[2] == 0.0
    assert boundary_f1(np.roll(ends, 1).astype(float), ends)[2] == 0.0  # exact: one step late
    with pytest.raises(ValueError, match="z"):
        boundary_f1(np.zeros(5), ends)


@pytest.mark.parametrize("n_hidden", [0, 3])
def test_readout_gradient(n_hidden):
    rng = np.random.default_rng(3)
    ro = Readout(4, VOCAB, rng, n_hidden)
    for k in ro.params:
        ro.params[k] = rng.normal(size=ro.params[k].shape)
    feat, target = rng.normal(size=(3, 2, 4)), rng.integers(0, VOCAB, size=(3, 2))
    _, dfeat, grads = ro.loss_and_grad(feat, target)
    assert set(grads) == set(ro.params)
    rows = check_function("readout", lambda: ro.loss_and_grad(feat, target)[0],
                          {"feat": feat, **ro.params}, {"feat": dfeat, **grads}, TOL_STEP)
    assert all(r.passed for r in rows), rows


def test_bad_arguments():
    with pytest.raises(ValueError, match="batch"):
        make_batch(np.random.default_rng(0), 0, 10)
    with pytest.raises(ValueError, match="rng"):
        make_batch(0, 2, 10)
    with pytest.raises(ValueError, match="rule"):
        make_batch(np.random.default_rng(0), 2, 10, rule="markov")
    with pytest.raises(ValueError, match="z_penalty"):
        train(updates=1, z_penalty=-1.0, progress=False)
    with pytest.raises(ValueError, match="penalty_warmup"):
        train(updates=1, penalty_warmup=-1, progress=False)
    with pytest.raises(ValueError, match="n_hidden"):
        Readout(4, VOCAB, np.random.default_rng(0), -1)


def test_short_training_lowers_the_loss():
    """60 updates of the default recipe on short sequences: the loss falls well below its start
    (ln 5 = 1.61 for a uniform guess); the 3-seed F1 is in tools/m3lstm_targets.py."""
    model, _, hist = train(seed=0, updates=60, batch=16, T=20, progress=False)
    first, last = np.mean(hist["loss"][:5]), np.mean(hist["loss"][-10:])
    assert first > 1.4 and last < first - 0.6
    assert model.L == 2 and not model.has_z(2) and 0.0 <= hist["rate"][-1] <= 1.0


def test_layer_two_sees_only_what_z1_lets_through():
    """The toy's premise: layer 2 updates only where z^1 fires, so with z^1 = 0 everywhere its
    h^2 stays at the initial state whatever the input; with z^1 firing it follows the input."""
    from hrl_from_scratch.core.gradcheck import randomize_params
    from hrl_from_scratch.rnn.m3lstm import M3LSTM

    rng = np.random.default_rng(4)
    model = randomize_params(M3LSTM(VOCAB, (3, 4), rng, gating="discrete",
                                    top_indicator=False), rng)
    x = make_batch(rng, 3, 12).x
    quiet = (np.zeros((12, 3, 1)), np.zeros((12, 3, 1)))
    fires = (np.tile(np.arange(12) % 3 == 2, (3, 1)).T[..., None].astype(float), quiet[1])
    assert np.array_equal(model.forward(x, z_given=quiet)[0].h[1], np.zeros((12, 3, 4)))
    h2 = model.forward(x, z_given=fires)[0].h[1]
    assert np.array_equal(h2[3], h2[4]) and not np.allclose(h2[2], h2[5])


def test_firing_by_position_counts_given_indicators():
    """A model that fires exactly at the ends gives 1.0 at every (first symbol, last position)
    and 0.0 elsewhere; checked with a 1-layer stand-in whose z^1 is the true end flags."""
    from hrl_from_scratch.tasks.boundary_toy import firing_by_position

    class Oracle:
        input_size = VOCAB

        def forward(self, x, slope):
            data = make_batch(np.random.default_rng(7), x.shape[1], x.shape[0])
            assert np.array_equal(data.x, x)
            return type("Out", (), {"z": (data.ends[..., None].astype(float),)})(), None

    where = firing_by_position(Oracle(), 1.0, seed=7, batch=4, T=30)
    ends = {(w[0], len(w) - 1) for w in WORDS}
    assert where and all(v == (1.0 if k in ends else 0.0) for k, v in where.items())


def test_fresh_rule_first_symbol_from_the_two_last_ends():
    """Rule "fresh": words (0 2 e) and (1 3 2 e), e uniform; with p_rule = 1 the first symbol
    is ((e_{n-1} + e_{n-2}) mod 4) // 2; no symbol occurs only at ends."""
    from hrl_from_scratch.tasks.boundary_toy import FRESH_WORDS, vocab_of

    assert vocab_of("fresh") == 4 and len(FRESH_WORDS) == 8
    assert {w[-1] for w in FRESH_WORDS} <= {s for w in FRESH_WORDS for s in w[:-1]}
    data = make_batch(np.random.default_rng(9), 6, 80, rule="fresh", p_rule=1.0)
    sym = np.concatenate([data.x.argmax(-1), data.target[-1:]])
    ends_seen = []
    for b in range(6):
        t, seen = 0, []
        while t < 81 and t + (4 if sym[t, b] else 3) <= 81:
            w = tuple(sym[t:t + (4 if sym[t, b] else 3), b])
            assert w in FRESH_WORDS
            if len(seen) >= 2:
                assert w[0] == ((seen[-1][-1] + seen[-2][-1]) % 4) // 2
            seen.append(w)
            t += len(w)
            assert data.ends[t - 1, b] if t - 1 < 80 else True
        ends_seen += [w[-1] for w in seen]
    assert set(ends_seen) == {0, 1, 2, 3}


def test_top_down_off_holds_U_td_at_zero():
    """top_down=False: layer 1's top-down weights start at 0 and stay there through training,
    while the other weights move; top_down=True leaves them to the optimiser."""
    off, _, _ = train(seed=0, updates=3, batch=4, T=10, top_down=False, progress=False)
    on, _, _ = train(seed=0, updates=3, batch=4, T=10, progress=False)
    assert not np.any(off.params["U_td1"]) and np.any(on.params["U_td1"])
    assert not np.array_equal(off.params["W1"], on.params["W1"])


def test_oracle_patterns_move_the_ends():
    pattern = load_tool("boundary_oracle").pattern
    ends = np.array([[0, 0], [1, 0], [0, 1], [0, 0], [1, 1]], dtype=bool)
    assert np.array_equal(pattern(ends, "0"), ends)
    assert np.array_equal(pattern(ends, "-1"), [[1, 0], [0, 1], [0, 0], [1, 1], [0, 0]])
    assert np.array_equal(pattern(ends, "+1"), [[0, 0], [0, 0], [1, 0], [0, 1], [0, 0]])
    assert np.all(pattern(ends, "all") == 1) and not np.any(pattern(ends, "none"))


def test_oracle_trains_with_the_given_indicator_and_reads_dL_dz():
    """train_given never uses the indicator's weights (z^1 is given), and the straight-through
    view has one mean per (first symbol, position) of the toy's words."""
    oracle = load_tool("boundary_oracle")
    model, head = oracle.train_given(0, "0", top_down=False, readout_hidden=0, updates=2,
                                     batch=4, T=12)
    assert not np.any(model.params["U_td1"])
    data = make_batch(np.random.default_rng(1), 6, 30)
    loss, _, dz = oracle.loss_and_backward(model, head, data, oracle.pattern(data.ends, "0"))
    assert np.isfinite(loss) and dz.shape == (30, 6) and np.any(dz)
    view = mean_by_position(dz, data)
    assert set(view) == {(w[0], k) for w in WORDS for k in range(len(w))}


def test_lr_final_decays_the_step_to_it():
    """lr_final: the learning rate falls linearly from lr at the first update to lr_final at the
    last, so with lr_final = 0 the last update moves nothing: two updates end where one does."""
    kw = dict(seed=3, batch=4, T=10, lr_final=0.0, progress=False)
    one, _, _ = train(updates=1, **kw)
    two, _, _ = train(updates=2, **kw)
    const, _, _ = train(updates=2, **{**kw, "lr_final": None})
    for k in one.params:
        assert np.array_equal(one.params[k], two.params[k]), k
    assert not all(np.array_equal(one.params[k], const.params[k]) for k in one.params)
    with pytest.raises(ValueError, match="lr_final"):
        train(updates=1, batch=2, T=4, lr_final=-1.0, progress=False)


def test_switch_off_view_reads_the_first_order_change():
    """switch_off_view: one entry per class of steps that fire; its first-order term is the
    directional derivative of the loss along "switch these firings off" (checked by a small
    finite step along it), and the cost saved is z_penalty times the share of steps switched."""
    from hrl_from_scratch.tasks.boundary_switch_off import loss_and_backward, switch_off_view

    model, head, _ = train(seed=1, updates=3, batch=4, T=12, rule="fresh", p_rule=1.0,
                           top_down=False, readout_hidden=0, progress=False)
    model.params["b1"][-1] = 0.5  # make z^1 fire on some steps
    data = make_batch(np.random.default_rng(2), 5, 30, rule="fresh", p_rule=1.0)
    view = switch_off_view(model, head, data, z_penalty=0.1)
    z = (model.forward(data.x)[0].z[0][..., 0] > 0.5).astype(float)
    assert z.any()
    first, pos = word_positions(data)
    assert view and set(view) <= {(int(a), int(k)) for a, k in zip(first.ravel(), pos.ravel())}
    (a, k), (fired, true, first_order, saved) = next(iter(view.items()))
    off = (first == a) & (pos == k) & (z > 0)
    assert fired == off.sum() / ((first == a) & (pos == k)).sum() and 0 < fired <= 1
    assert saved == pytest.approx(0.1 * off.mean())
    switched = loss_and_backward(model, head, data, np.where(off, 0.0, z))[0]
    base = loss_and_backward(model, head, data, z)[0]
    assert true == pytest.approx(switched - base)
    eps = 1e-6
    moved = loss_and_backward(model, head, data, z - eps * off)[0]
    assert (moved - base) / eps == pytest.approx(first_order, rel=1e-4, abs=1e-8)


def test_penalty_start_after_the_last_update_is_no_cost():
    """penalty_start: no firing cost before that update, so a start after the last update
    trains bit for bit as z_penalty = 0 does, and an earlier start does not."""
    kw = dict(seed=2, updates=4, batch=4, T=10, progress=False)
    free, _, _ = train(z_penalty=0.0, **kw)
    late, _, _ = train(z_penalty=5.0, penalty_start=4, **kw)
    early, _, _ = train(z_penalty=5.0, penalty_start=2, **kw)
    assert all(np.array_equal(free.params[k], late.params[k]) for k in free.params)
    assert not np.array_equal(free.params["W1"], early.params["W1"])


def test_word_positions_restart_after_every_end():
    data = make_batch(np.random.default_rng(8), 6, 40)
    first, pos = word_positions(data)
    sym = data.x.argmax(-1)
    assert np.all(pos[1:][data.ends[:-1]] == 0) and np.all(pos[0] == 0)
    assert np.array_equal(first[pos == 0], sym[pos == 0])
    ends = {(w[0], len(w) - 1) for w in WORDS}
    assert {(int(a), int(k)) for a, k in zip(first[data.ends], pos[data.ends])} <= ends


def test_boundary_f1_with_a_tolerance_matches_one_firing_per_end():
    ends = np.array([0, 1, 0, 0, 1, 0, 0], bool)
    late = np.roll(ends, 1).astype(float)
    assert boundary_f1(late, ends, tolerance=1) == (1.0, 1.0, 1.0)
    assert boundary_f1(late, ends, tolerance=0)[2] == 0.0
    # two firings around one end: one of them counts, the other is a false positive
    p, r, _ = boundary_f1(np.array([1, 1, 1, 0, 0, 0, 0.0]), ends, tolerance=1)
    assert (p, r) == (1 / 3, 0.5)
    # firing everywhere: every end matched once, precision = ends / steps
    p, r, _ = boundary_f1(np.ones(7), ends, tolerance=1)
    assert (p, r) == (2 / 7, 1.0)
    # exact matches are taken first, so a firing between two ends serves the exact one
    ends2 = np.array([1, 0, 1, 0], bool)
    assert boundary_f1(np.array([0, 1, 1, 0.0]), ends2, tolerance=1)[:2] == (1.0, 1.0)
    # time first: the window runs along axis 0 of (T, B)
    assert boundary_f1(late[:, None], ends[:, None], tolerance=1)[2] == 1.0
    with pytest.raises(ValueError, match="tolerance"):
        boundary_f1(late, ends, tolerance=-1)
