"""The ``--config FILE.toml`` and ``--set KEY=VALUE`` options every simulating command shares.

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
