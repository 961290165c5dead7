"""Layers built from LSTM sequence layers: the stacked LSTM (Sec. 3.3.1, stacked description) and
the bidirectional LSTM of Fig. 8.
Both are Composites: one flat params dict with keys prefixed by the sublayer ("l0.W", "fw.U").
"""

import numpy as np

from hrl_from_scratch.core.validate import check_array, check_int, check_rng
from hrl_from_scratch.rnn.composite import Composite
from hrl_from_scratch.rnn.lstm import LSTM


class StackedLSTM(Composite):
    """LSTM layers on top of each other: layer l reads layer l-1's hidden sequence.

    forward(x (T, B, D), states0=None) -> ((hs of the top layer, tuple of final states), cache)
    backward((dhs, dfinals), cache) -> ((dx, dstates0), grads); dfinals may be None.
    """

    def __init__(self, input_size, hidden_sizes, rng, peepholes=False, forget_bias=1.0):
        check_int("input_size", input_size, low=1)
        check_rng("rng", rng)
        if not hidden_sizes:
            raise ValueError(f"hidden_sizes: expected a non-empty sequence of ints, "
                             f"got {hidden_sizes!r}")
        sizes = [input_size] + [check_int("hidden_sizes", h, low=1) for h in hidden_sizes]
        layers = {f"l{n}": LSTM(sizes[n], sizes[n + 1], rng, peepholes, forget_bias)
                  for n in range(len(hidden_sizes))}
        super().__init__(layers)
        self.input_size, self.hidden_sizes = input_size, tuple(sizes[1:])

    def forward(self, x, states0=None):
        check_array("x", x, shape=(None, None, self.input_size))
        self._sync()
        states0 = self._check_states(states0, len(self.layers))
        caches, finals, h = [], [], x
        for layer, s0 in zip(self.layers.values(), states0):
            (h, final), c = layer.forward(h, s0)
            caches.append(c)
            finals.append(final)
        return (h, tuple(finals)), caches

    def backward(self, dout, cache):
        dhs, dfinals = dout
        self._sync()
        names = list(self.layers)
        dfinals = (None,) * len(names) if dfinals is None else dfinals
        grads, dstates0 = {}, [None] * len(names)
        for n in reversed(range(len(names))):
            (dhs, dstates0[n]), g = self.layers[names[n]].backward((dhs, dfinals[n]), cache[n])
            self._merge(names[n], g, grads)
        return (dhs, tuple(dstates0)), grads


class BidirectionalLSTM(Composite):
    """Fig. 8: a forward layer reads x_1..x_T, a backward layer reads x_T..x_1; their hidden
    sequences, aligned in time, are concatenated into (T, B, 2H). They meet only at the output.

    forward(x, states0=None) -> ((hs (T, B, 2H), (final_fw, final_bw)), cache); states0 is None
    or (state0_fw, state0_bw), the backward layer's initial state sitting at t = T.
    """

    def __init__(self, input_size, hidden_size, rng, peepholes=False, forget_bias=1.0):
        check_rng("rng", rng)
        super().__init__({"fw": LSTM(input_size, hidden_size, rng, peepholes, forget_bias),
                          "bw": LSTM(input_size, hidden_size, rng, peepholes, forget_bias)})
        self.input_size, self.hidden_size = input_size, hidden_size

    def forward(self, x, states0=None):
        check_array("x", x, shape=(None, None, self.input_size))
        self._sync()
        s_fw, s_bw = self._check_states(states0, 2)
        (h_fw, fin_fw), c_fw = self.layers["fw"].forward(x, s_fw)
        (h_bw, fin_bw), c_bw = self.layers["bw"].forward(x[::-1], s_bw)
        hs = np.concatenate([h_fw, h_bw[::-1]], axis=2)
        return (hs, (fin_fw, fin_bw)), (c_fw, c_bw)

    def backward(self, dout, cache):
        dhs, dfinals = dout
        self._sync()
        H = self.hidden_size
        d_fw, d_bw = (None, None) if dfinals is None else dfinals
        dh_fw = None if dhs is None else dhs[:, :, :H]
        dh_bw = None if dhs is None else dhs[::-1, :, H:]
        (dx_fw, ds_fw), g_fw = self.layers["fw"].backward((dh_fw, d_fw), cache[0])
        (dx_bw, ds_bw), g_bw = self.layers["bw"].backward((dh_bw, d_bw), cache[1])
        grads = {}
        self._merge("fw", g_fw, grads)
        self._merge("bw", g_bw, grads)
        return (dx_fw + dx_bw[::-1], (ds_fw, ds_bw)), grads
