"""Boundary toy for the M3LSTM: do the first layer's indicators find the ends of hidden "words"?

Data. Four fixed words over five symbols, WORDS = (0 1 2), (0 1 3), (2 3 4 0), (2 3 4 1), are
concatenated without separators. Words come in pairs with a shared prefix, so only a word's last
symbol tells it from its partner; no word is a prefix of another, so the stream parses uniquely.
With probability p_rule = 0.8 the next word is w_n = (w_{n-1} + w_{n-2}) mod 4 (rule "sum"), else
a uniformly random word. The model reads one-hot symbols and predicts the next one
(cross-entropy); nothing names the ends.

Why marking the ends is what the 2-layer model needs. The rule makes the next word's first
symbol (which pair) and its last symbol (which variant) predictable, but only from the two
previous words, and it needs the last word complete, last symbol included: with index
w = 2 pair + variant, the variant of w_{n-1} carries into the pair of w_n. The readout reads
[h^1; h^2] through one tanh layer. Layer 2 copies its state exactly between two firings of z^1,
so it can hold the word history at no cost to layer 1; it sees a word only through h_t^1 at a
step where z_t^1 = 1 (bottom-up term of Eq. 10). Firing at a word's last symbol hands layer 2 the
completed word at the step where the next word's first symbol is predicted; firing one step
early hands it a word without its identifying symbol, one step late is too late for that
prediction. Layer 1 is small (3 units): enough to follow a word and spot its end (the previous
symbol tells an end from a start), too small to carry the two previous words itself, so a lone
layer 1 (an LSTM of the same size, `hidden_sizes=(3,)`) cannot reach the 2-layer loss; the
loss without any cross-word memory is 4 ln 2 / 3.5 = 0.40 nats per symbol, the floor with the
rule known 0.17 (burn-in aside). A cost on firing, z_penalty * mean(z^1), removes the alternative
of firing everywhere (then layer 2 is an ordinary LSTM layer).
Departure: neither the dissertation nor the HM-LSTM puts a cost on z.
The top layer has no indicator here (top_indicator=False, the HM-LSTM): a flush of layer 2 would
erase the word history, and the toy is about z^1.

Optimisation. The discrete z = 1[s_z > 0] does not depend on the slope a; a only sets the
straight-through window |s_z| < 1/a outside which z gets no gradient and stays as it is. The
schedule starts wide, a_0 = 0.2 (window |s_z| < 5), and anneals upward at the HM-LSTM's rate,
a = min(5, 0.2 + 0.04 epoch), with an epoch of 300 updates (a = 0.4 after 1,500 updates): with
30 updates per epoch the window closes before layer 2 is of use and the indicators freeze.

Second toy, rule "fresh" (FRESH_WORDS): words (0 2 e) and (1 3 2 e) end in a fresh symbol e
uniform over 0..3, and the next word's first symbol is ((e_{n-1} + e_{n-2}) mod 4) // 2. With
top_down=False (U_td held at 0, so layer 1 never hears layer 2) and a linear readout
(readout_hidden=0), firing one step off the ends is worth no more than no cross-word memory;
ENDS_RECIPE trains there. Rule "iid" draws the words independently (nothing to carry across).

Measured (tools/m3lstm_targets.py, seeds 0, 1, 2): exact F1 0.554, 0.200, 0.164, median 0.200,
far below 0.9; next-symbol loss 0.214, 0.243, 0.279 against 0.307, 0.302, 0.299 for a lone
layer 1. So the toy needs layer 2, but the indicators settle early on a pattern of positions
that is nearly as good as the ends. docs/experiments/boundary_toy_searches.md records every
search (and the options they used that were removed from this file);
docs/experiments/straight_through_oracle.md measures which patterns the toy rewards and what
the straight-through gradient says about them.

Metric: precision, recall and F1 of z^1 (discrete: fired = z > 0.5) against the true word ends,
exact to the step (z_t^1 = 1 at the last symbol of a word). No tolerance: words are 3-4 symbols
long, so a +-1 window would count nearly every step as "near an end".

The search over seeds and options that produced these numbers is tools/boundary_toy_search.py:
    OMP_NUM_THREADS=1 python tools/boundary_toy_search.py --seeds 3
    OMP_NUM_THREADS=1 python tools/boundary_toy_search.py --seeds 3 --hidden 3
    (the second: a lone layer 1, for its loss)
"""

from typing import NamedTuple

import numpy as np
from tqdm.auto import tqdm

