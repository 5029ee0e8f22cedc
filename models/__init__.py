"""MJCF models of the lab, installed as the package data of `tasks.models`."""
