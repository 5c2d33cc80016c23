"""CLI plumbing shared by the commands: one-line errors, rich output."""

from __future__ import annotations

import functools
import logging
import os
import sys
from collections.abc import Callable
from typing import Any

import typer

from .errors import CalibError


def stage_command(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Run a command body; a CalibError becomes one line on stderr and exit code 1."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from . import progress

        progress.enable(sys.stderr.isatty() or os.environ.get("CALIB_PROGRESS") == "1")
        logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
        try:
            return fn(*args, **kwargs)
        except CalibError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(1) from None
        except KeyboardInterrupt:
            typer.echo("interrupted: artifacts already written are complete", err=True)
            raise typer.Exit(130) from None
        except (typer.Exit, typer.Abort):
            raise
        except Exception as exc:  # noqa: BLE001 - last resort: no tracebacks for users
            if os.environ.get("CALIB_DEBUG"):
                raise
            typer.echo(f"internal error: {type(exc).__name__}: {exc} "
                       "(a bug in calib; rerun with CALIB_DEBUG=1 for the traceback and report it)", err=True)
            raise typer.Exit(3) from None

    return wrapper


def print_table(title: str, columns: list[str], rows: list[list[Any]]) -> None:
    """A rich table on stdout, under a title line (not wrapped to the table's width)."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console()
    console.print(f"[bold]{escape(title)}[/bold]")
    table = Table()
    for c in columns:
        table.add_column(c, justify="right" if c != columns[0] else "left")
    for r in rows:
        table.add_row(*[str(v) for v in r])
    console.print(table)
