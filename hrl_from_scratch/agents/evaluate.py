"""Greedy evaluation of a trained taxi agent on fresh episodes and the
Traces behind Tables 3 and 5 and Figs. 26-29.

    traces, feats = greedy_traces(agent, predictor, config, layouts)
    report = evaluate_agent(agent, predictor, config, length=10, episodes=1000, seed=1)

The layouts of `evaluate_agent` come from the generator seeded with [seed, 2]; training draws
from [seed, 0] (episodes) and [seed, 1] (initial weights), so for any seeds the evaluation
episodes come from a stream training never used.
"""

import numpy as np

from hrl_from_scratch.agents.actor_critic import predictor_inputs
from hrl_from_scratch.agents.baselines import oracle_steps, scripted_steps
from hrl_from_scratch.agents.metrics import best_unit_alignment, summarize_evaluation
from hrl_from_scratch.agents.rollout import collect
from hrl_from_scratch.agents.trace import Trace
from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.core.validate import check_int
from hrl_from_scratch.envs.taxi_rules import MIN_LENGTH, sample_layout

EVAL_STREAM = 2
MAX_EPISODES = 100_000   # evaluation episodes per call (each holds its trace in memory)


def greedy_traces(agent, predictor, config, layouts, batch=250):
    """One greedy episode per layout (argmax of the actor). Returns (traces, feats) where
    feats[i] is the (T_i, F) base features of episode i (for the flat baseline's units)."""
    traces, feats = [], []
    rng = np.random.default_rng(0)  # greedy actions draw nothing that matters
    for start in range(0, len(layouts), batch):
        chunk = layouts[start:start + batch]
        ro, Q, pi = collect(agent, config, chunk, rng, greedy=True, record_q=True)
        p_obs, r_hat, _ = predictor.forward(predictor_inputs(ro))
        V = np.sum(pi * Q, axis=-1)
        for b, lay in enumerate(chunk):
            T = int(ro.steps[b])
            traces.append(Trace(
                layout=lay, positions=ro.oracle["pos"][:T, b].astype(int),
                observations=ro.x[:T, b, :4].astype(int), actions=ro.actions[:T, b].astype(int),
                has_packet=ro.oracle["carrying"][:T, b],
                z=None if ro.z is None else ro.z[:T, b, :], Q=Q[:T, b], V=V[:T, b],
                p_next_obs=p_obs[:T, b], p_reward=r_hat[:T, b], rewards=ro.rewards[:T, b],
                terminated=bool(ro.delivered[b]), truncated=not bool(ro.delivered[b])))
            feats.append(ro.feats[:T, b])
    return traces, feats


def evaluation_layouts(length, episodes, seed, no_packet=False):
    """Held-out layouts: the cart starts on the base (start "on_base"), whatever start the agent
    trained with, so every agent is scored on the same episodes as the scripted policy."""
    rng = np.random.default_rng([check_int("seed", seed, low=0), EVAL_STREAM])
    length = check_int("length", length, low=MIN_LENGTH)
    return [sample_layout(rng, length, p_no_packet=1.0 if no_packet else 0.0)
            for _ in range(check_int("episodes", episodes, low=1, high=MAX_EPISODES))]


@limit_threads
def evaluate_agent(agent, predictor, config, length, episodes=1000, seed=1, no_packet=False):
    """Greedy success, steps against the oracle and the scripted policy on the same episodes,
    boundary alignment per layer (metrics.summarize_evaluation) and, for every architecture, the
    best single hidden unit on the same alignment measure (the flat baseline's number)."""
    layouts = evaluation_layouts(length, episodes, seed, no_packet=no_packet)
    traces, feats = greedy_traces(agent, predictor, config, layouts)
    if no_packet:
        out = summarize_evaluation(traces)
    else:
        oracle = np.array([oracle_steps(lay) for lay in layouts])
        scripted = scripted_steps(layouts, config.max_steps_factor * length)
        out = summarize_evaluation(traces, oracle, scripted)
    won = [i for i, tr in enumerate(traces) if tr.success]
    if won:
        unit, score = best_unit_alignment([feats[i] for i in won],
                                          [traces[i].pickup_step for i in won])
        out["best_unit_alignment"] = {"unit": unit, "alignment": score}
    else:
        out["best_unit_alignment"] = None
    out.update(length=length, seed=seed, no_packet=no_packet, arch=config.arch)
    return out
