"""hrl_from_scratch: the networks of "Learning Transferable Meta-Policies for Hierarchical Task
Decomposition and Planning Composition", written by hand in NumPy.

Subpackages: core (ops, Module protocol, gradcheck, optimisers, checkpoints, equation index),
rbm, rnn, envs, agents, tasks, viz. The command line lives in cli.py.
"""

__version__ = "0.1.0"
