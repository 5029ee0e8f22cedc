"""What runs experiments: the `Experiment` value a runner is given (`experiment`), sweeps of
configurations × seeds on a local pool or a Dask cluster (`sweep`), and the local process
pool that a Ctrl-C stops at once (`pool`). The runners import no experiment:
`rl.experiments.registry` names the lab's."""

from rl.runners.experiment import Experiment
from rl.runners.pool import spawn_pool

__all__ = ["Experiment", "spawn_pool"]
