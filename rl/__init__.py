"""Learners and their parts: exact planners, SVI, CMAC approximators, metrics, I/O."""
