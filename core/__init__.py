"""letitroll's core: robot, sensors, homeokinetic controller and session; knows nothing of viser."""
