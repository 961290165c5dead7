"""Plots and tables: one function per dissertation table or figure, each returning a Figure."""
