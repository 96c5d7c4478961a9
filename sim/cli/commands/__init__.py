"""One module per ``navexplain`` command; see ``navexplain.sim.cli``."""
