"""SVIC's approximator: one CMAC per action over the cart-pole's state, the CMACs' inputs
from observations (`cmac_inputs`), and the `SVICConfig` fields that shape them.

The approximator fields of `SVICConfig` (checked by `check_approximator`):
  num_storage: M, storage elements per CMAC (the chapter's 64).
  num_partitions: P, offset partitions per CMAC.
  resolution: regions per dimension of one partition, over (θ, θ̇, ẋ[, x]).
  lower, upper: the CMAC's box over (θ [rad], θ̇ [rad/s], ẋ [m/s]); inputs
    outside clip to its edge.
  cart_bounds: the box's (lower, upper) for x [m] with include_cart_position.
  angle_edges: () for resolution[0] regions of θ evenly spread over the box, or
    their resolution[0] − 1 inner boundaries [rad], increasing, inside
    (lower[0], upper[0]): θ is mapped piecewise-linearly so that the CMAC's
    uniform regions fall between them (`rl.svic.rules.warp_angle`; the other
    partitions are displaced in the mapped θ). Barto et al.'s boxes split θ at 0,
    ±1° and ±6° of ±12°, finest near upright. Needs no Dyna (its model and
    failure rule read θ itself).
  hash_seed: seed of the CMACs' hash functions (shared by all seeds).
  offsets: how the partitions are displaced, "uniform" or "asymmetric" (tiles3's;
    `rl.cmac.CMACConfig.offsets`).
  initial_value: every storage element's initial weight, so each CMAC_i(x)
    starts there (0 is optimistic, as the rewards are -1 or 0).
  collision_free: give every region its own storage element (M becomes the
    number of regions) instead of hashing onto num_storage.
  include_cart_position: the state is (θ, θ̇, ẋ, x) instead of the chapter's.
  mirror: fold the cart-pole's mirror symmetry into the CMACs' input
    (`rl.svic.rules.fold`): a state with θ < 0 is learned and acted on as
    −(θ, θ̇, ẋ, x) with +F ↔ −F, so the policy acts alike from either side (one
    learned without it may hold from the starts that lean one way only). Needs a
    symmetric task (`SYMMETRIC_TASKS`) and no Dyna (its model is of unfolded
    transitions).
  multiresolution: None (vanilla CMACs), or "staged" or "parallel": each
    action's CMAC is a multiresolution stack of num_levels levels, the coarsest
    at `resolution`, each next one twice as fine, each of num_storage elements
    (`rl.cmac.multiresolution`); staged trains level l during learning steps
    [l·T, (l+1)·T), T = level_steps, at β falling to 0; parallel trains every
    level at β·level_ratio^l. No traces, collision_free or initial_value then.
"""

import numpy as np

from rl.cmac import CMAC, CMACConfig
from rl.cmac.multiresolution import MultiresolutionCMAC, MultiresolutionConfig, Parallel, Staged
from rl.svic.rules import fold, warp_angle
from tasks.checks import check_count, is_real

MULTIRESOLUTION = (None, "staged", "parallel")
SYMMETRIC_TASKS = ("balance", "balance_continuous")     # the goal at x = +1 m is not


def check_approximator(config):
    """Checks `config`'s approximator fields (module docstring) and how they fit its
    others; returns {field: value} of those it normalizes."""
    if not is_real(config.initial_value):
        raise TypeError(f"initial_value must be a real number, got {config.initial_value!r}")
    if not abs(config.initial_value) <= 1e6:
        raise ValueError(f"initial_value must lie in [-1e6, 1e6], got {config.initial_value!r}")
    if config.multiresolution not in MULTIRESOLUTION:
        raise ValueError(f"multiresolution must be one of {MULTIRESOLUTION}, "
                         f"got {config.multiresolution!r}")
    checked = {"initial_value": float(config.initial_value),
               "num_levels": check_count("num_levels", config.num_levels),
               "level_steps": check_count("level_steps", config.level_steps)}
    Parallel(1.0, config.level_ratio)     # validates level_ratio in (0, 1)
    if config.multiresolution is not None:
        if config.trace > 0 or config.collision_free or config.initial_value:
            raise ValueError("trace λ > 0, collision_free and initial_value need vanilla "
                             "CMACs (multiresolution=None)")
        level_schedule(config)      # validates learning_rate and level_ratio
    if config.mirror and (config.task not in SYMMETRIC_TASKS or config.planning_updates):
        raise ValueError(f"mirror needs a task unchanged by the mirror, one of "
                         f"{SYMMETRIC_TASKS} (got {config.task!r}), and no Dyna "
                         "(planning_updates 0)")
    if len(config.cart_bounds) != 2:
        raise ValueError(f"cart_bounds must be (lower, upper), got {config.cart_bounds!r}")
    cmac_config(config)             # validates the CMAC's layout
    checked["angle_edges"] = _check_angle_edges(config)
    return checked


