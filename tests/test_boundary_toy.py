"""Tests of the boundary toy: data, its word structure, the metric, the readout's gradient, and
that a short training lowers the next-symbol loss and fires z^1 more at word ends than elsewhere."""

import numpy as np
import pytest

from hrl_from_scratch.core.gradcheck import TOL_STEP, check_function
from hrl_from_scratch.tasks.boundary_toy import (
    VOCAB,
    WORDS,
    Readout,
    boundary_f1,
    make_batch,
    next_word,
    train,
)


def parse(symbols):
    """Split a stream into words left to right (the word matching the stream must be unique);
    return the end flags and the word indices."""
    ends, ids, t = np.zeros(len(symbols), bool), [], 0
    while t < len(symbols):
        rest = tuple(symbols[t:])
        match = [k for k, w in enumerate(WORDS) if rest[:len(w)] == w[:len(rest)]]
        if len(rest) < 2 and len(match) > 1:  # a stream cut after a word's first symbol
            break
        assert len(match) == 1, (t, rest[:4], match)
        w = WORDS[match[0]]
        if len(w) <= len(rest):
            ends[t + len(w) - 1] = True
        ids.append(match[0])
        t += len(w)
    return ends, ids


@pytest.mark.parametrize("rule", ["iid", "skip"])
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


def test_ends_need_context():
    """Every word's last symbol also occurs inside or at the start of another word, so no single
    symbol marks an end; the word is fixed by its first two symbols."""
    inner = {s for w in WORDS for s in w[:-1]}
    assert all(w[-1] in inner for w in WORDS)
    assert len({w[:2] for w in WORDS}) == len(WORDS) and len({w[0] for w in WORDS}) < len(WORDS)


def test_skip_rule():
    rng = np.random.default_rng(1)
    assert next_word(rng, [2, 0], 4, "skip", 1.0) == 3
    assert next_word(rng, [3, 1], 4, "skip", 1.0) == 0
    data = make_batch(np.random.default_rng(2), 20, 200, rule="skip")
    sym = np.concatenate([data.x.argmax(-1), data.target[-1:]])
    follows = [ids[n] == (ids[n - 2] + 1) % 4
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


def test_readout_gradient():
    rng = np.random.default_rng(3)
    ro = Readout(4, VOCAB, rng)
    ro.params["b_y"] = rng.normal(size=VOCAB)
    feat, target = rng.normal(size=(3, 2, 4)), rng.integers(0, VOCAB, size=(3, 2))
    _, dfeat, grads = ro.loss_and_grad(feat, target)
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


def test_short_training_learns_and_fires_more_at_ends():
    """80 updates of the default recipe, seed 0. Not every seed gets there this early (seed 1
    still fires nowhere after 80 updates); the 3-seed numbers are in tools/m3lstm_targets.py."""
    model, _, hist = train(seed=0, updates=80, batch=16, T=20, progress=False)
    first, last = np.mean(hist["loss"][:5]), np.mean(hist["loss"][-10:])
    assert first > 1.4 and last < first - 0.6
    data = make_batch(np.random.default_rng(9), 32, 40)
    out, _ = model.forward(data.x, slope=hist["slope"])
    z = out.z[0][3:, :, 0] > 0.5
    assert z[data.ends[3:]].mean() > 2 * z[~data.ends[3:]].mean()


def test_layer_two_reaches_h1_only_after_z1_fires():
    """The toy's premise: with z^1 = 0 everywhere, h^1 (all the readout sees) does not depend on
    layer 2 at all; once z^1 fires, it does (through the top-down term on the next step)."""
    from hrl_from_scratch.core.gradcheck import randomize_params
    from hrl_from_scratch.rnn.m3lstm import M3LSTM

    rng = np.random.default_rng(4)
    model = randomize_params(M3LSTM(VOCAB, (4, 4), rng, gating="discrete"), rng)
    x = make_batch(rng, 3, 12).x
    quiet = (np.zeros((12, 3, 1)), np.zeros((12, 3, 1)))
    fires = (np.tile(np.arange(12) % 3 == 2, (3, 1)).T[..., None].astype(float), quiet[1])
    before = [model.forward(x, z_given=z)[0].h[0] for z in (quiet, fires)]
    for k in ("W2", "U2", "b2"):
        model.params[k] = model.params[k] + 0.5
    after = [model.forward(x, z_given=z)[0].h[0] for z in (quiet, fires)]
    assert np.array_equal(before[0], after[0])
    assert not np.allclose(before[1], after[1])


def test_cli_runs_the_named_seeds_with_the_given_recipe(capsys):
    from hrl_from_scratch.tasks.boundary_toy import main

    f1s = main(["--seeds", "2", "--first-seed", "10", "--updates", "2", "--a0", "0.25",
                "--z-penalty", "0", "--hidden", "2", "3"])
    printed = capsys.readouterr().out
    assert len(f1s) == 2 and all(0.0 <= f <= 1.0 for f in f1s)
    assert "seed 10:" in printed and "seed 11:" in printed and "seed 0:" not in printed
    with pytest.raises(ValueError, match="a_0"):
        main(["--seeds", "1", "--updates", "1", "--a0", "0"])
