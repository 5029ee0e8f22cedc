"""What every package of `rl` uses: atomic files and bundles (`io`), Ctrl-C held where a
record would be half written (`interrupts`)."""
