"""Three CRBMs stacked with policy labels (Fig. 2), for the cart-delivery domain of Sec. 3.2.1.

    level 1 visible: [obs (3 Bernoulli), action (4 softmax), level-1 label (4 softmax), reward]
    level 2 visible: [p(h1 | v1, u1) (H1 Bernoulli), level-2 label (2 softmax)]
    level 3 visible: [p(h2 | v2, u2) (H2 Bernoulli), level-3 label (2 softmax)]
`StackConfig(level1_labels="hidden")` puts level 1's label and reward beside its hidden layer
instead, as Sec. 3.2 does ("the hidden layer is presented with the policy ID, and reward
signals R"): they then couple to the observation and action units (crbm.py's hidden_side), not
to h1.
Departure: the default keeps them in level 1's visible layer, connected to h1. Beside the hidden
layer, h1 no longer carries the level-1 policy and the reward up to levels 2 and 3, which need
them to tell the deliveries apart: measured with tools/rbm_targets.py --level1-labels hidden,
the pinned top label still completes every episode (training lengths and length 20), the
reward AUC stays 1.000, but held-out label inference falls from 1.000 / 1.000 to 0.930 / 0.500
(levels 2 / 3; 0.5 is chance) and the next-observation bits from 0.918 to 0.696.
Departure: the observation units are Bernoulli, where the text says visible nodes are "usually
Gaussian". The cart's observations are three bits, and Bernoulli units keep level 1 enumerable
(exact training and inference), which a Gaussian unit does not. Measured
(tools/crbm_gaussian_study.py, level 1 alone, CD-1, mean-field reading, seeds 0-2), Gaussian
observation units gain nothing over the stack's exact Bernoulli level 1: next-observation bits
0.918 (the 3-frame Bayes ceiling, which the stack's exact Bernoulli level 1 also reaches) and
the level-1 action right on every held-out step, as with Bernoulli units (read by mean-field,
Bernoulli units got only 0.748 of the bits: the exact reading is what they need).
Each level has its own history (newest first, zero frames before the episode) and is trained
greedily on the level below's hidden probabilities, as in Taylor's stacking: levels 2 and 3
with CD-k, level 1 by default with the exact gradient of log p(v | u) (crbm_exact.py).
Departure: the text trains every level by CD; level 1 is small enough to enumerate, and CD-1
left its p(obs_t | history) below the Bayes ceiling of a 3-frame history where the exact gradient
reaches it (tools/rbm_targets.py, with and without --level1-cd, measures both).
Level 1's history length is `StackConfig.order[0]`, 3 frames by default (Sec. 3.2.1's "small
number of past timestamps"). A longer one (19 frames reaches the whole-past Bayes ceiling of the
next-observation bits, tools/cart_ceilings.py) raises those bits on the training-range lengths
but meets, on a longer track, edge-free windows it never saw and then fails there (measured with
tools/rbm_targets.py --level1-order 19), so it stays an option.

Inference at one time step pins what is known (the observation, a label, a past trajectory, the
histories) and runs up-down passes over the three levels: level 1's free units are summed out
exactly (enumeration), levels 2 and 3 are mean-field; the hidden units of level l
receive input from their own visible layer and, as visible units of level l + 1, from above.
Each softmax group's values are read out and, once decided (argmax), written into the histories.
Departure: the greedily trained stack is read at inference as one undirected model whose energy
is the sum of the three CRBM energies (a conditional deep Boltzmann machine), so bottom-up and
top-down messages are symmetric; `top_down` scales the downward messages (1 = that model).
"""

from dataclasses import dataclass, field

import numpy as np

from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_choice, check_float, check_int, check_rng
from hrl_from_scratch.rbm.cd import CDConfig
from hrl_from_scratch.rbm.clamped import ClampedEnumeration
from hrl_from_scratch.rbm.crbm import CRBM, history_windows
from hrl_from_scratch.rbm.crbm_cd import train_crbm
from hrl_from_scratch.rbm.crbm_exact import exact_conditional_gradient
from hrl_from_scratch.rbm.units import Group, Layout

N_OBS, N_ACTIONS = 3, 4          # the cart's observation bits and actions
LABEL_SIZES = (4, 2, 2)          # policies at levels 1, 2, 3


