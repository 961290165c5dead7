"""The gated multiscale LSTM (M3LSTM) of Sec. 3.4.1.1, Eqs. (6)-(10): a stack of L LSTM layers,
each with one scalar boundary indicator z per step that selects UPDATE, COPY or FLUSH.

The same cell is the HM-LSTM of Chung, Ahn and Bengio (ICLR 2017); where the dissertation is
silent (z^0 = 1, h^0 = x, the hard sigmoid's slope, the straight-through rule) this follows that
paper. Per layer l and step t (rnn/m3lstm_step.py holds the lines):
    s = h_{t-1}^l U^l + z_{t-1}^l h_{t-1}^{l+1} U_td^l + z_t^{l-1} h_t^{l-1} W^l + b^l     (10)
    f, i, o, g, z = sigm, sigm, sigm, tanh, hard_sigm over the slices of s                (9)
    UPDATE (z_{t-1}^l = 0, z_t^{l-1} = 1): m = f m_{t-1} + i g,  h = o tanh(m)            (7, 8)
    COPY   (z_{t-1}^l = 0, z_t^{l-1} = 0): m = m_{t-1},          h = h_{t-1}
    FLUSH  (z_{t-1}^l = 1):                m = i g,              h = o tanh(m)
Shapes: batch rows, `h @ U` for the text's `U h`. Sequences are time-major (T, B, D).

Parameters of layer l = 1..L (names carry the layer number; H_0 = D, n_l = 4 H_l + 1):
    W{l}    (H_{l-1}, n_l)   bottom-up, from x (l = 1) or h^{l-1}
    U{l}    (H_l, n_l)       recurrent
    U_td{l} (H_{l+1}, n_l)   top-down, from h^{l+1}_{t-1}; absent on the top layer
    b{l}    (n_l,)           bias; columns f | i | o | g | z
    p_f{l}, p_i{l}, p_o{l} (H_l,)  diagonal peepholes (peepholes=True only)
Top layer: with top_indicator=True (default, the dissertation's Fig. 23: one indicator per layer)
the top layer has a z column too, and since no layer sits above it its z only selects FLUSH at the
next step. With top_indicator=False (the HM-LSTM) it has n_L = 4 H_L columns and z^L = 0: the top
layer only updates (when the layer below fires) or copies.

Initialisation: W, U, U_td Glorot-uniform; b = 0 except the forget bias +1 (the usual LSTM
choice: remember by default) and the z bias `z_bias` (default 0, which puts hard_sigm(s_z) at 0.5,
the decision threshold, so indicators start undecided and fire on about half the steps).

Gating: "soft" uses z = hard_sigm(s_z) in [0, 1] (exact gradient); "discrete" uses z = 1[z~ > 0.5]
and the straight-through estimator (rnn/slope.py). In both modes the gradient reaches z through the
product-form selectors and through the gated top-down and bottom-up terms.

This is the readable reference: forward is a loop over time of the layer-step functions of
rnn/m3lstm_step.py, backward the reversed loop (the ones the gradient check checks and the lessons
show). fast/m3lstm.FastM3LSTM computes the same with the same API, faster; training uses it.
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core import init
from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import (
    check_choice,
    check_float,
    check_grad,
    check_input,
    check_int,
    check_rng,
)
from hrl_from_scratch.rnn.lstm import gate_slice
from hrl_from_scratch.rnn.m3lstm_step import layer_step_backward, layer_step_forward
from hrl_from_scratch.rnn.slope import GATINGS


class M3State(NamedTuple):
    """Recurrent state: tuples over layers of h (B, H_l), m (B, H_l) and z (B, 1)."""

    h: tuple
    m: tuple
    z: tuple


class M3Output(NamedTuple):
    """Sequence output: h and z tuples over layers, (T, B, H_l) and (T, B, 1); the final state."""

    h: tuple
    z: tuple
    final: M3State


class M3LSTM(Module):
    """Stack of L gated multiscale LSTM layers; see the module docstring for equations and names."""

    def __init__(self, input_size, hidden_sizes=(5, 5), rng=None, gating="soft", slope=1.0,
                 top_indicator=True, peepholes=False, z_bias=0.0, dtype=np.float64):
        super().__init__()
        self.input_size = check_int("input_size", input_size, low=1)
        if not isinstance(hidden_sizes, (tuple, list)) or len(hidden_sizes) < 1:
            raise ValueError(f"hidden_sizes: expected a tuple with one size per layer (L >= 1), "
                             f"got {hidden_sizes!r}")
        self.hidden_sizes = tuple(check_int("hidden_sizes", H, low=1) for H in hidden_sizes)
        self.L = len(self.hidden_sizes)
        check_rng("rng", rng)
        self.gating = check_choice("gating", gating, GATINGS)
        self.slope = check_float("slope", slope, low=0.0, low_open=True)
        self.top_indicator = bool(top_indicator)
        self.peepholes = bool(peepholes)
        z_bias = check_float("z_bias", z_bias)
        sizes = (self.input_size,) + self.hidden_sizes
        for l in range(1, self.L + 1):
            H, n = sizes[l], self._n_cols(l)
            b = np.zeros(n)
            b[gate_slice("f", H)] = 1.0
            if self.has_z(l):
                b[gate_slice("z", H)] = z_bias
            self.params[f"W{l}"] = init.xavier_uniform(rng, sizes[l - 1], n)
            self.params[f"U{l}"] = init.xavier_uniform(rng, H, n)
            if l < self.L:
                self.params[f"U_td{l}"] = init.xavier_uniform(rng, sizes[l + 1], n)
            self.params[f"b{l}"] = b
            if self.peepholes:
                for k in ("p_f", "p_i", "p_o"):
                    self.params[f"{k}{l}"] = init.uniform(rng, (H,), -0.1, 0.1)
        self.astype(dtype)

    def has_z(self, l):
        """Whether layer l (1-based) computes an indicator: all but a top layer without one."""
        return l < self.L or self.top_indicator

    def _n_cols(self, l):
        return gate_slice("z" if self.has_z(l) else "g", self.hidden_sizes[l - 1]).stop

    def layer_params(self, l):
        """The parameters of layer l (1-based) under their generic names W, U, U_td, b, p_*."""
        return {k: self.params[f"{k}{l}"] for k in ("W", "U", "U_td", "b", "p_f", "p_i", "p_o")
                if f"{k}{l}" in self.params}

    # ---------------------------------------------------------------- state and validation
    def initial_state(self, batch):
        """Zeros for h, m and z of every layer (z = 0: no layer flushes at the first step)."""
        batch = check_int("batch", batch, low=1)
        dt = self.params["W1"].dtype
        return M3State(tuple(np.zeros((batch, H), dt) for H in self.hidden_sizes),
                       tuple(np.zeros((batch, H), dt) for H in self.hidden_sizes),
                       tuple(np.zeros((batch, 1), dt) for _ in self.hidden_sizes))

    def _dtype(self):
        return self.params["W1"].dtype

    def _check_layers(self, name, part, lead, width=None, allow_none=False, grad=False):
        """part: one array per layer, each of shape lead + (H_l,), or lead + (width,) if given.
        Returns a list of the module's own arrays in its dtype (core/validate.check_input), or,
        grad=True, of the checked gradients (check_grad); None entries stay None."""
        if not isinstance(part, (tuple, list)) or len(part) != self.L:
            got = type(part).__name__
            if isinstance(part, (tuple, list)):
                got += f" of length {len(part)}"
            raise ValueError(f"{name}: expected a tuple of {self.L} arrays, got {got}")
        check, out = check_grad if grad else check_input, []
        for k, a in enumerate(part):
            H = self.hidden_sizes[k] if width is None else width
            out.append(None if a is None and allow_none else
                       check(f"{name}[{k}]", a, (*lead, H), self._dtype()))
        return out

    def _check_state(self, name, state, B):
        if not isinstance(state, M3State):
            raise ValueError(  # noqa: TRY004 (house rule: bad input raises ValueError)
                f"{name}: expected an M3State(h, m, z), got {type(state).__name__}")
        return M3State(*(tuple(self._check_layers(f"{name}.{field}", getattr(state, field),
                                                  (B,), width))
                         for field, width in (("h", None), ("m", None), ("z", 1))))

    def _check_dout(self, dout, T, B):
        """dout: an M3Output whose h, z (tuples over layers) and final may be None, as may any
        entry; every given array must have its output's exact shape (no broadcasting) and be
        finite. Returns (dh list, dz list, [dh_final, dm_final, dz_final] lists), None for zero.
        """
        if not isinstance(dout, M3Output):
            raise ValueError(f"dout: expected an M3Output(h, z, final), got {type(dout).__name__}")
        none = [None] * self.L
        dh, dz = ([none if getattr(dout, field) is None else
                   self._check_layers(f"dout.{field}", getattr(dout, field), (T, B), width, True,
                                      True)
                   for field, width in (("h", None), ("z", 1))])
        if dout.final is None:
            return dh, dz, [none, none, none]
        if not isinstance(dout.final, M3State):
            raise ValueError(f"dout.final: expected None or an M3State, "
                             f"got {type(dout.final).__name__}")
        dfinal = [none if getattr(dout.final, field) is None else
                  self._check_layers(f"dout.final.{field}", getattr(dout.final, field), (B,),
                                     width, True, True)
                  for field, width in (("h", None), ("m", None), ("z", 1))]
        return dh, dz, dfinal

    def _check_slope(self, slope):
        return self.slope if slope is None else check_float("slope", slope, low=0.0, low_open=True)

    def _check_forward(self, x, state0, slope, z_given, copy=True):
        """Validate forward's inputs; returns the module's own copies of x, state0 (or the zero
        state) and z_given (or None), in its dtype, and the slope. copy=False leaves x uncopied
        (only cast), for a forward that copies it into arrays of its own."""
        x = check_input("x", x, (None, None, self.input_size), self._dtype(), copy)
        T, B, _ = x.shape
        state = self.initial_state(B) if state0 is None else self._check_state("state0", state0, B)
        slope = self._check_slope(slope)
        if z_given is not None:
            if not isinstance(z_given, (tuple, list)) or len(z_given) != self.L:
                raise ValueError(f"z_given: expected a tuple of {self.L} arrays (T, B, 1), "
                                 f"got {type(z_given).__name__}")
            z_given = tuple(check_input(f"z_given[{k}]", zg, (T, B, 1), self._dtype())
                            for k, zg in enumerate(z_given))
        return x, state, slope, z_given

    def _check_recorder(self, batch, T_max, state0, slope):
        """Validate recorder's arguments; returns (batch, T_max, state0 or zeros, slope)."""
        batch = check_int("batch", batch, low=1)
        T_max = check_int("T_max", T_max, low=1)
        state = self.initial_state(batch) if state0 is None else self._check_state("state0",
                                                                                    state0, batch)
        return batch, T_max, state, self._check_slope(slope)

    # ---------------------------------------------------------------- one step
    def _step(self, x_t, state, slope, z_given_t=None):
        """All layers, bottom to top, at one step. Returns (new_state, list of layer caches)."""
        B = x_t.shape[0]
        hs, ms, zs, caches = [], [], [], []
        h_below, z_below = x_t, np.ones((B, 1), x_t.dtype)  # h_t^0 = x_t, z_t^0 = 1
        for l in range(1, self.L + 1):
            k = l - 1
            h_above_prev = state.h[k + 1] if l < self.L else None
            zg = z_given_t[k] if (z_given_t is not None and self.has_z(l)) else None
            h, m, z, cache = layer_step_forward(
                self.layer_params(l), self.hidden_sizes[k], state.h[k], state.m[k], state.z[k],
                h_below, z_below, h_above_prev, slope, self.gating, zg)
            hs.append(h)
            ms.append(m)
            zs.append(z)
            caches.append(cache)
            h_below, z_below = h, z
        return M3State(tuple(hs), tuple(ms), tuple(zs)), caches

    # ---------------------------------------------------------------- sequence
    def forward(self, x, state0=None, slope=None, z_given=None):
        """Run Eqs. (6)-(10) over a sequence x (T, B, D) from state0 (zeros if None): a plain
        loop over time of _step (the layer-step functions of rnn/m3lstm_step.py).

        slope: the hard sigmoid's slope a for this call (default: self.slope; anneal it with
        rnn.slope.SlopeSchedule). z_given: optional tuple over layers of (T, B, 1) indicator
        values that replace the computed ones (z frozen; ignored on a top layer without an
        indicator); backward then also returns their gradient.
        Returns (M3Output(h, z, final), cache); cache["steps"][t][k] is layer k+1's StepCache at
        step t (its selectors zF, zU, zC, s_z and slope are what the lessons plot).
        """
        x, state, slope, z_given = self._check_forward(x, state0, slope, z_given)
        T, B, _ = x.shape
        steps = []
        h_seq = [np.empty((T, B, H), x.dtype) for H in self.hidden_sizes]
        z_seq = [np.empty((T, B, 1), x.dtype) for _ in self.hidden_sizes]
        for t in range(T):
            zg_t = None if z_given is None else tuple(zg[t] for zg in z_given)
            state, caches = self._step(x[t], state, slope, zg_t)
            steps.append(caches)
            for k in range(self.L):
                h_seq[k][t], z_seq[k][t] = state.h[k], state.z[k]
        final = M3State(*(tuple(a.copy() for a in part) for part in state))  # not the cache's
        out = M3Output(tuple(h_seq), tuple(z_seq), final)
        return out, {"steps": steps, "z_given": z_given is not None, "T": T, "B": B}

    def recorder(self, batch, T_max, state0=None, slope=None):
        """forward one step at a time, for callers that choose each input from the last output
        (rollouts): rec.step(x_t) -> (h tuple (B, H_l), z tuple (B, 1)) for up to T_max steps,
        then backward(dout, rec.cache()) is BPTT over the steps taken. Checks its arguments here,
        once; rec.step does not check x_t (it copies it)."""
        batch, T_max, state, slope = self._check_recorder(batch, T_max, state0, slope)
        return StepRecorder(self, batch, T_max, state, slope)

    def backward(self, dout, cache):
        """BPTT over the cache of forward (or of a recorder): a reversed loop over time; within
        a step, layers from top to bottom (layer_step_backward).

        dout: an M3Output of gradients (any entry may be None for zero), dout.final an M3State.
        Returns ((dx, dstate0), grads), or ((dx, dstate0, dz_given), grads) after a forward
        with z_given. The top layer is handled first because layer l+1 at step t reads h_t^l and
        z_t^l; layer l at step t reads h_{t-1}^{l+1}, whose gradient is carried to step t-1.
        """
        T, B, L = cache["T"], cache["B"], self.L
        dh_out, dz_out, dfinal = self._check_dout(dout, T, B)
        dt = self._dtype()
        zero = M3State(*self.initial_state(B))
        dh_c = [_or_zero(dfinal[0][k], zero.h[k]) for k in range(L)]
        dm_c = [_or_zero(dfinal[1][k], zero.m[k]) for k in range(L)]
        dz_c = [_or_zero(dfinal[2][k], zero.z[k]) for k in range(L)]
        grads = self.zero_grads()
        dx = np.zeros((T, B, self.input_size), dt)
        dz_given = [np.zeros((T, B, 1), dt) for _ in range(L)] if cache["z_given"] else None
        for t in reversed(range(T)):
            new_h, new_m, new_z = [None] * L, [None] * L, [None] * L
            dh_from_above, dz_from_above = 0.0, 0.0
            for k in reversed(range(L)):
                l = k + 1
                dh = dh_c[k] + dh_from_above + (0.0 if dh_out[k] is None else dh_out[k][t])
                dz = dz_c[k] + dz_from_above + (0.0 if dz_out[k] is None else dz_out[k][t])
                dh = np.broadcast_to(dh, zero.h[k].shape)
                dz = np.broadcast_to(dz, zero.z[k].shape)
                if dz_given is not None and self.has_z(l):
                    dz_given[k][t] = dz
                p = self.layer_params(l)
                d, g = layer_step_backward(p, dh, dm_c[k], dz, cache["steps"][t][k])
                for name, val in g.items():
                    grads[f"{name}{l}"] += val
                new_h[k], new_m[k], new_z[k] = d["dh_prev"], d["dm_prev"], d["dz_prev"]
                if d["dh_above_prev"] is not None:
                    new_h[k + 1] = new_h[k + 1] + d["dh_above_prev"]
                dh_from_above, dz_from_above = d["dh_below"], d["dz_below"]
            dx[t] = dh_from_above  # the bottom layer's dh_below is dx_t; z^0 = 1 is a constant
            dh_c, dm_c, dz_c = new_h, new_m, new_z
        dstate0 = M3State(tuple(dh_c), tuple(dm_c), tuple(dz_c))
        dinputs = (dx, dstate0) if dz_given is None else (dx, dstate0, tuple(dz_given))
        return dinputs, grads

    # ---------------------------------------------------------------- features for heads
    def concat_h(self, h):
        """Join every layer's h along the last axis: (..., sum H_l); heads read all levels."""
        return np.concatenate(h, axis=-1)

    def split_h(self, dfeatures):
        """Backward of concat_h: split (..., sum H_l) into the per-layer tuple."""
        edges = np.cumsum(self.hidden_sizes)[:-1]
        return tuple(np.split(dfeatures, edges, axis=-1))


