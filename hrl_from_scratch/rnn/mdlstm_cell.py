"""The cell of the multidimensional multidirectional LSTM (Sec. 3.3.2, Figs. 7, 9, 10).

Cell variant: the *averaged-forget* MDLSTM cell. Graves, Fernandez & Schmidhuber (2007) give a
cell at grid position (r, c) one forget gate per incoming dimension k and the cell update
    m = i * g + sum_k f_k * m_k,
where m_k is the cell of the predecessor along dimension k (the neighbour above, the neighbour
to the left, and, when the grid is also recurrent in time, the same cell at the previous step).
With two or three forget gates near 1, sum_k f_k approaches 2 or 3 and m grows geometrically
along the diagonals of the sweep. Here the forget-weighted predecessors are averaged over the
N(r, c) predecessors that exist (off-grid neighbours do not count):
    m = i * g + (1 / N) * sum_k f_k * m_k
so the total weight on the past is at most 1, |m| can grow at most by 1 per step along any path,
and each f_k can start at the usual forget bias of 1. A cell with one predecessor (a 1-D chain)
is exactly the ordinary LSTM; a corner cell with none is m = i * g.
Departure: the text gives no cell equations; this is Graves' cell with the forget sum averaged,
for the stability reason above.

Gates, in order f_<dim> for each incoming dimension, then i, o, g (Eq. (9)'s order, with one f per
dimension). With s = x W + sum_k h_k U_k + b:
    f_k = sigm(s_fk), i = sigm(s_i), o = sigm(s_o), g = tanh(s_g), h = o * tanh(m).
Rows are batch entries (`h @ U` for the text's `U h`). Every parameter carries a leading
direction axis, so the four directional sublayers (their own weights each) run in one batched
matmul: x (n_dir, M, D) @ W (n_dir, D, G) -> (n_dir, M, G), M = batch x cells.
"""

import numpy as np

from hrl_from_scratch.core import init
from hrl_from_scratch.core.functional import sigmoid_into, tanh_into
from hrl_from_scratch.core.module import Module
from hrl_from_scratch.core.validate import check_input, check_int, check_rng
from hrl_from_scratch.rnn.lstm import LSTMState, gate_slice
from hrl_from_scratch.rnn.sequence import check_state


def _T(A):
    """Transpose the last two axes of a stack of matrices."""
    return np.swapaxes(A, -1, -2)