def one_hot(k, n):
    """Rows e_k of length n; ValueError for a label outside its group."""
    k = np.asarray(k)
    if k.size and (k.min() < 0 or k.max() >= n):
        raise ValueError(f"label: expected values in [0, {n - 1}], got {k.min()}..{k.max()}")
    out = np.zeros((len(k), n))
    out[np.arange(len(k)), np.asarray(k, dtype=int)] = 1.0
    return out


def level1_frames(trace):
    """[obs, one-hot action, one-hot level-1 label, reward] of every step, (T, 12)."""
    return np.concatenate([trace.obs, one_hot(trace.action, N_ACTIONS),
                           one_hot(trace.label1, LABEL_SIZES[0]), trace.reward[:, None]], axis=1)


@dataclass
class StackConfig:
    hidden: tuple = (32, 16, 8)
    order: tuple = (3, 3, 3)         # frames of history per level (level 1's: see above)
    cd: CDConfig = field(default_factory=lambda: CDConfig(k=1, lr=0.05, epochs=100,
                                                          batch_size=100))
    # level 1's 256 visible configurations can be enumerated: None trains it with `cd` like the
    # others; a CDConfig trains it with the exact gradient of log p(v | u) (crbm_exact.py) and
    # that config's rate, momentum, decay and epochs (its `k` is unused)
    level1_exact: CDConfig | None = field(default_factory=lambda: CDConfig(
        k=1, lr=0.05, epochs=60, batch_size=100))
    # where level 1's policy label and reward sit: "visible" (in the visible layer, connected to
    # h1) or "hidden" (beside the hidden layer, as Sec. 3.2 places them: coupled to the
    # observation and action units, not to h1; crbm.py's hidden_side; needs level1_exact)
    level1_labels: str = "visible"


