"""Supervised demonstration tasks for the recurrent cells."""
