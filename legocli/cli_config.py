"""The ``--config FILE.toml`` and ``--set KEY=VALUE`` options every simulating command shares, and
``--strategy``.

Only click is imported here; the config layer (:mod:`legocli.config.overrides`) parses and checks
the values when the command runs. The flags of a command give the starting config, then the files
apply in order, then the ``--set`` values in order; a later value of a key wins.
"""

from __future__ import annotations

from pathlib import Path

import click

CONFIG_HELP = (
    "TOML config file of keys to change, e.g. `[base]` `lyapunov_kp = 5.0` (repeatable: later files win). "
    "Applied after the other flags, before --set. `legocli config show` prints one; --explain says what each key is."
)
SET_HELP = (
    "Change one config key, e.g. base.lyapunov_kp=5 or mission.strategy=plan (repeatable; applied after "
    "the --config files, the last one wins). The keys: `legocli config show --explain`."
)


def config_options(fn):
    """Add ``--config`` (``config_files``) and ``--set`` (``sets``), both repeatable, to a click command."""
    fn = click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help=SET_HELP)(fn)
    return click.option(
        "--config",
        "config_files",
        multiple=True,
        type=click.Path(path_type=Path, dir_okay=False),
        metavar="FILE.toml",
        help=CONFIG_HELP,
    )(fn)


STRATEGY_METAVAR = "greedy|plan|FILE.py:NAME|MODULE:NAME"
STRATEGY_HELP = (
    "Assignment 3 route strategy: greedy is the report's Algorithm 1; plan takes the step with the "
    "least expected route, weighing what the unexplored areas may hold, and the best order of pick-ups "
    "and deliveries once every area is known (shorter routes on average); or your own, FILE.py:NAME or "
    "package.module:NAME: a callable (graph, state, roles) -> Decision (README, 'Your own strategy')."
)


def strategy_option(help_text: str = STRATEGY_HELP):
    """``--strategy`` (``strategy``, default ``greedy``); the mission loads what it names when the command runs."""
    return click.option("--strategy", metavar=STRATEGY_METAVAR, default="greedy", show_default=True, help=help_text)
