"""letitroll.core: robots, worlds, learning rules, the compiled loop and the experiments;
it never imports the lab (letitroll.app), the command line (letitroll.cli) or viser."""