from hrl_from_scratch.core import init
from hrl_from_scratch.core.functional import log_softmax
from hrl_from_scratch.core.optim import Adam, clip_by_global_norm
from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_choice, check_float, check_int, check_rng
from hrl_from_scratch.rnn.m3lstm import M3LSTM
from hrl_from_scratch.rnn.slope import SlopeSchedule

WORDS = ((0, 1, 2), (0, 1, 3), (2, 3, 4, 0), (2, 3, 4, 1))
VOCAB = 5
RULES = ("iid", "sum", "fresh")
# rule "fresh": (0 2 e) and (1 3 2 e), e in 0..3; index 4 a + e for the first symbol a
FRESH_WORDS = tuple(((0, 2) if a == 0 else (1, 3, 2)) + (e,) for a in (0, 1) for e in range(4))
LAGS = (1, 2)  # both rules read the words (or ends) one and two words back
# The third search's recipe (docs/experiments/boundary_toy_searches.md; `tools/m3lstm_targets.py
# --recipe ends`): rule "fresh", whose ends beat every other sparse pattern by a wide margin once
# layer 1 cannot hear layer 2 and the readout is linear, and a firing cost brought in slowly
# while the learning rate decays.
ENDS_RECIPE = dict(rule="fresh", p_rule=1.0, top_down=False, readout_hidden=0, updates=16000,
                   lr=3e-3, lr_final=3e-4, z_penalty=0.12, penalty_start=500,
                   penalty_warmup=6000, updates_per_epoch=2000)


class Batch(NamedTuple):
    x: np.ndarray        # (T, B, V) one-hot symbols
    target: np.ndarray   # (T, B) the next symbol
    ends: np.ndarray     # (T, B) True where x_t is the last symbol of a word


def next_word(rng, history, n_words, rule, p_rule):
    """The next word's index: uniform ("iid"), or with probability p_rule the sum of the two
    previous words' indices ("sum": w_n = (w_{n-1} + w_{n-2}) mod K)."""
    if rule == "sum" and len(history) >= max(LAGS) and rng.random() < p_rule:
        return sum(history[-k] for k in LAGS) % n_words
    return int(rng.integers(n_words))


def next_fresh_word(rng, history, p_rule):
    """Rule "fresh": the index of the next word of FRESH_WORDS. Its end e is uniform (fresh);
    with probability p_rule its first symbol is a = ((e_{n-1} + e_{n-2}) mod 4) // 2 (e_{n-k}:
    the end k words back), else uniform."""
    e = int(rng.integers(4))
    if len(history) >= max(LAGS) and rng.random() < p_rule:
        a = (sum(history[-k] % 4 for k in LAGS) % 4) // 2
    else:
        a = int(rng.integers(2))
    return 4 * a + e


def words_of(rule):
    """The word list a rule draws from: FRESH_WORDS for "fresh", else WORDS."""
    return FRESH_WORDS if rule == "fresh" else WORDS


def vocab_of(rule):
    """The number of symbols of a rule's words."""
    return 1 + max(max(w) for w in words_of(rule))


def make_batch(rng, batch, T, rule="sum", p_rule=0.8):
    """`batch` streams of T + 1 symbols from the words of `rule` (next_word, or next_fresh_word
    for "fresh"), as a Batch."""
    check_rng("rng", rng)
    batch, T = check_int("batch", batch, low=1), check_int("T", T, low=1)
    rule = check_choice("rule", rule, RULES)
    p_rule = check_float("p_rule", p_rule, low=0.0, high=1.0)
    words = words_of(rule)
    sym = np.empty((T + 1, batch), dtype=np.int64)
    ends = np.zeros((T + 1, batch), dtype=bool)
    for b in range(batch):
        t, history = 0, []
        while t < T + 1:
            if rule == "fresh":
                history.append(next_fresh_word(rng, history, p_rule))
            else:
                history.append(next_word(rng, history, len(words), rule, p_rule))
            w = words[history[-1]]
            n = min(len(w), T + 1 - t)
            sym[t:t + n, b] = w[:n]
            if n == len(w):
                ends[t + n - 1, b] = True
            t += n
    x = np.eye(vocab_of(rule))[sym[:-1]]
    return Batch(x, sym[1:], ends[:-1])


