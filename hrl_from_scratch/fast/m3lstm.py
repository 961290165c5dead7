"""FastM3LSTM: the M3LSTM of rnn/m3lstm.py with the same API (forward, backward, recorder), its
Eqs. (6)-(10) computed over the whole sequence at once (fast/m3lstm_forward.py and
fast/m3lstm_backward.py hold the lines).

What it optimises. The reference runs, per layer and step, three products for Eq. (10) forward
and nine backward, one NumPy call per gate and selector, and allocates every intermediate anew.
Here
  - the products that do not lie on the recurrence leave the time loop: layer 1's input term
    x_t W^1 for all T steps is one product before the loop; every weight gradient is one product
    over all T B rows after it;
  - the products that lie on it are merged: one product per layer and step each way, of the
    gated inputs side by side, r_t = [h_{t-1} | z_{t-1} h_{t-1}^{l+1} | z_t^{l-1} h_t^{l-1}], by
    the stacked weights V = [U ; U_td ; W];
  - f, i, o and g come from one np.tanh per step (sigm(a) = (1 + tanh(a / 2)) / 2, with the f, i,
    o columns halved once), and every array is allocated once per sequence and written in place;
  - backward's factors that do not depend on the upstream gradient are computed for blocks of
    steps at once.
A rollout steps the same forward through FastM3LSTM.recorder, so the agent's update is one
backward over the episode on this path.

Why it stays equal to the reference. Every line is one of rnn/m3lstm_step.py's equations with
its terms regrouped: the stacked product is the sum of Eq. (10)'s three products, the selectors
are the same polynomials in z, the cell update m = (zU f + zC) m_prev + (zF + zU) i g is Eq. (7)'s
product form with its terms collected, halving is exact (a power of two), and the backward
factors are the step backward's products, computed earlier. What differs is rounding only: sums
run in another order, and sigm comes from tanh. tests/test_fast.py holds the outputs, the final
state and every gradient to the reference within 1e-12 at odd shapes (batch, length and width 1
included; peepholes, no top indicator, z given, discrete gating), and tests/
test_agent_fast_path.py does the same on real agent rollouts.
"""

from hrl_from_scratch.fast.m3lstm_backward import sequence_backward
from hrl_from_scratch.fast.m3lstm_forward import SequenceRecorder, sequence_forward
from hrl_from_scratch.rnn.m3lstm import M3LSTM, M3Output, M3State


class FastM3LSTM(M3LSTM):
    """M3LSTM's forward, backward and recorder on the sequence path; parameters, arguments and
    results as M3LSTM's. cache["steps"][t][k] (after forward) holds layer k+1's selectors zF,
    zU, zC, s_z and the slope at step t, as the reference's StepCaches do."""

    def forward(self, x, state0=None, slope=None, z_given=None):
        """Eqs. (6)-(10) over x (T, B, D); arguments and result as M3LSTM.forward."""
        # x uncopied: sequence_forward copies it into the recorder's own array, state0 and
        # z_given likewise
        x, state, slope, z_given = self._check_forward(x, state0, slope, z_given, copy=False)
        h_seq, z_seq, final, cache = sequence_forward(self, x, state, slope, z_given)
        return M3Output(h_seq, z_seq, M3State(*final)), cache

    def recorder(self, batch, T_max, state0=None, slope=None):
        """As M3LSTM.recorder, on the sequence path (fast/m3lstm_forward.SequenceRecorder)."""
        batch, T_max, state, slope = self._check_recorder(batch, T_max, state0, slope)
        return SequenceRecorder(self, T_max, batch, state, slope, self._dtype())

    def backward(self, dout, cache):
        """BPTT over the cache of forward or of a recorder; arguments and result as
        M3LSTM.backward."""
        dh_out, dz_out, dfinal = self._check_dout(dout, cache["T"], cache["B"])
        dx, dstate0, dz_given, grads = sequence_backward(self, dh_out, dz_out, dfinal, cache)
        dstate0 = M3State(*(tuple(a) for a in dstate0))
        dinputs = (dx, dstate0) if dz_given is None else (dx, dstate0, tuple(dz_given))
        return dinputs, grads
