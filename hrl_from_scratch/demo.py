"""The main job (`hrl-from-scratch demo`): train the default M3LSTM agent with the curriculum of
Sec. 3.4.5, print the Table 3 trace (Table 2's layout) and the Table 5 trace (Table 4's layout),
and write every figure (Figs. 26-29, 32-35), both tables and the checkpoint into one folder.

This module sits on top of agents/ and viz/ (like the CLI); nothing imports it but the CLI and
the notebooks.
"""

import json
import os
import time

import numpy as np

from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.evaluate import evaluate_agent, greedy_traces
from hrl_from_scratch.agents.patrol import (
    packet_free_layouts,
    patrol_rows,
    patrol_summary,
    patrol_table,
)
from hrl_from_scratch.agents.trainer import Trainer, checkpoint_path
from hrl_from_scratch.core.threads import limit_threads
from hrl_from_scratch.envs.taxi_rules import TABLE2_LAYOUT, TABLE4_LAYOUT
from hrl_from_scratch.viz.agent_figures import (
    plot_discrete_indicators,
    plot_indicators,
    plot_predictor,
    plot_q_values,
)
from hrl_from_scratch.viz.tables import trace_table, trace_table_figure
from hrl_from_scratch.viz.training_figures import plot_critic_error, plot_length_ratio

# 16,000 episodes on length 6, then lengths 6-15 to 72,000 in all: the default preset's lr anneal
# (episodes 30k-72k) is fitted to this budget, which trains in under 5 minutes on one core.
FULL = dict(first=16_000, total=72_000)
FAST = dict(first=64, total=128)


def table_traces(trainer):
    """Greedy traces on Table 2's layout (Table 3) and Table 4's layout (Table 5)."""
    traces, _ = greedy_traces(trainer.agent, trainer.predictor, trainer.config,
                              [TABLE2_LAYOUT, TABLE4_LAYOUT])
    return traces


def phase_history(history, lo, hi):
    """The per-episode part of the history with lo < episode <= hi (for Figs. 34, 35)."""
    ep = np.array(history["episodes"])
    keep = (ep > lo) & (ep <= hi)
    return {k: np.array(history[k])[keep] for k in ("episodes", "steps", "oracle_steps")}


def write_figures(trainer, out, first_episodes, traces=None):
    """Every figure of the experiment into `out`; returns {name: path}."""
    t3, t5 = table_traces(trainer) if traces is None else traces
    h = trainer.history
    figs = {
        "table3": trace_table_figure(t3, "Table 3: greedy trace on Table 2's layout"),
        "table5": trace_table_figure(t5, "Table 5: greedy trace on Table 4's layout (no packet)"),
        "fig26_q_values": plot_q_values(t3),
        "fig28_predictor": plot_predictor(t3),
        "fig32_33_critic_error": plot_critic_error({
            "episodes": h["update_episodes"], "q_error_targets": h["q_error_targets"],
            "q_error_qstar": h["q_error_qstar"]}),
    }
    if t3.z is not None:
        figs["fig27_indicators"] = plot_indicators(t3)
        figs["fig29_discrete_indicators"] = plot_discrete_indicators(t3)
        figs["fig31_indicators_no_packet"] = plot_indicators(
            t5, "Fig. 31: the indicators on Table 4's layout (no packet)")
    first = phase_history(h, 0, first_episodes)
    if len(first["episodes"]):
        figs["fig34_length_ratio"] = plot_length_ratio(
            first, "Length over oracle length on length 6 (Fig. 34)", labels=("length 6", ""))
    second = phase_history(h, first_episodes, np.inf)
    if len(second["episodes"]):
        figs["fig35_length_ratio_transfer"] = plot_length_ratio(
            second, "Length over oracle length, transferred to lengths 6-15 (Fig. 35)",
            labels=("transferred", ""))
    paths = {}
    for name, fig in figs.items():
        paths[name] = os.path.join(out, f"{name}.png")
        fig.savefig(paths[name], dpi=90)
    return paths


@limit_threads
def run_demo(out, fast=False, seed=0, progress=True, eval_episodes=None):
    """Train, print Tables 3 and 5, write figures + checkpoint + summary.json into `out`."""
    t0 = time.time()
    budget = FAST if fast else FULL
    os.makedirs(out, exist_ok=True)
    config = Config.preset("default")
    schedule = Schedule.curriculum(budget["first"], 6, 15)
    trainer = Trainer(config, schedule, seed=seed)
    trainer.train(budget["total"], out=out, progress=progress)
    t3, t5 = table_traces(trainer)
    print("Table 3 (Table 2's layout: base 1, cart 1, packet 7, length 10); "
          "actions 0 left, 1 right, 2 pick, 3 drop")
    print(trace_table(t3))
    print(f"success: {t3.success}, steps: {t3.T} (optimal 14)\n")
    print("Table 5 (Table 4's layout: base 7, cart 1, no packet, length 10)")
    print(trace_table(t5))
    drops = int(np.sum(t5.actions == 3))
    print(f"edge turns at steps {t5.edge_turn_steps.tolist()}, drops: {drops}\n")
    rows = patrol_rows(trainer.agent, trainer.predictor, config,
                       packet_free_layouts(range(6, 16), "start"))
    print("Table 5 on every packet-free layout of lengths 6-15 (base and cart on the start "
          "cells): the layouts where the greedy agent patrols (turns at both edges, presses "
          "neither pick nor drop)")
    print(patrol_table(rows) + "\n")
    paths = write_figures(trainer, out, budget["first"], (t3, t5))
    n_eval = (50 if fast else 1000) if eval_episodes is None else eval_episodes
    report = evaluate_agent(trainer.agent, trainer.predictor, config, 10, n_eval, seed + 1)
    keys = ("success_rate", "mean_steps", "mean_scripted_steps", "mean_ratio_to_oracle",
            "mean_ratio_to_scripted", "boundary_alignment", "best_alignment_layer",
            "best_unit_alignment")
    summary = {k: report[k] for k in keys}
    summary.update(episodes=trainer.episodes, seconds=round(time.time() - t0, 1),
                   eval_episodes=n_eval, eval_length=10, eval_seed=seed + 1,
                   patrol={k: v for k, v in patrol_summary(rows).items()
                           if k in ("layouts", "patrol", "with_drop", "with_pick")})
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    print("greedy evaluation on length 10 (" + str(n_eval) + " fresh episodes): "
          + json.dumps({k: summary[k] for k in keys[:5]}))
    print(f"\nwrote {len(paths)} figures, summary.json and {checkpoint_path(out)} to "
          f"{os.path.abspath(out)} in {summary['seconds']} s")
    return trainer, summary, paths