class Readout:
    """Next-symbol logits y = tanh(f W_r + b_r) W_y + b_y from features f (n_hidden = 0: the
    linear y = f W_y + b_y), and the mean cross-entropy with its gradient."""

    def __init__(self, n_in, vocab, rng, n_hidden=32):
        self.n_hidden = check_int("n_hidden", n_hidden, low=0)
        self.params = {}
        if self.n_hidden:
            self.params["W_r"] = init.xavier_uniform(rng, n_in, self.n_hidden)
            self.params["b_r"] = np.zeros(self.n_hidden)
        self.params["W_y"] = init.xavier_uniform(rng, self.n_hidden or n_in, vocab)
        self.params["b_y"] = np.zeros(vocab)

    def loss_and_grad(self, feat, target):
        """Mean cross-entropy over (T, B) and its gradient with respect to feat and the params."""
        T, B, F = feat.shape
        f = feat.reshape(-1, F)
        a = np.tanh(f @ self.params["W_r"] + self.params["b_r"]) if self.n_hidden else f
        logp = log_softmax(a @ self.params["W_y"] + self.params["b_y"])
        rows, y = np.arange(T * B), target.reshape(-1)
        loss = -np.mean(logp[rows, y])
        dlogits = np.exp(logp)
        dlogits[rows, y] -= 1.0
        dlogits /= T * B
        grads = {"W_y": a.T @ dlogits, "b_y": dlogits.sum(axis=0)}
        da = dlogits @ self.params["W_y"].T
        if self.n_hidden:
            dr = da * (1.0 - a * a)
            grads["W_r"], grads["b_r"] = f.T @ dr, dr.sum(axis=0)
            da = dr @ self.params["W_r"].T
        return float(loss), da.reshape(T, B, F), grads


def boundary_f1(z, ends, tolerance=0):
    """Precision, recall and F1 of fired indicators (z > 0.5) against true ends (time first).
    tolerance 0: exact match. tolerance k: a firing up to k steps from an end counts for it,
    one firing per end and one end per firing, matched greedily at offsets 0, -1, +1, ..., -k,
    +k (the common scoring with a window; notebook 05 reports it beside the exact one)."""
    fired, ends = np.asarray(z) > 0.5, np.asarray(ends, dtype=bool)
    if fired.shape != ends.shape:
        raise ValueError(f"z: expected the shape of ends {ends.shape}, got {fired.shape}")
    tolerance = check_int("tolerance", tolerance, low=0)
    free_fired, free_ends, tp = fired.copy(), ends.copy(), 0.0
    for d in [0] + [s * k for k in range(1, tolerance + 1) for s in (-1, 1)]:
        match = np.zeros_like(ends)  # match[t]: the end at t takes the firing at t + d
        lo, hi = max(0, -d), len(ends) - max(0, d)
        match[lo:hi] = free_ends[lo:hi] & free_fired[lo + d:hi + d]
        free_ends &= ~match
        free_fired[lo + d:hi + d] &= ~match[lo:hi]
        tp += float(match.sum())
    precision = tp / max(1.0, float(fired.sum()))
    recall = tp / max(1.0, float(ends.sum()))
    f1 = 0.0 if tp == 0 else 2 * precision * recall / (precision + recall)
    return precision, recall, f1


def default_schedule():
    """The toy's slope schedule: a = min(5, 0.2 + 0.04 epoch) (HM-LSTM's rate, a wide start;
    train's epoch is 300 updates)."""
    return SlopeSchedule(a_max=5.0, rate=0.04, a_0=0.2)


