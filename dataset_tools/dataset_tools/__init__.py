"""Offline analysis of recorded sessions: pure library functions with a thin CLI."""
