"""Pure planning: map graph and routing, turn-drive-turn primitives, cubic joint trajectories."""
