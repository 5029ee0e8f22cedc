"""Imported by pytest before any test module: `tasks` first, so that the package picks
the GL backend (`tasks.gl`) before a test module imports dm_control."""

import tasks  # noqa: F401
