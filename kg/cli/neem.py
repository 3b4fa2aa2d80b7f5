"""``scenekg neem EPISODE OUTDIR``: export an episode as an openEASE / KnowRob NEEM folder."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import click

from kg.base.vocab import ACT, PREFIXES
from kg.neem.narrative import DUL, SOMA
from kg.stores.base import StoreError
from kg.stores.query_files import expand_iri

__all__ = ["neem"]

_PREFIXES = {
    **PREFIXES,
    "dul": str(DUL),
    "soma": str(SOMA),
}
_FORMATS = ("ttl", "nt", "owl", "nq", "trig", "json")


def _iri(value: str, option: str) -> str:
    text = expand_iri(value, _PREFIXES)
    if text != value.strip() or text.startswith(("http://", "https://", "urn:")):
        return text
    raise click.BadParameter(
        f"{value!r} is not an IRI; use <https://…> or a prefix ({', '.join(sorted(_PREFIXES))})",
        param_hint=option,
    )


@click.command()
@click.argument("episode")
@click.argument("outdir", type=click.Path(file_okay=False, path_type=Path))
@click.option(
    "--store",
    "store_dir",
    type=click.Path(file_okay=False),
    help="Store directory holding the episode (default: $SCENEKG_STORE, else the built-in "
    "demo episodes, built in memory).",
)
@click.option(
    "--format",
    "formats",
    multiple=True,
    type=click.Choice(_FORMATS),
    help="Narrative format(s) under triples/ (repeatable; default all: Turtle, N-Triples, "
    "RDF/XML, N-Quads, TriG, KnowRob JSON triples).",
)
@click.option(
    "--activity",
    default=None,
    help="Activity class of the top-level action, e.g. act:MakingSandwich (default "
    "act:Activity; for the demo episodes their activity).",
)
@click.option(
    "--environment-class",
    default="dul:PhysicalPlace",
    show_default=True,
    help="Class of the environment individual, e.g. soma:Kitchen.",
)
@click.option("--description", default=None, help="For meta.json (default: the episode's).")
@click.option("--overwrite", is_flag=True, help="Replace OUTDIR if it is not empty.")
@click.option(
    "--soma-dir",
    type=click.Path(file_okay=False, exists=True, path_type=Path),
    default=None,
    help="Folder of SOMA/DUL RDF/XML modules: also check HermiT consistency with them "
    "(minutes for a large episode).",
)
@click.pass_context
def neem(
    ctx: click.Context,
    episode: str,
    outdir: Path,
    store_dir: str | None,
    formats: Sequence[str],
    activity: str | None,
    environment_class: str,
    description: str | None,
    overwrite: bool,
    soma_dir: Path | None,
) -> None:
    """Export EPISODE as a NEEM (narrative-enabled episodic memory) in OUTDIR.

    Writes meta.json, triples/ (the SOMA/DUL narrative in the chosen formats, and
    roslog/triples.json for mongoimport) and tf/roslog/tf.json (one tf document per pose), then
    checks KnowRob's NEEM requirements (queries/neem/check_*.rq); fails if one does not hold.
    Times in the narrative are seconds from the episode start (see meta.json).
    """
    from kg.neem.layout import write_neem
    from kg.neem.narrative import NeemExportError
    from kg.neem.tf import TfError
    from kg.neem.validate import (
        NeemValidationError,
        check_dump,
        hermit_consistency,
        soma_files,
    )
    from kg.stores.factory import open_store

    location = store_dir or os.environ.get("SCENEKG_STORE")
    try:
        with open_store(location or None) as store:
            demo_activity = None
            if not location:
                from kg.demo import run_demo

                if not ctx.find_root().params.get("quiet"):
                    click.echo("(no --store: exporting the built-in demo episodes)", err=True)
                result = run_demo(store)
                # The demo's episodes are examples of these activities (README, docs).
                demo_activity = {
                    result.kitchen.trace.episode_id: str(ACT.MakingSandwich),
                    result.navigation.trace.episode_id: str(ACT.IndoorRobotNavigation),
                }.get(episode)
            chosen = _iri(activity, "--activity") if activity else demo_activity
            dump = write_neem(
                store,
                episode,
                outdir,
                formats=tuple(formats) or _FORMATS,
                activity=chosen or str(ACT.Activity),
                environment_class=_iri(environment_class, "--environment-class"),
                description=description,
                overwrite=overwrite,
            )
    except (StoreError, NeemExportError, TfError, ValueError) as exc:
        raise click.ClickException(str(exc)) from None
    counts = dump.meta["counts"]
    click.echo(
        f"NEEM of {episode} in {dump.path}: {counts['actions']} actions, {counts['states']} "
        f"states, {counts['entities']} entities, {counts['triples']} triples; "
        f"{dump.tf_documents} tf documents in {counts['tf_frames']} frames"
    )
    try:
        results = check_dump(dump.path)
    except NeemValidationError as exc:
        raise click.ClickException(str(exc)) from None
    for r in results:
        click.echo(f"  {r}")
    failed = [r.name for r in results if not r.passed]
    if soma_dir is not None:
        try:
            report = hermit_consistency(dump.narrative.graph, soma_files(soma_dir))
        except (NeemValidationError, RuntimeError, TimeoutError) as exc:
            raise click.ClickException(f"consistency check: {exc}") from None
        click.echo(f"  HermiT with SOMA/DUL: {report.message} ({report.seconds:.1f} s)")
        if not report.consistent:
            failed.append("HermiT consistency")
    if failed:
        raise click.ClickException(f"NEEM requirement(s) not met: {', '.join(failed)}")
