"""The networks of Figs. 22 and 23: a recurrent base shared by the critic's dueling head (Eq. 12)
and the actor's softmax head, and a separate predictor of the next observation and the reward.

The base is stepped one time step at a time during a rollout (the actions depend on its output)
and records every step, so the update is one BPTT pass over the whole episode:

    run = base.start(B, T_max)                  # arrays for up to T_max steps, zero state
    base.advance(run, x_t) -> (features (B, F), z (B, L) or None)
    base.finish(run) -> cache                   # the cache of the steps taken
    base.forward_sequence(x (T, B, D)) -> (features (T, B, F), cache)   # inputs known up front
    base.backward(dfeatures (T, B, F), cache, dz=None) -> grads (keyed like base.params)

For M3Base the run is the M3LSTM's SequenceRecorder, so the rollout's cache is the fast
sequence path's (rnn/m3lstm_sequence.py) and backward is its BPTT. The readable reference stays:
    base.zero_state(B) -> state;  base.step(x_t, state) -> (features, z, state, step_cache)
steps through the loop of rnn/m3lstm_step.py, and backward given the list of step caches runs
M3LSTM.backward_reference; tests hold the fast path to it within 1e-12.

M3Base wraps rnn.m3lstm.M3LSTM (features = every layer's h concatenated, Fig. 23's heads read all
levels); LSTMBase wraps rnn.lstm.LSTMCell, the flat baseline without indicators.
Shapes: batch rows, so the text's `W h` for one column vector is `h @ W` here.
"""

import numpy as np

from hrl_from_scratch.core.functional import sigmoid, softmax
from hrl_from_scratch.core.layers import DuelingHead, Linear
from hrl_from_scratch.rnn.lstm import LSTMCell
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output

N_ACTIONS = 4


class M3Base:
    """The M3LSTM of Sec. 3.4.1.1 as a stepping feature extractor (features = concat of h^l)."""

    def __init__(self, input_size, hidden_sizes, rng, gating="soft", slope=1.0, peepholes=False,
                 z_bias=0.0, top_indicator=True):
        self.net = M3LSTM(input_size, tuple(hidden_sizes), rng, gating=gating, slope=slope,
                          peepholes=peepholes, z_bias=z_bias, top_indicator=top_indicator)
        self.params = self.net.params
        self.n_features = int(sum(hidden_sizes))
        self.n_layers = len(hidden_sizes)
        self.hidden_sizes = tuple(hidden_sizes)

    def zero_state(self, B):
        return self.net.initial_state(B)

    def step(self, x_t, state):
        """The reference step (the loop of rnn/m3lstm_step.py): (feats, z, state, step_cache)."""
        out, cache = self.net.forward_reference(x_t[None], state)
        feats = self.net.concat_h(tuple(h[0] for h in out.h))
        z = np.concatenate([z[0] for z in out.z], axis=1)
        return feats, z, out.final, cache["steps"][0]

    def start(self, B, T_max):
        return self.net.recorder(B, T_max)

    def advance(self, run, x_t):
        h, z = run.step(x_t)
        return np.concatenate(h, axis=1), np.concatenate(z, axis=1)

    def finish(self, run):
        return run.cache()

    def forward_sequence(self, x):
        out, cache = self.net.forward(x)
        return self.net.concat_h(out.h), cache

    def layer_h(self, feats):
        """Split features (..., F) back into the per-layer h tuple."""
        return self.net.split_h(feats)

    def backward(self, dfeats, cache, dz=None):
        """BPTT from dfeatures (T, B, F) and optionally dz (T, B, L) on the indicators. cache:
        from finish or forward_sequence (the sequence path), or a list of reference step caches
        (M3LSTM.backward_reference)."""
        T, B = dfeats.shape[:2]
        if isinstance(cache, list):
            cache = {"steps": cache, "z_given": False, "T": T, "B": B}
        dz = None if dz is None else tuple(dz[..., [k]] for k in range(self.n_layers))
        dout = M3Output(self.net.split_h(dfeats), dz, None)
        _, grads = self.net.backward(dout, cache)
        return grads


