"""Episodes per CPU second of the taxi trainer: the training loop alone (no imports, no files).

    OMP_NUM_THREADS=1 python tools/time_train.py [--schedule 6:3000] [--episodes 3000]
        [--preset default] [--seed 0]

Prints the episodes run, the process CPU time and wall time of Trainer.train, episodes per CPU
second, and the recent success and length/oracle ratio (the same for the same code and seed).
Process CPU time is the fairer clock on a shared machine; run two versions in turns to compare.
"""

import argparse
import time

from hrl_from_scratch.agents.config import PRESETS, Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.trainer import Trainer


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--schedule", default="6:3000")
    p.add_argument("--episodes", type=int, default=3000)
    p.add_argument("--preset", default="default", choices=tuple(PRESETS))
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    trainer = Trainer(Config.preset(args.preset), Schedule.parse(args.schedule), args.seed)
    cpu, wall = time.process_time(), time.perf_counter()
    trainer.train(args.episodes, progress=False)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    success, ratio = trainer.recent()
    print(f"{trainer.episodes} episodes: CPU {cpu:.2f} s, wall {wall:.2f} s, "
          f"{trainer.episodes / cpu:,.0f} episodes per CPU second; last 200 episodes: success "
          f"{success:.3f}, length/oracle {ratio:.3f}")


if __name__ == "__main__":
    main()
