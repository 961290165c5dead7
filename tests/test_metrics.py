import json

import numpy as np
import pytest
from agentviz_examples import delivery_trace, spike, table3_trace, table5_trace

from hrl_from_scratch.agents.metrics import (
    best_unit_alignment,
    boundaries,
    boundary_alignment,
    boundary_prf,
    firing_rates,
    length_ratio,
    peak_step,
    summarize_evaluation,
)
from hrl_from_scratch.agents.trace import Trace

K = 4  # packet cell: pickup at step 4, T = 10


def spiked(at, k=K):
    return delivery_trace(k, spike(2 * k + 2, at))


def truncated(trace):
    d = trace.to_dict()
    d["terminated"], d["truncated"] = np.array(False), np.array(True)
    return Trace.from_dict(d)


@pytest.mark.parametrize("at, expected", [(K, 1.0), (K + 1, 1.0), (K - 1, 1.0),
                                          (K + 2, 0.0), (K + 3, 0.0), (K - 3, 0.0)])
def test_alignment_of_one_spike(at, expected):
    assert boundary_alignment([spiked(at)], 0) == expected


def test_alignment_counts_a_dip_as_well_as_a_spike():
    assert boundary_alignment([delivery_trace(K, spike(10, K, height=0.1))], 0) == 1.0


def test_alignment_is_a_fraction_over_successful_traces_only():
    traces = [spiked(K), spiked(K + 1), spiked(K - 1), spiked(K + 3), truncated(spiked(0))]
    assert boundary_alignment(traces, 0) == 0.75


def test_alignment_of_a_flat_indicator_is_zero_and_undefined_without_success():
    flat = delivery_trace(1, np.full(4, 0.5))  # pickup at step 1: argmax of a flat z (0) is near
    assert peak_step(flat.z[:, 0]) is None
    assert boundary_alignment([flat], 0) == 0.0
    assert boundary_alignment([truncated(spiked(K))], 0) is None


def test_table3_top_indicator_spikes_one_step_after_the_pickup():
    tr = table3_trace()
    assert peak_step(tr.z[:, 0]) == 7 and tr.pickup_step == 6
    assert boundary_alignment([tr], 0) == 1.0


def test_alignment_of_the_chosen_layer():
    z = np.stack([spike(10, K + 3), spike(10, K)], axis=1)
    traces = [delivery_trace(K, z)]
    assert boundary_alignment(traces, 0) == 0.0
    assert boundary_alignment(traces, 1) == 1.0
    with pytest.raises(ValueError, match=r"layer: expected an integer in \[0, 1\], got 2"):
        boundary_alignment(traces, 2)


def test_best_unit_alignment_picks_the_unit_that_marks_the_pickup():
    rng = np.random.default_rng(0)
    h_traces, pickups = [], []
    for k in (3, 4, 5):
        T = 2 * k + 2
        h = np.stack([spike(T, 0), spike(T, k + 1, height=-0.4), np.full(T, 0.2)], axis=1)
        h_traces.append(h + 1e-3 * rng.uniform(size=h.shape))
        pickups.append(k)
    assert best_unit_alignment(h_traces, pickups) == (1, 1.0)
    h_traces[0][:, 1] = 0.0  # unit 1 now flat in one episode of three
    unit, score = best_unit_alignment(h_traces, pickups)
    assert unit == 1 and score == pytest.approx(2 / 3)
    with pytest.raises(ValueError, match="equal non-zero lengths"):
        best_unit_alignment(h_traces, pickups[:2])


def test_prf_with_one_false_positive_by_hand():
    z = spike(10, K)
    z[8] = 0.9  # a boundary far from the pickup
    prf = boundary_prf([delivery_trace(K, z)], 0)
    # tp = 1, fp = 1, fn = 0: P = 1/2, R = 1, F1 = 2 * (1/2) / (3/2) = 2/3
    assert (prf["tp"], prf["fp"], prf["fn"]) == (1, 1, 0)
    assert prf["precision"] == 0.5 and prf["recall"] == 1.0
    assert prf["f1"] == pytest.approx(2 / 3)


def test_prf_pools_traces_and_matches_one_to_one():
    near_both = spike(10, K - 1)
    near_both[K + 1] = 0.9  # two boundaries within tolerance: only one can match
    traces = [delivery_trace(K, near_both), spiked(K, k=K), delivery_trace(K, np.zeros(10))]
    prf = boundary_prf(traces, 0)
    # trace 1: tp 1, fp 1; trace 2: tp 1; trace 3: fn 1 -> P = 2/3, R = 2/3, F1 = 2/3
    assert (prf["tp"], prf["fp"], prf["fn"]) == (2, 1, 1)
    assert prf["precision"] == pytest.approx(2 / 3) and prf["f1"] == pytest.approx(2 / 3)


