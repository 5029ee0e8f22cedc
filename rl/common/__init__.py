"""What every package of `rl` uses: atomic files and bundles (`io`), Ctrl-C held where a
record would be half written (`interrupts`), the check of a config dict's keys (`fields`),
the checks a learner's checkpoint makes before it restores (`checkpoints`), seed lists in
every form the lab writes them (`seeds`) and censored quantiles over seeds (`stats`)."""
