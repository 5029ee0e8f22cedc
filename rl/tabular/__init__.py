"""The tabular world: exact planning on a known finite MDP (`planning`), stochastic value
iteration (`svi`, Figure 1-1), the explicit-model estimate (`explicit_model`) and policy
stabilization (`metrics`, Figure 1-2)."""
