"""What the model-control tests share: Barto's task, and a short run of it."""

from rl.model_control import ModelControlConfig
from tasks import cartpole_logic as logic

BARTO = {"track_limit": logic.BARTO_TRACK_LIMIT, "force": logic.BARTO_FORCE, "num_actions": 2}
SHORT = ModelControlConfig(**BARTO, time_limit=400 * logic.CONTROL_TIMESTEP, max_trials=4,
                           warmup_transitions=5, refit_interval=20)
