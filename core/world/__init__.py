"""The physical world: the sphere robot, terrain generation, scene files and the compiled model."""
