"""Print the floors the taxi agents are held against: the scripted and the random policy.

    python tools/taxi_floors.py [--episodes 1000] [--seed 0] [--lengths 6 10 15] [--start random]

For each length, under the chosen start (default: "default"): the scripted policy's mean steps
and mean ratio to the oracle, exactly (every layout once; they are equally likely) and by
`evaluate` on fresh episodes; the random policy's success rate and ratios on the same number of
episodes; and the optimal start value V* averaged over layouts (gamma 0.95, +1, -0.05).
"""

import argparse

import numpy as np

from hrl_from_scratch.agents.baselines import (
    RandomPolicy,
    ScriptedPolicy,
    evaluate,
    oracle_steps,
    scripted_steps,
)
from hrl_from_scratch.agents.tabular import OracleMDP, value_iteration
from hrl_from_scratch.envs import VectorTaxi, all_layouts


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lengths", type=int, nargs="+", default=[6, 10, 15])
    parser.add_argument("--start", choices=["default", "random"], default="default")
    args = parser.parse_args()
    print(f"{'L':>3} {'scripted exact: steps':>22} {'ratio':>7} | {'evaluate: steps':>15} "
          f"{'ratio':>7} | {'random: success':>15} {'ratio':>6} | {'mean V*(s0)':>11}")
    for L in args.lengths:
        layouts = all_layouts(L, args.start)
        steps = scripted_steps(layouts)
        exact_ratio = np.mean(steps / [oracle_steps(lay) for lay in layouts])
        env = VectorTaxi(L, 100, start=args.start)
        scripted = evaluate(ScriptedPolicy(), env, args.episodes, args.seed)
        rand = evaluate(RandomPolicy(args.seed), env, args.episodes, args.seed)
        mdp = OracleMDP(L)
        _, V = value_iteration(mdp)
        v0 = np.mean([V[mdp.initial_state(lay)] for lay in layouts])
        print(f"{L:>3} {steps.mean():>22.4f} {exact_ratio:>7.4f} | {scripted['mean_steps']:>15.3f} "
              f"{scripted['mean_ratio_to_oracle']:>7.4f} | {rand['success_rate']:>15.3f} "
              f"{rand['mean_ratio_to_oracle']:>6.2f} | {v0:>11.4f}")


if __name__ == "__main__":
    main()
