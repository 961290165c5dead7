"""The measurements of Sec. 3.2.1 on a trained CRBMStack (the one rbm file that uses envs/).

    closed_loop          pin the top label, act greedily in the environment, count deliveries
    infer_labels         pin observed trajectories, read the level-2 and level-3 labels per step
    predict              next-observation bits from the history, reward from state + action
All three run a batch of episodes of one track length in lockstep. obs_scores puts the
next-observation bits beside the references of envs/cart_bayes.py (baselines and Bayes ceilings).
"""

from typing import NamedTuple

import numpy as np

from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.envs import cart_bayes
from hrl_from_scratch.envs.cart_delivery import CartDelivery, start_cell
from hrl_from_scratch.rbm.stack import LABEL_SIZES, N_ACTIONS, decide, one_hot


class ClosedLoop(NamedTuple):
    success: np.ndarray    # (B,) bool: 4 alternating deliveries within the step budget
    steps: np.ndarray      # (B,) steps used (the budget if not completed)
    actions: np.ndarray    # (T, B, 4) action probabilities (the brightness of Sec. 3.2.1)
    label2: np.ndarray     # (T, B, 2) level-2 policy activations
    label1: np.ndarray     # (T, B, 4) level-1 policy activations
    positions: np.ndarray  # (T, B) cart positions


def closed_loop(stack, length, label3, n_episodes, rng, n_deliveries=4, top_down=1.0):
    """Pin the level-3 label, observe, infer and take the most probable action, repeat."""
    budget = n_deliveries * (length + 4)
    envs = [CartDelivery(length) for _ in range(n_episodes)]
    obs = np.stack([e.reset(start_cell(length, label3), rng) for e in envs])
    hist = stack.empty_histories(n_episodes)
    top = one_hot(np.full(n_episodes, label3), LABEL_SIZES[2])
    done = np.zeros(n_episodes, dtype=bool)
    steps = np.full(n_episodes, budget)
    record = {"actions": [], "label2": [], "label1": [], "positions": []}
    for t in range(budget):
        out = stack.infer(hist, {"obs": obs, "label3": top}, top_down=top_down)
        action = np.argmax(out["action"], axis=1)
        record["actions"].append(out["action"])
        record["label2"].append(out["label2"])
        record["label1"].append(out["label1"])
        record["positions"].append([e.pos for e in envs])
        reward = np.zeros((n_episodes, 1))
        next_obs = obs.copy()
        for i, env in enumerate(envs):
            if not done[i]:
                next_obs[i], reward[i, 0] = env.step(action[i])
                if len(env.deliveries) >= n_deliveries:
                    done[i], steps[i] = True, t + 1
        decided = {"obs": obs, "action": one_hot(action, N_ACTIONS),
                   "label1": decide(out["label1"]), "reward": reward,
                   "label2": decide(out["label2"]), "label3": top}
        hist = stack.push(hist, decided)
        obs = next_obs
        if done.all():
            break
    first = "right" if label3 == 0 else "left"
    want = [first if k % 2 == 0 else ("left" if first == "right" else "right")
            for k in range(n_deliveries)]
    success = np.array([e.deliveries[:n_deliveries] == want for e in envs]) & done
    return ClosedLoop(success, steps, np.array(record["actions"]), np.array(record["label2"]),
                      np.array(record["label1"]), np.array(record["positions"]))


def _stack_traces(traces):
    T = len(traces[0].action)
    if any(len(t.action) != T for t in traces):
        raise ValueError("traces: expected traces of one length (group them by track length)")
    return T


class Replay(NamedTuple):
    label2: np.ndarray      # (T, B, 2) inferred level-2 label probabilities
    label3: np.ndarray      # (T, B, 2)
    obs_pred: np.ndarray    # (T, B, 3) predicted p(obs_t bit = 1) before seeing obs_t
    reward_pred: np.ndarray  # (T, B) predicted p(reward_t) given obs_t and action_t


