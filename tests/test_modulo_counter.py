import numpy as np
import pytest

from hrl_from_scratch.rnn import MDLSTMSequence
from hrl_from_scratch.tasks.modulo_counter import (
    counter_batch,
    counter_model,
    evaluate,
    target_settings,
    train_counter,
)


def test_literal_batch_counts_with_rollover():
    K = 5
    x, targets, mask, rollover = counter_batch(np.random.default_rng(0), 7, K)
    assert x.shape == (4 * K, 7, K) and mask.all()
    n = x.argmax(axis=-1)
    np.testing.assert_array_equal(x.sum(axis=-1), 1.0)
    np.testing.assert_array_equal(n[1:], (n[:-1] + 1) % K)
    np.testing.assert_array_equal(targets, (n + 1) % K)
    np.testing.assert_array_equal(rollover, n == K - 1)
    assert np.all(rollover.sum(axis=0) == 4)  # length 4K: four rollovers in every sequence


def test_memory_batch_is_the_running_count_of_ticks():
    K = 3
    x, targets, _, rollover = counter_batch(np.random.default_rng(1), 50, K, length=20,
                                            variant="memory", p_tick=0.7)
    assert x.shape == (20, 50, 1) and set(np.unique(x)) <= {0.0, 1.0}
    ticks = x[..., 0].astype(int)
    count = np.zeros(50, int)
    for t in range(20):
        count = (count + ticks[t]) % K
        np.testing.assert_array_equal(targets[t], count)
        np.testing.assert_array_equal(rollover[t], (ticks[t] == 1) & (count == 0))
    assert rollover.any()


def test_counter_model_is_a_four_direction_4x4_grid():
    model = counter_model(8, "memory", np.random.default_rng(0))
    rnn = model.layers["rnn"]
    assert isinstance(rnn, MDLSTMSequence) and rnn.grid == (4, 4)
    assert rnn.layer.directions == ("tl", "tr", "bl", "br") and rnn.input_size == 1
    x, *_ = counter_batch(np.random.default_rng(1), 3, 8, variant="memory")
    logits, _ = model.forward(x)
    assert logits.shape == (32, 3, 8)


def test_evaluate_in_chunks_equals_one_batch():
    rng = np.random.default_rng(2)
    model = counter_model(4, "literal", rng)
    x, t, _, r = counter_batch(rng, 9, 4)
    assert evaluate(model, x, t, r, chunk=4) == evaluate(model, x, t, r, chunk=9)


def test_literal_counter_learns_exactly():
    """K = 4 (length 16): the held-out sequences, rollovers included, are all counted right."""
    model, hist, _ = train_counter("literal", K=4, seed=0, steps=400, batch_size=16,
                                   lr=2e-2, eval_every=10, n_val=50, progress=False)
    x, t, _, r = counter_batch(np.random.default_rng(123), 200, 4)
    res = evaluate(model, x, t, r)
    assert res["accuracy"] == 1.0 and res["rollover_accuracy"] == 1.0
    assert hist["eval"][-1] == 1.0 and len(hist["step"]) < 400


def test_curriculum_runs_its_stages_in_order_within_their_budgets():
    _, hist, timing = train_counter("memory", K=3, seed=0, steps=9, lengths=(3, 6, 6),
                                    lr=(1e-2, 1e-2, 1e-3), stage_steps=2, eval_every=1, n_val=8,
                                    progress=False)
    n = len(hist["step"])
    assert hist["step"] == list(range(n)) and n <= 9
    starts = hist["stage_start"] + [n]
    assert starts[0] == 0 and all(b - a <= 2 for a, b in zip(starts[:-2], starts[1:-1]))
    assert hist["lengths"] == (3, 6, 6) and timing["wall"] > 0 and timing["cpu"] > 0


@pytest.mark.parametrize("kwargs, arg", [
    ({"variant": "tick"}, "variant"), ({"K": 1}, "K"), ({"length": 0}, "length"),
    ({"p_tick": 0.0}, "p_tick"), ({"batch_size": 0}, "batch_size")])
def test_bad_batch_arguments_name_the_argument(kwargs, arg):
    args = {"rng": np.random.default_rng(0), "batch_size": 2} | kwargs
    with pytest.raises(ValueError, match=arg):
        counter_batch(**args)


@pytest.mark.parametrize("kwargs, arg", [({"variant": "x"}, "variant"), ({"steps": 0}, "steps"),
                                         ({"lengths": ()}, "lengths"),
                                         ({"lengths": (8, 0)}, "lengths"),
                                         ({"lengths": (8, 16), "lr": (1e-2,)}, "lr"),
                                         ({"stage_steps": 0}, "stage_steps")])
def test_bad_training_arguments_name_the_argument(kwargs, arg):
    with pytest.raises(ValueError, match=arg):
        train_counter(progress=False, **kwargs)


@pytest.mark.parametrize("variant", ["literal", "memory"])
def test_target_settings_are_train_counter_arguments(variant):
    cfg = target_settings(variant, K=3) | {"steps": 2, "n_val": 4}
    _, hist, _ = train_counter(variant, 3, progress=False, **cfg)
    assert len(hist["step"]) == 2
    if variant == "memory":
        assert cfg["lengths"] == (3, 6, 12, 12, 12)


def test_train_counter_takes_the_sublayers_to_use():
    model, hist, _ = train_counter("literal", K=3, steps=2, eval_every=1, n_val=4,
                                   directions=("tl",), progress=False)
    assert model.layers["rnn"].layer.directions == ("tl",)
    assert model.params["rnn.W"].shape[0] == 1 and len(hist["step"]) <= 2
    for bad in ((), ("tl", "tl"), ("top",), "middle"):
        with pytest.raises(ValueError, match="directions"):
            train_counter(progress=False, directions=bad)
