"""Built-in ways to command a robot from inside the simulator process (no agent)."""