@limit_threads
def train(seed=0, updates=1500, batch=32, T=40, hidden_sizes=(3, 16), gating="discrete",
          lr=1e-2, schedule=None, updates_per_epoch=300, clip=1.0, z_penalty=0.05, rule="sum",
          p_rule=0.8, readout_hidden=32, top_indicator=False, top_down=True, penalty_start=0,
          penalty_warmup=0, lr_final=None, progress=True):
    """Train an M3LSTM and a Readout of [h^1; ...; h^L] on the toy; returns (model, readout,
    history).

    Loss: next-symbol cross-entropy + lam * mean(z^1); lam = 0 before update penalty_start,
    then z_penalty (ramped linearly over penalty_warmup updates if > 0); no cost for L = 1,
    which has no indicator: hidden_sizes=(H,) is a plain LSTM. Slope annealing (on): a =
    schedule(update / updates_per_epoch), default_schedule() if None. top_down=False holds U_td
    at 0 (no top-down term in Eq. 10, so layer 1 never hears layer 2). lr_final: the learning
    rate decays linearly from lr to lr_final over the run (None: constant). history: "loss"
    (cross-entropy) and "rate" (mean z^1) per update, and the final "slope".
    """
    schedule = default_schedule() if schedule is None else schedule
    updates = check_int("updates", updates, low=1)
    upe = check_float("updates_per_epoch", updates_per_epoch, low=0.0, low_open=True)
    z_penalty = check_float("z_penalty", z_penalty, low=0.0)
    penalty_start = check_int("penalty_start", penalty_start, low=0)
    penalty_warmup = check_int("penalty_warmup", penalty_warmup, low=0)
    lr_final = None if lr_final is None else check_float("lr_final", lr_final, low=0.0)
    rng = np.random.default_rng(seed)
    V = vocab_of(rule)
    model = M3LSTM(V, hidden_sizes, rng, gating=gating, top_indicator=top_indicator)
    td_keys = [] if top_down else without_top_down(model)
    head = Readout(sum(model.hidden_sizes), V, rng, readout_hidden)
    opt = Adam({**model.params, **head.params}, lr=lr)
    history = {"loss": [], "rate": []}
    for u in tqdm(range(updates), disable=not progress, desc="boundary toy"):
        slope = schedule(u / upe)
        if lr_final is not None:  # linear decay from lr to lr_final over the run
            opt.lr = lr + (lr_final - lr) * u / max(1, updates - 1)
        data = make_batch(rng, batch, T, rule=rule, p_rule=p_rule)
        out, cache = model.forward(data.x, slope=slope)
        loss, dfeat, g_ro = head.loss_and_grad(model.concat_h(out.h), data.target)
        if not np.isfinite(loss):
            raise FloatingPointError(f"boundary toy: loss is {loss} at update {u}")
        ramp = min(1.0, (u + 1 - penalty_start) / penalty_warmup) if penalty_warmup else 1.0
        lam = 0.0 if u < penalty_start else z_penalty * ramp
        dz = None
        if model.has_z(1):  # d(lam * mean z^1) / dz^1
            dz = (np.full_like(out.z[0], lam / (T * batch)),) + (None,) * (model.L - 1)
        dout = out._replace(h=model.split_h(dfeat), z=dz, final=None)
        _, g_m = model.backward(dout, cache)
        for k in td_keys:
            g_m[k][...] = 0.0
        grads, _ = clip_by_global_norm({**g_m, **g_ro}, clip)
        opt.step(grads)
        history["loss"].append(loss)
        history["rate"].append(float(out.z[0].mean()))
    history["slope"] = slope
    return model, head, history


def evaluate(model, head, slope, seed=123, batch=64, T=60, burn_in=5, rule="sum", p_rule=0.8,
             tolerance=0):
    """On fresh sequences: (precision, recall, F1) of z^1 after the first burn_in steps
    (boundary_f1 with that tolerance), and the next-symbol cross-entropy over all steps."""
    data = make_batch(np.random.default_rng(seed), batch, T, rule=rule, p_rule=p_rule)
    out, _ = model.forward(data.x, slope=slope)
    loss = head.loss_and_grad(model.concat_h(out.h), data.target)[0]
    return (*boundary_f1(out.z[0][burn_in:, :, 0], data.ends[burn_in:], tolerance), loss)


def word_positions(data):
    """(first, pos), two (T, B) int arrays: the first symbol of the word that step t belongs to,
    and the step's position in that word (0 = its first symbol). Step 0 starts a word."""
    sym = data.x.argmax(-1)
    first, pos = sym.copy(), np.zeros_like(sym)
    for t in range(1, len(sym)):
        start = data.ends[t - 1]
        first[t] = np.where(start, sym[t], first[t - 1])
        pos[t] = np.where(start, 0, pos[t - 1] + 1)
    return first, pos


def mean_by_position(values, data, burn_in=5):
    """{(word's first symbol, position in the word): mean of values (T, B) over those steps},
    after the first burn_in steps (position 0 = first symbol)."""
    first, pos = (a[burn_in:] for a in word_positions(data))
    values = np.asarray(values)[burn_in:]
    keys = sorted({(int(a), int(k)) for a, k in zip(first.ravel(), pos.ravel())})
    return {(a, k): float(values[(first == a) & (pos == k)].mean()) for a, k in keys}


def firing_by_position(model, slope, seed=123, batch=64, T=60, burn_in=5, rule="sum",
                       p_rule=0.8):
    """Where z^1 fires: mean_by_position of z^1 > 0.5 on fresh sequences, the fraction of the
    steps at each (word's first symbol, position in the word) with z^1 = 1."""
    data = make_batch(np.random.default_rng(seed), batch, T, rule=rule, p_rule=p_rule)
    z = model.forward(data.x, slope=slope)[0].z[0][..., 0] > 0.5
    return mean_by_position(z, data, burn_in)


def without_top_down(model):
    """Hold the top-down weights U_td at 0 (no top-down term in Eq. 10: layer 1 never hears
    layer 2). Sets them to 0 and returns their names, whose gradients the caller zeroes."""
    keys = [k for k in model.params if k.startswith("U_td")]
    for k in keys:
        model.params[k][...] = 0.0
    return keys