class StepRecorder:
    """M3LSTM.forward one step at a time (M3LSTM.recorder): step t runs _step on x_t and keeps
    its layer caches, so that cache() is the cache forward would have returned for the inputs
    given so far, and M3LSTM.backward runs on it directly.

        rec = net.recorder(B, T_max)
        h, z = rec.step(x_t)            # tuples over layers of (B, H_l) and (B, 1), copies
        cache = rec.cache()             # for net.backward
    """

    def __init__(self, net, B, T_max, state0, slope):
        self.net, self.B, self.T_max, self.state, self.slope = net, B, T_max, state0, slope
        self.steps = []

    def step(self, x_t):
        """One step of every layer from x_t (B, D), which is copied (not checked)."""
        if len(self.steps) >= self.T_max:
            raise ValueError(f"step: expected at most T_max = {self.T_max} steps, got one more")
        x_t = np.array(x_t, dtype=self.net.params["W1"].dtype)
        self.state, caches = self.net._step(x_t, self.state, self.slope)
        self.steps.append(caches)
        return tuple(h.copy() for h in self.state.h), tuple(z.copy() for z in self.state.z)

    def cache(self):
        """forward's cache over the steps taken."""
        if not self.steps:
            raise ValueError("cache: expected at least one step, got none")
        return {"steps": list(self.steps), "z_given": False, "T": len(self.steps), "B": self.B}


def _or_zero(a, zero):
    return zero if a is None else a