def test_prf_of_a_discrete_phase_indicator_by_level_and_by_onset():
    z = (np.arange(10) >= K + 1).astype(float)  # 0 before the pickup, 1 after (Fig. 29)
    assert boundaries(z).tolist() == [5, 6, 7, 8, 9]
    assert boundaries(z, onsets=True).tolist() == [5]
    level = boundary_prf([delivery_trace(K, z)], 0)
    onset = boundary_prf([delivery_trace(K, z)], 0, onsets=True)
    assert (level["tp"], level["fp"]) == (1, 4) and level["precision"] == 0.2
    assert (onset["tp"], onset["fp"], onset["f1"]) == (1, 0, 1.0)


def test_prf_without_pickups_or_boundaries_is_undefined_not_zero():
    quiet = table5_trace()
    quiet.z[:] = 0.2
    prf = boundary_prf([quiet], 0)
    assert prf["precision"] is None and prf["recall"] is None and prf["f1"] is None
    quiet.z[3, 0] = 0.9  # fires with no packet in the world: a false positive
    prf = boundary_prf([quiet], 0)
    assert (prf["tp"], prf["fp"], prf["fn"], prf["precision"]) == (0, 1, 0, 0.0)


def test_firing_rates_at_edge_turns_base_passes_and_elsewhere():
    tr = table5_trace()  # edge turns at 8 and 17, base passes at 6 and 10, no pickup
    tr.z[:] = 0.2
    tr.z[[2, 8], 0] = 0.9
    rates = firing_rates([tr], 0)
    # steps near an event: 5-11 and 16-17; elsewhere: 0-4 and 12-15, 9 steps, one firing (2)
    assert rates == {"pickup": None, "edge_turn": 0.5, "base_pass": 0.0, "elsewhere": 1 / 9}
    assert firing_rates([spiked(K + 1)], 0)["pickup"] == 1.0
    assert firing_rates([spiked(K + 2)], 0)["pickup"] == 0.0


def test_length_ratio_clips_and_checks():
    np.testing.assert_array_equal(length_ratio([10, 30, 15], [10, 10, 10]), [1.0, 2.0, 1.5])
    np.testing.assert_array_equal(length_ratio([10, 30], [10, 10], clip=None), [1.0, 3.0])
    with pytest.raises(ValueError, match="oracle_steps: expected positive"):
        length_ratio([10], [0])
    with pytest.raises(ValueError, match="oracle_steps: expected shape"):
        length_ratio([10, 12], [10])


def test_summarize_evaluation_by_hand():
    won = [spiked(K), spiked(K + 3)]  # T = 10 each, aligned in 1 of 2
    lost = truncated(delivery_trace(K, np.full(10, 0.5)))
    out = summarize_evaluation(won + [lost], oracle_steps=[10, 5, 10], scripted_steps=[10, 10, 20])
    json.dumps(out, allow_nan=False)  # what `evaluate --json` prints
    assert out["episodes"] == 3 and out["success_rate"] == pytest.approx(2 / 3)
    assert out["mean_steps"] == 10.0
    assert out["mean_ratio_to_oracle"] == pytest.approx((1 + 2 + 1) / 3)
    assert out["mean_ratio_to_scripted"] == pytest.approx((1 + 1 + 0.5) / 3)
    assert out["mean_scripted_steps"] == pytest.approx(40 / 3)
    assert out["boundary_alignment"] == [0.5] and out["best_alignment_layer"] == 0
    assert out["boundary_prf"][0]["tp"] == 1 and out["boundary_prf"][0]["fp"] == 1
    # 2 firings (z 0.9 > 0.5), 1 within a step of its pickup; 3 pickups: P 1/2, R 1/3, F1 0.4
    assert out["best_f1_layer"] == 0 and out["best_f1"] == pytest.approx(0.4)
    stats = out["indicators"][0]
    assert stats["mean"] == pytest.approx((28 * 0.5 + 2 * 0.9) / 30)
    assert stats["min"] == 0.5 and stats["max"] == 0.9
    assert stats["frac_above_half"] == pytest.approx(2 / 30)


def test_summarize_without_references_or_indicators():
    tr = table3_trace()
    d = tr.to_dict()
    del d["z"]
    out = summarize_evaluation([Trace.from_dict(d)])
    assert out["mean_ratio_to_oracle"] is None and out["mean_ratio_to_scripted"] is None
    assert out["boundary_alignment"] == [] and out["best_alignment_layer"] is None
    assert out["best_f1_layer"] is None and out["best_f1"] is None
    with pytest.raises(ValueError, match="traces: expected at least one Trace"):
        summarize_evaluation([])


def test_best_layer_is_the_most_aligned_and_ties_go_to_the_lowest():
    aligned, off = spike(10, K), spike(10, K + 3)
    traces = [delivery_trace(K, np.stack([off, aligned, aligned], axis=1))]
    assert summarize_evaluation(traces)["best_alignment_layer"] == 1


def test_best_f1_layer_is_the_crispest_indicator():
    crisp = np.full(10, 0.1)
    crisp[K] = 0.9
    busy = np.full(10, 0.9)          # above 0.5 everywhere: recall 1, precision 1/10
    out = summarize_evaluation([delivery_trace(K, np.stack([busy, crisp], axis=1))])
    assert out["best_f1_layer"] == 1 and out["best_f1"] == 1.0
    assert out["boundary_prf"][0]["f1"] == pytest.approx(2 * 0.1 / 1.1)