class LSTMBase:
    """One LSTM layer (rnn.lstm.LSTMCell) as the flat baseline: features = h, no indicators."""

    def __init__(self, input_size, hidden_sizes, rng, peepholes=False, **_):
        (H,) = hidden_sizes
        self.cell = LSTMCell(input_size, H, rng, peepholes=peepholes)
        self.params = self.cell.params
        self.n_features = H
        self.n_layers = 0
        self.hidden_sizes = (H,)

    def zero_state(self, B):
        return self.cell.zero_state(B)

    def step(self, x_t, state):
        new, cache = self.cell.step_forward(x_t, state)
        return new.h, None, new, cache

    def start(self, B, T_max):
        return {"state": self.zero_state(B), "caches": []}

    def advance(self, run, x_t):
        f, _, run["state"], c = self.step(x_t, run["state"])
        run["caches"].append(c)
        return f, None

    def finish(self, run):
        return run["caches"]

    def forward_sequence(self, x):
        run = self.start(x.shape[1], x.shape[0])
        return np.stack([self.advance(run, x_t)[0] for x_t in x]), self.finish(run)

    def layer_h(self, feats):
        return (feats,)

    def backward(self, dfeats, step_caches, dz=None):
        grads = self.cell.zero_grads()
        dstate = self.cell.zero_state(dfeats.shape[1])
        for t in reversed(range(dfeats.shape[0])):
            dstate = dstate._replace(h=dstate.h + dfeats[t])
            _, dstate, g = self.cell.step_backward(dstate, step_caches[t])
            for k in grads:
                grads[k] += g[k]
        return grads


def make_base(config, input_size, rng):
    cls = M3Base if config.arch == "m3lstm" else LSTMBase
    return cls(input_size, config.hidden_sizes, rng, gating=config.gating, slope=config.slope,
               peepholes=config.peepholes, z_bias=config.z_bias)


class CompositionalCritic:
    """Eq. (13): V = sum_l V_l with one value head per layer (V_l = h^l w_l + b_l), plus the
    advantage stream of Eq. (12): Q = sum_l V_l + (A - mean_a A).

    The parts telescope (agents/targets.py, telescoping_targets): V_1 predicts the discounted
    reward up to the end of the current layer-1 segment, V_l the reward after the end of the
    current layer-(l-1) segment up to the end of the current layer-l segment, V_L the rest of
    the episode; the parts' targets add up to the return Q is regressed on, so every reward is
    counted once and the two losses agree.
    Departure: the text's second line of Eq. (13) is ambiguous; this is the telescoping reading.
    """

    def __init__(self, hidden_sizes, n_actions, rng):
        self.hidden_sizes = tuple(hidden_sizes)
        self.params = {}
        for k, H in enumerate(hidden_sizes, 1):
            self.params[f"w_V{k}"] = rng.uniform(-1, 1, (H, 1)) * np.sqrt(6.0 / (H + 1))
            self.params[f"b_V{k}"] = np.zeros(1)
        F = int(sum(hidden_sizes))
        self.params["W_A"] = rng.uniform(-1, 1, (F, n_actions)) * np.sqrt(6.0 / (F + n_actions))
        self.params["b_A"] = np.zeros(n_actions)

    def layer_values(self, feats):
        """V_l for every layer, (N, L)."""
        edges = np.cumsum(self.hidden_sizes)[:-1]
        hs = np.split(feats, edges, axis=-1)
        return np.concatenate([h @ self.params[f"w_V{k}"] + self.params[f"b_V{k}"]
                               for k, h in enumerate(hs, 1)], axis=1)

    def forward(self, feats):
        """Eq. (13) then Eq. (12): Q = sum_l V_l + A - mean_a A. Returns (Q (N, 4), cache)."""
        V_l = self.layer_values(feats)
        A = feats @ self.params["W_A"] + self.params["b_A"]
        Q = V_l.sum(axis=1, keepdims=True) + A - A.mean(axis=1, keepdims=True)
        return Q, (feats, V_l)

    def backward(self, dQ, cache, dV_l=None):
        """Gradients from dQ (N, 4) and optionally from losses on each V_l directly (N, L)."""
        feats, V_l = cache
        p = self.params
        dV = dQ.sum(axis=1, keepdims=True)
        dA = dQ - dQ.mean(axis=1, keepdims=True)
        dVl = np.repeat(dV, V_l.shape[1], axis=1) if dV_l is None else dV + dV_l
        edges = np.cumsum(self.hidden_sizes)[:-1]
        hs = np.split(feats, edges, axis=-1)
        grads = {"W_A": feats.T @ dA, "b_A": dA.sum(axis=0)}
        dfeats = [dVl[:, [k]] @ p[f"w_V{k + 1}"].T for k in range(len(hs))]
        for k, h in enumerate(hs):
            grads[f"w_V{k + 1}"] = h.T @ dVl[:, [k]]
            grads[f"b_V{k + 1}"] = dVl[:, k].sum(keepdims=True)
        return (np.concatenate(dfeats, axis=1) + dA @ p["W_A"].T,), grads