def _check_angle_edges(config):
    edges = config.angle_edges
    if not edges:
        return edges
    if not all(is_real(e) for e in edges):
        raise TypeError(f"angle_edges must be real numbers, got {edges!r}")
    edges = tuple(float(e) for e in edges)
    regions = config.resolution[0]
    if len(edges) != regions - 1:
        raise ValueError(f"angle_edges must hold resolution[0] - 1 = {regions} - 1 inner "
                         f"boundaries of θ's regions, got {len(edges)}")
    bounds = (config.lower[0], *edges, config.upper[0])
    if not all(a < b for a, b in zip(bounds, bounds[1:])):
        raise ValueError(f"angle_edges must increase strictly inside (lower[0], upper[0]) "
                         f"= ({config.lower[0]!r}, {config.upper[0]!r}), got {edges!r}")
    if config.planning_updates:
        raise ValueError("angle_edges needs no Dyna (planning_updates 0): its model and "
                         "failure rule read θ itself, not its mapped regions")
    return edges


def cmac_config(config) -> CMACConfig:
    """The `CMACConfig` of every action's CMAC (hash shared by every seed)."""
    lower, upper = tuple(config.lower), tuple(config.upper)
    if config.include_cart_position:
        lower, upper = lower + config.cart_bounds[:1], upper + config.cart_bounds[1:]
    resolution = config.resolution
    if len(resolution) == 3 and config.include_cart_position:
        raise ValueError("resolution must hold 4 entries (θ, θ̇, ẋ, x) with "
                         f"include_cart_position, got {resolution!r}")
    if len(resolution) != config.num_dims or len(lower) != config.num_dims:
        raise ValueError(
            f"resolution, lower and upper must hold {config.num_dims} entries; got "
            f"{resolution!r}, {config.lower!r}, {config.upper!r}")
    fields = dict(lower=lower, upper=upper, resolution=resolution,
                  num_partitions=config.num_partitions, num_storage=config.num_storage,
                  offsets=config.offsets, hash_seed=config.hash_seed)
    cmac = CMACConfig(**fields)
    if config.collision_free:
        cmac = CMACConfig(**{**fields, "num_storage": cmac.num_regions})
    return cmac


def multiresolution_config(config) -> MultiresolutionConfig:
    """The levels of each action's multiresolution CMAC (see `multiresolution`)."""
    base = cmac_config(config)
    levels = []
    for level in range(config.num_levels):
        fields = dict(lower=base.lower, upper=base.upper,
                      resolution=tuple(r * 2**level for r in base.resolution),
                      num_partitions=base.num_partitions, num_storage=config.num_storage,
                      offsets=config.offsets, hash_seed=config.hash_seed + level)
        levels.append(CMACConfig(**fields))
    return MultiresolutionConfig(tuple(levels))


def level_schedule(config):
    """The `rl.cmac.multiresolution` schedule of per-level rates, Staged or Parallel."""
    if config.multiresolution == "staged":
        return Staged(config.level_steps, config.learning_rate)
    return Parallel(config.learning_rate, config.level_ratio)


def build(config, num_runs):
    """Fresh CMACs, one per action: a `CMAC`, or a `MultiresolutionCMAC`."""
    if config.multiresolution is None:
        return CMAC(cmac_config(config), num_runs=num_runs, num_outputs=config.num_actions,
                    initial_value=config.initial_value)
    return MultiresolutionCMAC(multiresolution_config(config), num_runs=num_runs,
                               num_outputs=config.num_actions)


def cmac_inputs(config, observation):
    """The CMACs' inputs of a batch of cart-pole observations: x = (θ, θ̇, ẋ), with the
    cart position appended if `config` has it, folded with its mirror (`fold`), θ's
    regions between its angle_edges (`warp_angle`).
    Returns (x, flipped): float64 (B, d), C-contiguous, and bool (B,)."""
    state = observation["state"]
    if config.include_cart_position:
        state = np.concatenate([state, observation["cart_position"][:, None]], axis=1)
    x, flipped = fold(state, config.mirror)
    x = warp_angle(x, config.angle_edges, config.lower[0], config.upper[0])
    return np.ascontiguousarray(x, dtype=float), flipped
