"""Plots: one function per dissertation table or figure, returning Figure and Axes."""
