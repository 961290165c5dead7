"""Agents: the actor-critic of Algorithm 1, its baselines, and the analysis of its episodes."""
