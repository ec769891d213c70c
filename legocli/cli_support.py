"""What every click command of legocli shares: exit codes and the one-line error report.

The top-level group (:mod:`legocli.cli`) and the subcommands that live beside their package
(``sweep/command.py``, ``trace/command.py``, ``learning/command.py``) all import from here, so no
subcommand imports :mod:`legocli.cli` back. Only click and :mod:`legocli.errors` are imported, so
``legocli --help`` stays fast.
"""

from __future__ import annotations

import sys
from typing import NoReturn

import click

from legocli.errors import LegoError

EXIT_DONE = 0
"""The command did all its work."""
EXIT_INCOMPLETE = 1
"""The command ran but did not finish its work (a mission that missed a brick, a seed that failed)."""
EXIT_BAD_INPUT = 2
"""Bad input: a malformed file, a bad flag, an output folder that cannot be written."""
EXIT_INTERRUPTED = 130
"""Ctrl-C (128 + SIGINT, as a shell reports it)."""


def error_line(message: object) -> str:
    """``legocli: error: <message>`` as one printable line: control characters (a path's newline) escaped."""
    text = str(message)
    printable = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)
    return f"legocli: error: {printable}"


def fail(err: Exception) -> NoReturn:
    """Print ``err`` as one error line on stderr and exit with its exit code (2 unless it names another)."""
    click.echo(error_line(err), err=True)
    sys.exit(getattr(err, "exit_code", EXIT_BAD_INPUT))


def run_reporting_errors(fn, writing: str, **options):
    """Run a command body: a LegoError or an unwritable file is one line on stderr and exit 2,
    Ctrl-C exits 130. Returns what ``fn`` returns.

    Args:
        fn: the command body, called with ``options``.
        writing: what the command writes, for the message of an ``OSError`` ("the outputs").
    """
    try:
        return fn(**options)
    except LegoError as err:
        click.echo(error_line(err), err=True)
        sys.exit(EXIT_BAD_INPUT)
    except OSError as err:
        click.echo(error_line(f"cannot write {writing}: {err}"), err=True)
        sys.exit(EXIT_BAD_INPUT)
    except KeyboardInterrupt:
        click.echo("legocli: interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
