"""Plots and tables: one function per table or figure of the dissertation."""
