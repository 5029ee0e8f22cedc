"""Cart-pole controllers and bounds computed from the true equations of motion: the LQR of
the exact linearisation and an expectimax lookahead (`lookahead`), and the least chance of
failing under exploration (`survival`)."""
