"""Pure control: the Lyapunov tracking law, diff-drive wheel mapping, step arithmetic, estimation."""
