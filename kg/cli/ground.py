"""``scenekg ground``: perception → grounding → graph for recordings."""

from __future__ import annotations

from collections.abc import Sequence

import click

from kg.cli.common import STORE_HELP, fail, open_cli_store, progress_bar
from kg.rdf.episode import DEFAULT_OBSERVATION_RATE_HZ

__all__ = ["ground"]


@click.command()
@click.argument("inputs", nargs=-1, required=True, type=click.Path(exists=True))
@click.option("--store", "store_dir", type=click.Path(file_okay=False), help=STORE_HELP)
@click.option("--episode", "episode_id", help="Episode id (only with a single input).")
@click.option(
    "--observation-rate",
    type=float,
    default=DEFAULT_OBSERVATION_RATE_HZ,
    show_default=True,
    help="Observations written per entity and second (Hz); 0 = every frame.",
)
@click.option("--accept-inferred", is_flag=True, help="Use joints the tracker only inferred.")
@click.pass_context
def ground(
    ctx: click.Context,
    inputs: Sequence[str],
    store_dir: str | None,
    episode_id: str | None,
    observation_rate: float,
    accept_inferred: bool,
) -> None:
    """Perceive, ground and load recordings: each INPUT is a recording folder (with a
    recording.toml naming its skeleton file, point-cloud list, robot trajectory and sensor
    mounts), a recording.toml, or a bare skeleton file (.skeleton, joints_*.txt,
    *_skeleton3D.txt, .csv, .json). Each becomes one episode's named graph. Reports persons,
    objects, frames, and every skipped or masked sample."""
    from kg.base.vocab import episode_graph
    from kg.grounding.rules.interactions import load_definitions
    from kg.pipeline.recording import ground_recording, open_recording
    from perception.recording import PerceptionParams

    if episode_id is not None and len(inputs) > 1:
        fail("--episode names one episode; give one input with it")
    if observation_rate < 0:
        fail("--observation-rate must be >= 0 Hz")
    params = PerceptionParams(accept_inferred=accept_inferred)
    try:
        recordings = [open_recording(p, episode_id=episode_id) for p in inputs]
    except ValueError as exc:
        fail(str(exc))
    rules = load_definitions()
    total = sum(0 if r.clouds is None else len(r.clouds.files) for r in recordings)
    with (
        open_cli_store(store_dir) as store,
        progress_bar(ctx, total or len(recordings), "ground") as bar,
    ):
        for recording in recordings:
            bar.set_postfix_str(recording.episode_id)
            try:
                result = ground_recording(
                    store,
                    recording,
                    params=params,
                    rules=rules,
                    observation_rate_hz=observation_rate or None,
                    progress=bar.update if total else None,
                )
            except ValueError as exc:
                fail(str(exc))
            if not total:
                bar.update()
            ep = result.episode
            click.echo(result.report.summary())
            found = ", ".join(f"{k} {v}" for k, v in sorted(result.occurrences.items()))
            click.echo(
                f"  {len(ep.facts)} fluent intervals; occurrences: {found or 'none'}; "
                f"{ep.triples} triples in <{episode_graph(recording.episode_id)}>"
            )