class ActorCritic:
    """Fig. 23: base -> features; critic Q = V + A (Eq. 12, or Eq. 13's sum of layer values);
    actor logits over the 4 actions, pi = softmax(logits)."""

    def __init__(self, config, rng):
        self.config = config
        self.base = make_base(config, config.input_size, rng)
        F = self.base.n_features
        if config.critic == "compositional":
            self.critic = CompositionalCritic(self.base.hidden_sizes, N_ACTIONS, rng)
        else:
            self.critic = DuelingHead(F, N_ACTIONS, rng)
        self.actor = Linear(F, N_ACTIONS, rng)
        self.parts = {"base": self.base, "critic": self.critic, "actor": self.actor}

    def heads(self, feats):
        """(Q, logits, pi, caches) for features (N, F)."""
        Q, c_cache = self.critic.forward(feats)
        logits, a_cache = self.actor.forward(feats)
        return Q, logits, softmax(logits), (c_cache, a_cache)

    def policy(self, feats):
        """pi = softmax(logits) alone, for the rollout's action choice (features (N, F) made by
        the base, so the actor's input check is skipped)."""
        p = self.actor.params
        e = feats @ p["W"]
        e += p["b"]
        e -= e.max(axis=1, keepdims=True)        # functional.softmax, its steps in place
        np.exp(e, out=e)
        e /= e.sum(axis=1, keepdims=True)
        return e

    def heads_backward(self, dQ, dlogits, caches, dV_l=None):
        c_cache, a_cache = caches
        if dV_l is None:
            (df_c,), g_c = self.critic.backward(dQ, c_cache)
        else:
            (df_c,), g_c = self.critic.backward(dQ, c_cache, dV_l)
        (df_a,), g_a = self.actor.backward(dlogits, a_cache)
        return df_c + df_a, g_c, g_a


class Predictor:
    """Fig. 22's predictor: the same topology as the base, fed [obs_t, one-hot a_t] (8 inputs),
    predicting the next observation (4 sigmoids) and the reward (1 linear output)."""

    def __init__(self, config, rng):
        self.base = make_base(config, 4 + N_ACTIONS, rng)
        self.out = Linear(self.base.n_features, 5, rng)
        self.parts = {"base": self.base, "out": self.out}

    def forward(self, x):
        """x (T, B, 8) -> (p_next_obs (T, B, 4), r_hat (T, B), cache)."""
        T, B, _ = x.shape
        feats, caches = self.base.forward_sequence(x)
        y, o_cache = self.out.forward(feats.reshape(T * B, -1))
        y = y.reshape(T, B, 5)
        return sigmoid(y[..., :4]), y[..., 4], (caches, o_cache, T, B)

    def backward(self, dy, cache):
        """dy (T, B, 5): gradient w.r.t. the pre-sigmoid logits and the reward output."""
        caches, o_cache, T, B = cache
        (dfeats,), g_out = self.out.backward(dy.reshape(T * B, 5), o_cache)
        g_base = self.base.backward(dfeats.reshape(T, B, -1), caches)
        return g_base, g_out


def flat_params(parts):
    """One dict {'part/name': array} sharing the arrays of every part (for Adam and checkpoints)."""
    return {f"{name}/{k}": v for name, part in parts.items() for k, v in part.params.items()}


def flat_grads(named_grads):
    return {f"{name}/{k}": v for name, g in named_grads.items() for k, v in g.items()}
