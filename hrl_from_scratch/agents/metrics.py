"""Measures of a trained taxi agent (Sec. 3.4.5): how often it succeeds, how long it takes, and
whether its M3LSTM indicators mark the subgoal (the pickup) without being told, as Table 3 and
Figs. 27 and 29 claim.

Every function takes Traces (agents/trace.py) or plain arrays. A measure that is undefined for
its input (no successful episode, no predicted boundary) is None, so the result stays valid JSON.
"""

import numpy as np

from hrl_from_scratch.core.validate import check_array, check_float, check_int


def peak_step(x):
    """Step at which x departs most from its own median, argmax_t |x_t - median(x)|; None if flat.

    A flat signal has no peak: counting its first step would reward an indicator that never moves.
    """
    deviation = np.abs(x - np.median(x))
    return None if deviation.max() == 0 else int(np.argmax(deviation))


def _aligned(x, pickup, tolerance):
    peak = peak_step(x)
    return peak is not None and abs(peak - pickup) <= tolerance


def boundary_alignment(traces, layer, tolerance=1):
    """Among successful traces, the fraction whose z[:, layer] peak_step is within `tolerance`
    steps of pickup_step: the spike of Table 3 and Fig. 27 (where the indicator is most unusual,
    not whether it marks the subgoal: see boundary_prf); None if no trace succeeded."""
    layer = _check_layer(traces, layer)
    won = [tr for tr in traces if tr.success]
    if not won:
        return None
    if any(tr.pickup_step is None for tr in won):
        raise ValueError("traces: a successful trace has no pickup_step (has_packet became "
                         "true without a pick on the packet cell)")
    return float(np.mean([_aligned(tr.z[:, layer], tr.pickup_step, tolerance) for tr in won]))


def best_unit_alignment(h_traces, pickup_steps, tolerance=1):
    """The flat-LSTM baseline beside Fig. 27: boundary_alignment applied to each hidden unit.

    h_traces: one (T_i, H) array per successful episode; pickup_steps: its pickup step.
    Returns (best unit index, its score); ties go to the lowest index.
    """
    if len(h_traces) == 0 or len(h_traces) != len(pickup_steps):
        raise ValueError(f"h_traces, pickup_steps: expected equal non-zero lengths, got "
                         f"{len(h_traces)} and {len(pickup_steps)}")
    H = check_array("h_traces[0]", h_traces[0], ndim=2).shape[1]
    hits = np.zeros(H)
    for i, (h, pickup) in enumerate(zip(h_traces, pickup_steps)):
        check_array(f"h_traces[{i}]", h, shape=(None, H))
        pickup = check_int(f"pickup_steps[{i}]", pickup, low=0, high=h.shape[0] - 1)
        hits += [_aligned(h[:, j], pickup, tolerance) for j in range(H)]
    scores = hits / len(h_traces)
    best = int(np.argmax(scores))
    return best, float(scores[best])


def boundaries(z, threshold=0.5, onsets=False):
    """Discrete boundaries of one indicator (Fig. 29): steps with z > threshold (a discrete
    gate's z == 1 passes any threshold below 1); onsets=True keeps the first step of each run."""
    above = z > threshold
    if onsets:
        above = above & ~np.concatenate([[False], above[:-1]])
    return np.flatnonzero(above)


def match_events(predicted, true, tolerance=1):
    """Number of one-to-one matches: each true step takes the nearest unused prediction within
    `tolerance` steps (greedy; exact for the single pickup per episode used here)."""
    free = list(predicted)
    matched = 0
    for t in true:
        near = [p for p in free if abs(p - t) <= tolerance]
        if near:
            free.remove(min(near, key=lambda p: abs(p - t)))
            matched += 1
    return matched


def boundary_prf(traces, layer, threshold=0.5, tolerance=1, onsets=False):
    """Fig. 29 scored: precision, recall, F1 of `boundaries` of z[:, layer] against the pickup,
    matched one-to-one within `tolerance` steps, pooled over all traces (a trace without a
    pickup contributes only false positives). Returns a dict with tp, fp, fn too."""
    layer = _check_layer(traces, layer)
    tp = fp = fn = 0
    for tr in traces:
        predicted = boundaries(tr.z[:, layer], threshold, onsets)
        true = [] if tr.pickup_step is None else [tr.pickup_step]
        hits = match_events(predicted, true, tolerance)
        tp, fp, fn = tp + hits, fp + len(predicted) - hits, fn + len(true) - hits
    precision = tp / (tp + fp) if tp + fp else None
    recall = tp / (tp + fn) if tp + fn else None
    if precision is None or recall is None:
        f1 = None
    else:
        f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return {"precision": precision, "recall": recall, "f1": f1, "tp": tp, "fp": fp, "fn": fn}


