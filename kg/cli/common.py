"""What the ``scenekg`` commands share: the store option, opening a store, failing with a
message, progress bars. Its own module, so that the commands in ``kg/cli_*.py`` and
``kg/cli/main.py`` import it without importing each other."""

from __future__ import annotations

import os
import sys

import click

from kg.stores.base import StoreError, TripleStore
from kg.stores.factory import open_store

_STORE_HELP = (
    "Store directory (embedded Oxigraph on disk); created if missing. "
    "Default: $SCENEKG_STORE, else a fresh in-memory store."
)


def _fail(message: str) -> None:
    raise click.ClickException(message)


def _open(store: str | None) -> TripleStore:
    try:
        return open_store(store or os.environ.get("SCENEKG_STORE") or None)
    except StoreError as exc:
        _fail(str(exc))
        raise


def _progress(ctx: click.Context, total: int, desc: str):
    from tqdm import tqdm

    quiet = ctx.find_root().params.get("quiet", False)
    return tqdm(
        total=total, desc=desc, disable=True if quiet else None, leave=False, file=sys.stderr
    )
