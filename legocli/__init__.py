"""legocli: a headless batch simulator of a mobile manipulator that tidies up LEGO bricks."""

__version__ = "0.1.0"
