"""Tests of the boundary toy: data, metric, and that training lowers the next-symbol loss."""

import numpy as np
import pytest

from hrl_from_scratch.tasks.boundary_toy import (
    VOCAB, WORDS, boundary_f1, make_batch, next_word, train)


def parse(symbols):
    """Split a stream into words by their first symbols (unique per word); return end flags."""
    firsts = {w[0]: w for w in WORDS}
    ends, t = np.zeros(len(symbols), bool), 0
    while t < len(symbols):
        w = firsts[symbols[t]]
        n = min(len(w), len(symbols) - t)
        assert tuple(symbols[t:t + n]) == w[:n]
        if n == len(w):
            ends[t + n - 1] = True
        t += n
    return ends


@pytest.mark.parametrize("rule", ["iid", "skip"])
def test_batch_is_words_with_their_ends(rule):
    data = make_batch(np.random.default_rng(0), 5, 30, rule=rule)
    assert data.x.shape == (30, 5, VOCAB) and data.target.shape == (30, 5)
    sym = data.x.argmax(-1)
    assert np.all(data.x.sum(-1) == 1.0)
    assert np.array_equal(sym[1:], data.target[:-1])
    for b in range(5):
        stream = np.concatenate([sym[:, b], data.target[-1:, b]])
        assert np.array_equal(parse(stream)[:-1], data.ends[:, b])
    assert 0.2 < data.ends.mean() < 0.45


def test_skip_rule_is_deterministic_at_p_one():
    rng = np.random.default_rng(1)
    assert next_word(rng, [2, 0], 4, "skip", 1.0) == 3
    assert next_word(rng, [3, 1], 4, "skip", 1.0) == 0


def test_boundary_f1():
    ends = np.array([0, 1, 0, 1, 0, 1], bool)
    assert boundary_f1(ends.astype(float), ends) == (1.0, 1.0, 1.0)
    p, r, f1 = boundary_f1(np.array([0, 1, 1, 0, 0, 0.0]), ends)
    assert (p, r) == (0.5, 1 / 3) and np.isclose(f1, 0.4)
    assert boundary_f1(np.zeros(6), ends)[2] == 0.0


def test_bad_batch_arguments():
    with pytest.raises(ValueError, match="batch"):
        make_batch(np.random.default_rng(0), 0, 10)
    with pytest.raises(ValueError, match="rng"):
        make_batch(0, 2, 10)


def test_short_training_lowers_the_loss():
    _, _, hist = train(seed=0, updates=60, batch=16, T=20, progress=False)
    first, last = np.mean(hist["loss"][:5]), np.mean(hist["loss"][-10:])
    assert first > 1.4 and last < first - 0.4
