import numpy as np
import pytest

from hrl_from_scratch.rnn.train import accuracy
from hrl_from_scratch.tasks.delayed_recall import delayed_recall_batch, train_recall


def test_batch_layout():
    x, targets, mask = delayed_recall_batch(np.random.default_rng(0), 6, delay=4, n_symbols=3,
                                            n_distractors=2)
    assert x.shape == (6, 6, 3 + 2 + 1)
    np.testing.assert_array_equal(x.sum(axis=-1), 1.0)  # one channel on at every step
    symbols = x[0, :, :3].argmax(axis=-1)
    assert not x[1:5, :, :3].any() and np.all(x[1:5, :, 3:5].sum(axis=-1) == 1)
    assert x[-1, :, -1].all() and not x[:-1, :, -1].any()
    np.testing.assert_array_equal(targets[-1], symbols)
    assert mask[-1].all() and not mask[:-1].any()


def test_lstm_recalls_across_a_short_delay():
    model, hist, _ = train_recall("lstm", delay=10, hidden_size=16, seed=0, steps=400,
                                  n_val=100, progress=False)
    test = delayed_recall_batch(np.random.default_rng(5), 500, 10)
    assert accuracy(model, *test) >= 0.99 and len(hist["step"]) < 400


@pytest.mark.parametrize("kwargs, arg", [({"cell": "gru"}, "cell"), ({"delay": -1}, "delay"),
                                         ({"steps": 0}, "steps")])
def test_bad_arguments_name_the_argument(kwargs, arg):
    with pytest.raises(ValueError, match=arg):
        train_recall(progress=False, **kwargs)


def test_forget_bias_reaches_the_lstm_and_is_validated():
    from hrl_from_scratch.rnn.lstm import gate_slice

    for bias in (0.0, 2.5):
        model, _, _ = train_recall("lstm", delay=2, hidden_size=3, steps=1, eval_every=1,
                                   n_val=2, progress=False, forget_bias=bias, lr=1e-12)
        b = model.params["rnn.b"]
        np.testing.assert_allclose(b[gate_slice("f", 3)], bias, atol=1e-9)
    with pytest.raises(ValueError, match="forget_bias"):
        train_recall("rnn", forget_bias=0.0, progress=False)
    with pytest.raises(ValueError, match="forget_bias"):
        train_recall("lstm", forget_bias="one", progress=False)
