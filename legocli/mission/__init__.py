"""The mission: world generation and the one control loop of assignments 1-3."""