class MDLSTMCell(Module):
    """One averaged-forget MDLSTM step for a stack of directions.

    dims: the names of the incoming dimensions, ("up", "left") for a 2-D sweep, plus "time" when
    the grid is recurrent in time. Params: W (n_dir, D, G), U_<dim> (n_dir, H, G), b (n_dir, G),
    G = (len(dims) + 3) H.
    """

    def __init__(self, input_size, hidden_size, rng, dims=("up", "left"), n_directions=4,
                 forget_bias=1.0, dtype=np.float64):
        super().__init__()
        self.input_size = D = check_int("input_size", input_size, low=1)
        self.hidden_size = H = check_int("hidden_size", hidden_size, low=1)
        self.n_directions = nd = check_int("n_directions", n_directions, low=1, high=4)
        check_rng("rng", rng)
        if not dims or len(set(dims)) != len(dims):
            raise ValueError(f"dims: expected distinct dimension names, got {dims!r}")
        self.dims = tuple(dims)
        self.gates = tuple(f"f_{k}" for k in self.dims) + ("i", "o", "g")
        G = gate_slice(self.gates[-1], H, self.gates).stop
        b = np.zeros((nd, G))
        for k in self.dims:
            b[:, self.gate_slice(f"f_{k}")] = forget_bias
        params = {"W": np.stack([init.xavier_uniform(rng, D, G) for _ in range(nd)])}
        for k in self.dims:
            params[f"U_{k}"] = np.stack([np.concatenate(
                [init.orthogonal(rng, (H, H)) for _ in self.gates], axis=1) for _ in range(nd)])
        params["b"] = b
        self.params = {k: v.astype(dtype) for k, v in params.items()}

    def gate_slice(self, name):
        """Columns of gate `name` (f_up, f_left, f_time, i, o, g) in the G-wide pre-activation
        (rnn.lstm.gate_slice over this cell's gate order)."""
        return gate_slice(name, self.hidden_size, self.gates)

    def direction(self, d):
        """A one-direction cell whose params are views of direction d's slices of this one."""
        view = MDLSTMCell.__new__(MDLSTMCell)
        view.__dict__.update(self.__dict__)
        view.n_directions = 1
        view.params = {k: v[d:d + 1] for k, v in self.params.items()}
        return view

    def step_forward(self, x, preds, inv_n):
        """x (n_dir, M, D); preds: {dim: LSTMState(h, m) each (n_dir, M, H)}; inv_n (M, 1) = 1/N.

        s = x W + sum_k h_k U_k + b; m = i g + inv_n sum_k f_k m_k; h = o tanh(m).
        """
        p = self.params
        state, cache = self.recurrent_step_forward(x @ p["W"] + p["b"][:, None, :], preds, inv_n)
        return state, (x, cache)

    def recurrent_step_forward(self, s_in, preds, inv_n):
        """The step from its input term s_in = x W + b (n_dir, M, G): s = s_in + sum_k h_k U_k.

        A predecessor given as None is zero (no state to read, e.g. the first step of a
        sequence without an initial state): its products are skipped.
        """
        p = self.params
        s = s_in
        for k in self.dims:
            if preds[k] is not None:
                s = s + preds[k].h @ p[f"U_{k}"]
        # the sigmoid gates f_<dim>..., i, o come first, g last: one sigmoid call for all of them
        n_sig = self.gate_slice("g").start
        with np.errstate(over="ignore"):   # exp overflows to inf in the saturated tails: exact
            sig = sigmoid_into(s[..., :n_sig], np.empty(s.shape[:-1] + (n_sig,), s.dtype))
            g = tanh_into(s[..., n_sig:], np.empty_like(sig[..., :self.hidden_size]))
            f = {k: sig[..., self.gate_slice(f"f_{k}")] for k in self.dims}
            i, o = sig[..., self.gate_slice("i")], sig[..., self.gate_slice("o")]
            carry = sum(f[k] * preds[k].m for k in self.dims if preds[k] is not None)
            m = i * g + inv_n * carry
            tanh_m = tanh_into(m, np.empty_like(m))
        h = o * tanh_m
        return LSTMState(h, m), (preds, inv_n, f, i, o, g, tanh_m)

    def step_backward(self, dstate, cache):
        """(dstate, cache) -> (dx, {dim: dLSTMState}, grads).

        dm = dm_in + dh o (1 - tanh^2 m); ds_o = dh tanh(m) o (1 - o); ds_i = dm g i (1 - i);
        ds_g = dm i (1 - g^2); ds_fk = dm inv_n m_k f_k (1 - f_k); dm_k = dm inv_n f_k;
        dh_k = ds U_k^T; dx = ds W^T.
        """
        x, rcache = cache
        ds, dpreds, grads = self.recurrent_step_backward(dstate, rcache)
        grads.update(W=_T(x) @ ds, b=ds.sum(axis=1))
        return ds @ _T(self.params["W"]), dpreds, grads

    def recurrent_step_backward(self, dstate, cache):
        """Backward of recurrent_step_forward: (ds = d s_in, {dim: dLSTMState or None},
        grads of the U_k)."""
        p = self.params
        preds, inv_n, f, i, o, g, tanh_m = cache
        dh, dm_in = dstate
        dm = dm_in + dh * o * (1.0 - tanh_m * tanh_m)
        ds = np.empty(o.shape[:2] + (self.gate_slice(self.gates[-1]).stop,), np.result_type(o, dh))
        ds_gate = {name: ds[..., self.gate_slice(name)] for name in self.gates}
        np.multiply(dh * tanh_m, o * (1.0 - o), out=ds_gate["o"])
        np.multiply(dm * g, i * (1.0 - i), out=ds_gate["i"])
        np.multiply(dm * i, 1.0 - g * g, out=ds_gate["g"])
        dm_scaled = dm * inv_n
        live = [k for k in self.dims if preds[k] is not None]
        for k in self.dims:                        # a zero m_k passes no gradient to f_k
            if k in live:
                np.multiply(dm_scaled * preds[k].m, f[k] * (1.0 - f[k]), out=ds_gate[f"f_{k}"])
            else:
                ds_gate[f"f_{k}"][...] = 0.0
        grads = {f"U_{k}": np.zeros_like(p[f"U_{k}"]) for k in self.dims if k not in live}
        dpreds = dict.fromkeys(self.dims)
        for k in live:
            grads[f"U_{k}"] = _T(preds[k].h) @ ds
            dpreds[k] = LSTMState(ds @ _T(p[f"U_{k}"]), dm_scaled * f[k])
        return ds, dpreds, grads

    def forward(self, x, preds, inv_n):
        """Module form: preds is a tuple of LSTMStates in the order of self.dims. x, preds and
        inv_n are copied in (cast to the parameters' dtype), so the cache holds no array of the
        caller's; the returned state is not in the cache."""
        nd, H, dt = self.n_directions, self.hidden_size, self.params["W"].dtype
        x = check_input("x", x, (nd, None, self.input_size), dt)
        M = x.shape[1]
        if not (isinstance(preds, tuple) and len(preds) == len(self.dims)):
            raise ValueError(f"preds: expected a tuple of {len(self.dims)} LSTMStates "
                             f"({self.dims}), got {type(preds).__name__}")
        preds = {k: check_state(f"preds.{k}", st, LSTMState, (nd, M, H), dt)
                 for k, st in zip(self.dims, preds)}
        inv_n = check_input("inv_n", inv_n, (M, 1), dt)
        return self.step_forward(x, preds, inv_n)

    def backward(self, dstate, cache):
        """(dstate, cache) -> ((dx, dpreds tuple in the order of self.dims, None), grads);
        dstate (an LSTMState of (n_dir, M, H) arrays) checked like any dout."""
        x = cache[0]
        dstate = check_state("dstate", dstate, LSTMState, x.shape[:2] + (self.hidden_size,),
                             self.params["W"].dtype, grad=True)
        dx, dpreds, grads = self.step_backward(dstate, cache)
        return (dx, tuple(dpreds[k] for k in self.dims), None), grads
