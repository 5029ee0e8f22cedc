"""The lab's experiments as library code: each module has `run(config) -> results`,
`report(results) -> markdown` and its plots; the scripts in `scripts/` parse flags,
call them and write the run directory.

    planning_table  the optimal taxicab policy against γ, the two-state threshold
    figure_1_2      SVI's policy stabilization against exploration (Figure 1-2)
    explicit_model  the explicit-model approach against SVI over experience (section 3)
    cmac_demo       CMAC demonstrations: hashing, offsets, multiresolution, drift, TD(0)
                    (its report and figures in cmac_demo_report)
    figure_1_4      SVIC's failures before balance over many seeds (Figure 1-4),
                    the cart's drift, a track-limited rerun, a value picture
    svic_study      SVIC's settings varied one at a time, on a separate seed range
    kept_controllers  how a seed's balanced greedy policy fares from unseen starts as
                    learning goes on after its first balanced judgement, for the
                    chapter's settings and tuned presets
    reinforcement   continuous reinforcement (time to the first 600 s trial) and
                    goal reinforcement (share of seeds that learn to reach the goal),
                    each from its tuned preset
    ceiling         how often controllers that know the model last 600 s under 15%
                    random actions: the bound exploration puts on judgement (a)
    stabilization   SVI's policy stabilization (Figure 1-2), one configuration on many seeds
    cmac_fit        a CMAC fitting a target from noisy samples, on many seeds
    sweep_summary   a sweep's (rl.runners.sweep) table and plots per swept setting
    registry        the experiments the runners take by name: a sweep runs any of them
                    ("svi", "svic", "svic_goal", "cmac", "ase_ace"), a study tunes
                    "svic", "svic_goal" and "ase_ace"
    common, taxicab, markdown
                    what the SVIC experiments, the taxicab experiments and every
                    report share
"""
