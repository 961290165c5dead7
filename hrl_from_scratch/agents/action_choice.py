"""Algorithm 1 lines 7-8 read literally: the action is the argmax of the critic's values with
noise added to them,

    q = max_a (Q(s, a) + n_a) = max_a (V + A(s, a) + n_a)       line 7, n_a the noise
    a = argmax_a (A(s, a) + n_a)                                 line 8 (V is shared by every a)

Departure: the text says only "with some noise added" and that "the temperature of the noise
for exploration is decreased over outer iterations" (line 19). The noise here is Gumbel with
temperature tau (n_a = tau * Gumbel(0, 1)), so the noisy argmax draws a from softmax(Q / tau)
(Boltzmann exploration); tau is the trainer's exploration schedule (config eps_start ->
eps_end). With tau = 0 (and in greedy evaluation) it is argmax_a Q = argmax_a A.

The other choice, config.action_choice "actor" (rollout.choose), samples the actor's softmax
mixed with eps of uniform actions; see the Departure lines in agents/config.py.
"""

import numpy as np

from hrl_from_scratch.core.validate import check_array, check_float


def noisy_argmax_q(Q, tau, rng, greedy=False):
    """Lines 7-8: a = argmax_a (Q(s, a) + tau * g_a), g_a ~ Gumbel(0, 1), for Q of shape (B, 4).
    Draws the same random numbers whatever the values (greedy included), so streams stay
    aligned. Returns (B,) int actions."""
    Q = check_array("Q", Q, ndim=2)
    tau = check_float("tau", tau, low=0.0)
    g = rng.gumbel(size=Q.shape)
    if greedy:
        return np.argmax(Q, axis=1)
    return np.argmax(Q + tau * g, axis=1)