class CRBMStack:
    """The three-level hierarchy; `levels[l]` is the CRBM of level l + 1."""

    def __init__(self, rng, config=None):
        self.config = StackConfig() if config is None else config
        check_rng("rng", rng)
        H1, H2, H3 = (check_int("hidden", h, low=1) for h in self.config.hidden)
        check_choice("level1_labels", self.config.level1_labels, ("visible", "hidden"))
        beside_h1 = self.config.level1_labels == "hidden"
        if beside_h1 and self.config.level1_exact is None:
            raise ValueError("level1_labels: 'hidden' couples the label to the visible units, "
                             "which CD's Gibbs chain cannot sample; expected level1_exact set, "
                             "got None")
        layouts = [
            Layout([Group("obs", "bernoulli", N_OBS), Group("action", "softmax", N_ACTIONS),
                    Group("label", "softmax", LABEL_SIZES[0]), Group("reward", "bernoulli", 1)]),
            Layout([Group("h", "bernoulli", H1), Group("label", "softmax", LABEL_SIZES[1])]),
            Layout([Group("h", "bernoulli", H2), Group("label", "softmax", LABEL_SIZES[2])]),
        ]
        sides = [("label", "reward") if beside_h1 else (), (), ()]
        self.levels = [CRBM(lay, H, n, rng, hidden_bias=-1.0, hidden_side=side)
                       for lay, H, n, side in zip(layouts, self.config.hidden, self.config.order,
                                                  sides)]

    # ---------------------------------------------------------------- training
    @limit_threads
    def fit(self, traces, rng, progress=True):
        """Train level 1 on the traces, then each level on the hidden probabilities below."""
        frames = [level1_frames(t) for t in traces]
        labels = [None, [t.label2 for t in traces], [t.label3 for t in traces]]
        records, hidden = [], None
        for lvl, crbm in enumerate(self.levels):
            if lvl > 0:
                frames = [np.concatenate([mu, one_hot(lab, LABEL_SIZES[lvl])], axis=1)
                          for mu, lab in zip(hidden, labels[lvl])]
            windows = [history_windows(f[:, None, :], crbm.order) for f in frames]
            v = np.concatenate([w[0][:, 0] for w in windows])
            u = np.concatenate([w[1][:, 0] for w in windows])
            exact = lvl == 0 and self.config.level1_exact is not None
            records.append(train_crbm(crbm, v, u, rng,
                                      self.config.level1_exact if exact else self.config.cd,
                                      progress, exact_conditional_gradient if exact else None))
            hidden = [crbm.p_h(w[0][:, 0], w[1][:, 0]) for w in windows]
        return records

    # ---------------------------------------------------------------- inference
    def empty_histories(self, batch):
        """Zero histories (nothing before the episode), one (B, n D) array per level."""
        return [np.zeros((batch, c.order * c.n_visible)) for c in self.levels]

    def _slice(self, lvl, name):
        return self.levels[lvl].layout.slices[name]

    def infer(self, hist, known, n_iter=10, top_down=1.0):
        """Mean-field up-down inference at one step.

        known: dict with any of "obs" (B, 3), "action" (B, 4), "label1" (B, 4), "reward" (B, 1),
        "label2" (B, 2), "label3" (B, 2) (one-hot or probabilities). Unknown units start at the
        uniform distribution. Returns dict of the same names with every value inferred, plus
        the hidden probabilities "h1", "h2", "h3".
        """
        n_iter = check_int("n_iter", n_iter, low=1)
        top_down = check_float("top_down", top_down, low=0.0)
        c1, c2, c3 = self.levels
        B = hist[0].shape[0]
        x1 = np.zeros((B, c1.n_visible))
        clamp1 = np.zeros(c1.n_visible, dtype=bool)
        for name, key in (("obs", "obs"), ("action", "action"), ("label", "label1"),
                          ("reward", "reward")):
            s, size = self._slice(0, name), c1.layout.group(name).size
            if known.get(key) is not None:
                x1[:, s], clamp1[s] = known[key], True
            else:
                x1[:, s] = 0.5 if name in ("obs", "reward") else 1.0 / size
        lab = [None, known.get("label2"), known.get("label3")]
        for lvl in (1, 2):
            if lab[lvl] is None:
                lab[lvl] = np.full((B, LABEL_SIZES[lvl]), 1.0 / LABEL_SIZES[lvl])
        a2, _ = c2.dynamic_biases(hist[1])
        a3, _ = c3.dynamic_biases(hist[2])
        mu2 = mu3 = None
        level1 = ClampedEnumeration(c1, x1, hist[0], clamp1)    # its clamped part is fixed
        for _ in range(n_iter):
            td1 = None if mu2 is None else top_down * self._down(c2, a2, mu2, 1)
            # level 1's free units are few (at most 256 joint values): solved exactly
            x1, mu1, _ = level1(td1)
            x2 = np.concatenate([mu1, lab[1]], axis=1)
            td2 = None if mu3 is None else top_down * self._down(c3, a3, mu3, 2)
            mu2 = c2.p_h(x2, hist[1], td2)
            if known.get("label2") is None:
                lab[1] = c2.softmax_group("label", c2.visible_input(mu2, hist[1]))
            x3 = np.concatenate([mu2, lab[2]], axis=1)
            mu3 = c3.p_h(x3, hist[2])
            if known.get("label3") is None:
                lab[2] = c3.softmax_group("label", c3.visible_input(mu3, hist[2]))
        out = {key: x1[:, self._slice(0, name)] for name, key in
               (("obs", "obs"), ("action", "action"), ("label", "label1"), ("reward", "reward"))}
        out.update(label2=lab[1], label3=lab[2], h1=mu1, h2=mu2, h3=mu3)
        return out

    def _down(self, upper, a_hat, mu_upper, lvl):
        """The input that level lvl's hidden units receive as visible units of the level above:
        a_hat (their part) + W mu_upper."""
        s = upper.layout.slices["h"]
        return a_hat[:, s] + mu_upper @ upper.params["W"][s].T

    def push(self, hist, decided):
        """Append one decided step (one-hot action and labels, observed obs and reward) to the
        histories, newest first; the hidden probabilities are recomputed bottom-up, as in
        training."""
        c1, c2, c3 = self.levels
        x1 = np.concatenate([decided["obs"], decided["action"], decided["label1"],
                             decided["reward"]], axis=1)
        x2 = np.concatenate([c1.p_h(x1, hist[0]), decided["label2"]], axis=1)
        x3 = np.concatenate([c2.p_h(x2, hist[1]), decided["label3"]], axis=1)
        return [np.concatenate([x, h[:, : h.shape[1] - x.shape[1]]], axis=1)
                for x, h in zip((x1, x2, x3), hist)]


def decide(probs):
    """One-hot of the most probable unit of every row."""
    return one_hot(np.argmax(probs, axis=1), probs.shape[1])
