"""The simulator: arena, wind, plume, robot, sensors, scenarios, environment."""
