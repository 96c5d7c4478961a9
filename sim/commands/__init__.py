"""One module per ``navexplain`` command; see ``sim.cli``."""