@limit_threads
def replay(stack, traces, top_down=1.0):
    """Walk held-out traces of one length: before each step predict obs_t; given obs_t and
    action_t predict reward_t; given the whole step (obs, action, reward) infer the labels."""
    T = _stack_traces(traces)
    B = len(traces)
    hist = stack.empty_histories(B)
    rec = {"label2": [], "label3": [], "obs_pred": [], "reward_pred": []}
    for t in range(T):
        obs = np.stack([tr.obs[t] for tr in traces])
        action = one_hot([tr.action[t] for tr in traces], N_ACTIONS)
        reward = np.array([[tr.reward[t]] for tr in traces])
        rec["obs_pred"].append(stack.infer(hist, {}, top_down=top_down)["obs"])
        rec["reward_pred"].append(stack.infer(hist, {"obs": obs, "action": action},
                                              top_down=top_down)["reward"][:, 0])
        out = stack.infer(hist, {"obs": obs, "action": action, "reward": reward},
                          top_down=top_down)
        rec["label2"].append(out["label2"])
        rec["label3"].append(out["label3"])
        hist = stack.push(hist, {"obs": obs, "action": action, "label1": decide(out["label1"]),
                                 "reward": reward, "label2": decide(out["label2"]),
                                 "label3": decide(out["label3"])})
    return Replay(*(np.array(rec[k]) for k in Replay._fields))


def label_accuracy(rep, traces, burn_in=3):
    """Per-step accuracy of the argmax level-2 and level-3 labels after `burn_in` steps."""
    true2 = np.stack([tr.label2 for tr in traces], axis=1)[burn_in:]
    true3 = np.stack([tr.label3 for tr in traces], axis=1)[burn_in:]
    return (float(np.mean(rep.label2[burn_in:].argmax(-1) == true2)),
            float(np.mean(rep.label3[burn_in:].argmax(-1) == true3)))


def prediction_scores(rep, traces):
    """(fraction of next-observation bits correct, ROC AUC of the reward prediction)."""
    obs = np.stack([tr.obs for tr in traces], axis=1)
    reward = np.stack([tr.reward for tr in traces], axis=1)
    bits = float(np.mean((rep.obs_pred > 0.5) == (obs > 0.5)))
    return bits, roc_auc(rep.reward_pred.ravel(), reward.ravel() > 0)


class ObsScores(NamedTuple):
    """Fractions of next-observation bits correct on the same traces (ties score 1/2)."""

    crbm: float                     # the stack's p(obs_t | history) of `replay`
    copy_previous: float            # baseline: obs_t = obs_{t-1}
    majority: float                 # baseline: every bit at its most frequent value
    window: float                   # Bayes ceiling given the last n frames (n = level 1's order)
    full_past: float                # Bayes ceiling given the whole past (exact filter)
    crbm_window_predictable: float  # the stack on the bits the window determines for certain
    window_predictable: float       # the fraction of bits the window determines for certain
    crbm_past_predictable: float    # the stack on the bits the whole past determines
    past_predictable: float         # the fraction of bits the whole past determines


def obs_scores(rep, traces, sample, lengths, n):
    """The stack's next-observation bits against the references of envs/cart_bayes.py.

    sample: expert traces (disjoint from `traces`, the track lengths mixed as in the test) that
    the window tables are counted on; the majority is the table with n = 0 frames. lengths: the
    track lengths the exact filter's prior is uniform over; n: the window's frames."""
    _stack_traces(traces)
    obs = np.stack([tr.obs for tr in traces], axis=1)
    tables = {"majority": cart_bayes.WindowTable(sample, 0),
              "window": cart_bayes.WindowTable(sample, n)}
    refs = {"copy_previous": [cart_bayes.copy_previous(tr) for tr in traces],
            "majority": [tables["majority"].predict(tr) for tr in traces],
            "window": [tables["window"].predict(tr) for tr in traces],
            "full_past": [cart_bayes.belief_filter(tr, lengths) for tr in traces]}
    refs = {k: np.stack(v, axis=1) for k, v in refs.items()}
    score = {k: cart_bayes.bits_correct(p, obs) for k, p in refs.items()}
    crbm = cart_bayes.bits_correct(rep.obs_pred, obs)
    sure_w = cart_bayes.predictable(refs["window"])
    sure_p = cart_bayes.predictable(refs["full_past"])
    return ObsScores(float(crbm.mean()), *(float(score[k].mean()) for k in refs),
                     float(crbm[sure_w].mean()), float(sure_w.mean()),
                     float(crbm[sure_p].mean()), float(sure_p.mean()))


def roc_auc(score, positive):
    """Probability that a random positive outranks a random negative (ties count one half)."""
    pos, neg = score[positive], score[~positive]
    if len(pos) == 0 or len(neg) == 0:
        raise ValueError("positive: expected both positive and negative examples")
    greater = (pos[:, None] > neg[None, :]).mean()
    ties = (pos[:, None] == neg[None, :]).mean()
    return float(greater + 0.5 * ties)