def firing_rates(traces, layer, threshold=0.5, tolerance=1):
    """How often z[:, layer] > threshold at each kind of event, pooled over traces (Table 5 and
    Fig. 31 claim no firing at edges or base). For pickups, edge turns and base passes: the
    fraction of events with a firing step within `tolerance`; elsewhere: the fraction of the
    steps farther than `tolerance` from every event that fire. None for a kind never seen."""
    layer = _check_layer(traces, layer)
    kinds = ("pickup", "edge_turn", "base_pass")
    fired = dict.fromkeys(kinds + ("elsewhere",), 0)
    count = dict.fromkeys(kinds + ("elsewhere",), 0)
    for tr in traces:
        fire = tr.z[:, layer] > threshold
        events = {"pickup": [] if tr.pickup_step is None else [tr.pickup_step],
                  "edge_turn": tr.edge_turn_steps, "base_pass": tr.base_pass_steps}
        near_any = np.zeros(tr.T, dtype=bool)
        for kind in kinds:
            for t in events[kind]:
                window = slice(max(0, t - tolerance), t + tolerance + 1)
                fired[kind] += bool(fire[window].any())
                count[kind] += 1
                near_any[window] = True
        fired["elsewhere"] += int(fire[~near_any].sum())
        count["elsewhere"] += int((~near_any).sum())
    return {k: (fired[k] / count[k] if count[k] else None) for k in fired}


def length_ratio(steps, oracle_steps, clip=2.0):
    """Episode length over the oracle's shortest length, min(steps / oracle_steps, clip):
    the y axis of Figs. 34-35 ("values over 2 clipped"); clip=None leaves it unclipped."""
    steps = check_array("steps", np.asarray(steps), ndim=1, dtype_kind=None)
    oracle = check_array("oracle_steps", np.asarray(oracle_steps), shape=steps.shape,
                         dtype_kind=None)
    if np.any(oracle <= 0):
        raise ValueError(f"oracle_steps: expected positive lengths, got {oracle.min()}")
    ratio = steps / oracle
    if clip is None:
        return ratio
    return np.minimum(ratio, check_float("clip", clip, low=0, low_open=True))


def indicator_stats(traces, layer):
    """Mean, std, min, max of z[:, layer] over every step of every trace (the indicator rows of
    Tables 3 and 5), and the fraction of those steps with z > 0.5."""
    layer = _check_layer(traces, layer)
    z = np.concatenate([tr.z[:, layer] for tr in traces])
    return {"mean": float(z.mean()), "std": float(z.std()), "min": float(z.min()),
            "max": float(z.max()), "frac_above_half": float(np.mean(z > 0.5))}


def summarize_evaluation(traces, oracle_steps=None, scripted_steps=None, threshold=0.5,
                         tolerance=1):
    """The dict `hrl-from-scratch evaluate` prints for greedy episodes.

    mean_ratio_to_oracle / _to_scripted: mean over episodes of T / that policy's steps on the
    same episode (unclipped); mean_scripted_steps lets the "<= 1.05 x scripted mean" target be
    read directly. Per-layer lists: boundary_alignment, boundary_prf (the indicator thresholded
    at `threshold` against the pickup within `tolerance` steps: precision, recall, F1, the
    subgoal-discovery measure), firing_rates, indicators; best_f1_layer and best_f1 name the
    layer whose indicator marks the pickup best and its F1.
    """
    if len(traces) == 0:
        raise ValueError("traces: expected at least one Trace, got none")
    steps = np.array([tr.T for tr in traces], dtype=float)
    out = {"episodes": len(traces),
           "success_rate": float(np.mean([tr.success for tr in traces])),
           "mean_steps": float(steps.mean())}
    for name, ref in (("oracle", oracle_steps), ("scripted", scripted_steps)):
        if ref is None:
            out[f"mean_ratio_to_{name}"] = out[f"mean_{name}_steps"] = None
        else:
            ratio = length_ratio(steps, ref, clip=None)
            out[f"mean_ratio_to_{name}"] = float(ratio.mean())
            out[f"mean_{name}_steps"] = float(np.mean(ref))
    layers = range(traces[0].n_layers)
    out["boundary_alignment"] = [boundary_alignment(traces, k, tolerance) for k in layers]
    scored = [(a, -k) for k, a in enumerate(out["boundary_alignment"]) if a is not None]
    out["best_alignment_layer"] = -max(scored)[1] if scored else None  # ties: lowest layer
    out["boundary_prf"] = [boundary_prf(traces, k, threshold, tolerance) for k in layers]
    f1 = [(p["f1"], -k) for k, p in enumerate(out["boundary_prf"]) if p["f1"] is not None]
    out["best_f1_layer"] = -max(f1)[1] if f1 else None  # ties: lowest layer
    out["best_f1"] = max(f1)[0] if f1 else None
    out["firing_rates"] = [firing_rates(traces, k, threshold, tolerance) for k in layers]
    out["indicators"] = [indicator_stats(traces, k) for k in layers]
    return out


def _check_layer(traces, layer):
    if len(traces) == 0:
        raise ValueError("traces: expected at least one Trace, got none")
    L = traces[0].n_layers
    if any(tr.n_layers != L for tr in traces):
        raise ValueError(f"traces: expected every trace to have {L} indicator layers, got "
                         f"{sorted({tr.n_layers for tr in traces})}")
    if L == 0:
        raise ValueError("traces: expected traces with indicators z, got z = None")
    return check_int("layer", layer, low=0, high=L - 1)
