"""A timeline picture of an episode: fluents, interactions, their grounding, permissions.

One row per fluent (type and arguments) and per interaction (type and participants); bars for
their intervals in seconds; an interval still open when the data ended is drawn to the end
with a hatched fade and an arrow. Grounding is visible: a line from each interaction bar to
every fact it was grounded in (``Evaluation.grounding``). Permission rows (``poss_at``) are
coloured by segment: permitted because empty, permitted because everyone inside is excused, or
blocked, each labelled when wide enough. Interactions come first (in time order), then the
permissions, then the fluents (sorted by type and arguments). Labels use qnames (``qs:``,
``act:``) and entity names.

matplotlib is imported inside :func:`plot_timeline` (Agg backend), so importing this module
costs nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kg.base.vocab import qname
from kg.grounding.facts import EntityTable, Facts
from kg.grounding.rules.interactions import Evaluation

__all__ = ["TimelineSummary", "grounding_facts", "plot_timeline"]

_PERMISSION_COLOURS = {"empty": "#b7e4c7", "excused": "#52b788", "blocked": "#e5383b"}
_FLUENT_COLOUR = "#8d99ae"
_INTERACTION_COLOURS = (
    "#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#2ca02c",
    "#d62728", "#7f7f7f", "#aec7e8", "#ffbb78", "#c5b0d5", "#c49c94",
)  # fmt: skip


@dataclass(frozen=True)
class TimelineSummary:
    """What was drawn: the row labels top to bottom and the counts."""

    path: Path
    rows: tuple[str, ...]
    n_interaction_rows: int
    n_permission_rows: int
    n_fluent_rows: int
    n_bars: int
    n_links: int


def _qname(iri: str) -> str:
    """A project term as ``qs:…``/``act:…``, any other IRI as its local name (a row label)."""
    return qname(iri) or iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def _label(facts: Facts, i: int, entities: EntityTable) -> str:
    args = ", ".join(entities.names[a] for a in facts.args[i].tolist() if a >= 0)
    return f"{_qname(facts.types[int(facts.type[i])])}({args})"


def plot_timeline(
    facts: Facts,
    evaluation: Evaluation | None,
    entities: EntityTable,
    path: str | Path,
    *,
    frame_rate: float,
    permissions=None,
    title: str = "episode timeline",
    fluent_types: Sequence[str] | None = None,
    grounding_only: bool = False,
    end_frame: int | None = None,
    dpi: int = 110,
) -> TimelineSummary:
    """Draw the timeline of an episode to ``path`` (PNG).

    Parameters
    ----------
    facts : Facts
        Fluent facts (and any other input facts, e.g. plan facts).
    evaluation : Evaluation or None
        Interactions derived from ``facts`` with their grounding.
    entities : EntityTable
    path : file to write (the format follows the suffix; PNG recommended)
    frame_rate : float
        Frames per second (the time axis is in seconds).
    permissions : PermissionResult, optional
        ``poss_at`` results; one row per action binding.
    fluent_types : IRIs, optional
        Draw only fluents of these types (default: all).
    grounding_only : bool
        Draw only the fluents some interaction was grounded in.
    end_frame : int, optional
        Right end of the axis, where open intervals end (default: the last end).

    Raises
    ------
    ValueError
        If there is nothing to draw, or ``frame_rate`` is not positive.
    """
    if not frame_rate > 0:
        raise ValueError(f"plot_timeline: frame_rate must be positive, got {frame_rate}")
    derived = evaluation.derived if evaluation is not None else None
    grounding = evaluation.grounding if evaluation is not None else None
    perm_items = tuple(permissions.items) if permissions is not None else ()

    # --- fluent rows ---------------------------------------------------------------------
    keep = np.ones(len(facts), dtype=bool)
    if fluent_types is not None:
        wanted = np.array([t in set(fluent_types) for t in facts.types], dtype=bool)
        keep &= wanted[facts.type] if len(facts) else keep
    if grounding_only:
        used = np.isin(facts.fact_id, grounding.source if grounding is not None else [])
        keep &= used
    fluent_idx = np.flatnonzero(keep)
    n_derived = len(derived) if derived is not None else 0
    if fluent_idx.size == 0 and n_derived == 0 and not perm_items:
        raise ValueError(
            "plot_timeline: nothing to draw (no fluent facts, interactions or permissions)"
        )

    # rows: label -> list of (table, index); interactions by first begin, fluents by label
    inter_rows: dict[str, list[int]] = {}
    if derived is not None:
        for i in np.lexsort((derived.end, derived.begin)).tolist():
            inter_rows.setdefault(_label(derived, i, entities), []).append(i)
    fluent_rows: dict[str, list[int]] = {}
    for i in fluent_idx.tolist():
        fluent_rows.setdefault(_label(facts, i, entities), []).append(i)
    fluent_labels = sorted(fluent_rows)
    perm_labels = [
        f"poss_at {_qname(p.definition.defines)}({', '.join(p.binding_names)})" for p in perm_items
    ]
    labels = [*inter_rows, *perm_labels, *fluent_labels]
    y_of = {lab: k for k, lab in enumerate(labels)}

    ends = [int(facts.end.max())] if len(facts) else []
    if n_derived:
        ends.append(int(derived.end.max()))
    ends += [p.span[1] for p in perm_items]
    last = end_frame if end_frame is not None else max(ends + [1])
    t_end = last / frame_rate

    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    n_rows = len(labels)
    longest = max(len(s) for s in labels)
    fig_w = 12.0 + min(longest, 60) * 0.06
    fig_h = 1.6 + 0.32 * n_rows
    fig, ax = plt.subplots(figsize=(fig_w, fig_h), dpi=dpi)
    height = 0.62
    n_bars = 0
    bar_xy: dict[int, tuple[float, float]] = {}  # fact id -> (x centre, y) for links

    def draw_bar(y, b, e, is_open, colour, fid, alpha=0.9):
        nonlocal n_bars
        x0, x1 = b / frame_rate, (last if is_open else e) / frame_rate
        width = max(x1 - x0, 0.5 / frame_rate)
        if is_open:
            seen = max(e / frame_rate - x0, 0.0)
            ax.broken_barh([(x0, seen)], (y - height / 2, height), color=colour, alpha=alpha)
            tail = max(x1 - x0 - seen, 0.0) + 0.025 * t_end  # beyond the data: unknown end
            for k in range(4):  # a fade
                ax.broken_barh(
                    [(x0 + seen + k * tail / 4, tail / 4)],
                    (y - height / 2, height),
                    facecolor=colour,
                    alpha=0.45 - 0.1 * k,
                    hatch="///",
                    edgecolor="white",
                    lw=0,
                )
            ax.annotate(
                "",
                xy=(x0 + seen + tail + 0.012 * t_end, y),
                xytext=(x0 + seen + tail - 0.004 * t_end, y),
                arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.4),
            )
        else:
            ax.broken_barh([(x0, width)], (y - height / 2, height), color=colour, alpha=alpha)
        n_bars += 1
        if fid is not None:
            bar_xy[int(fid)] = (x0, x1 if is_open else x0 + width, y)

    type_colour: dict[str, str] = {}
    if derived is not None:
        for i in np.lexsort((derived.end, derived.begin)).tolist():
            t = derived.types[int(derived.type[i])]
            if t not in type_colour:
                k = len(type_colour) % len(_INTERACTION_COLOURS)
                type_colour[t] = _INTERACTION_COLOURS[k]
        for lab, idx in inter_rows.items():
            for i in idx:
                t = derived.types[int(derived.type[i])]
                draw_bar(
                    y_of[lab],
                    int(derived.begin[i]),
                    int(derived.end[i]),
                    bool(derived.open_end[i]),
                    type_colour[t],
                    derived.fact_id[i],
                )
    for lab in fluent_labels:
        for i in fluent_rows[lab]:
            draw_bar(
                y_of[lab],
                int(facts.begin[i]),
                int(facts.end[i]),
                bool(facts.open_end[i]),
                _FLUENT_COLOUR,
                facts.fact_id[i],
                alpha=0.75,
            )
    for lab, p in zip(perm_labels, perm_items, strict=True):
        y = y_of[lab]
        for s in p.segments:
            x0, w = s.begin / frame_rate, (s.end - s.begin) / frame_rate
            ax.broken_barh(
                [(x0, w)], (y - height / 2, height), color=_PERMISSION_COLOURS[s.kind], alpha=0.95
            )
            n_bars += 1
            if w > 0.06 * t_end:
                who = ", ".join(entities.names[k] for k in s.who)
                text = s.kind + (f": {who}" if who else "")
                ax.text(x0 + w / 2, y, text, ha="center", va="center", fontsize=7.5)

    # --- grounding links ---------------------------------------------------------------
    # A link leaves the interaction bar at the point nearest the middle of the source bar
    # and ends on that middle, so links are short and mostly vertical.
    n_links = 0
    if grounding is not None and derived is not None:
        colour_of = {
            int(fid): type_colour[derived.types[int(t)]]
            for fid, t in zip(derived.fact_id.tolist(), derived.type.tolist(), strict=True)
        }
        for dst, src in zip(grounding.derived.tolist(), grounding.source.tolist(), strict=True):
            if dst in bar_xy and src in bar_xy:
                (a0, a1, y0), (b0, b1, y1) = bar_xy[dst], bar_xy[src]
                xs = (b0 + b1) / 2
                xd = min(max(xs, a0), a1)
                dy = height / 2 if y1 > y0 else -height / 2
                ax.plot(
                    [xd, xs], [y0 + dy, y1 - dy], color=colour_of[dst], lw=0.8, alpha=0.6, zorder=3
                )
                ax.plot([xs], [y1 - dy], marker="v" if dy > 0 else "^", ms=3.5,
                        color=colour_of[dst], alpha=0.8, zorder=3)  # fmt: skip
                n_links += 1

    # --- axes --------------------------------------------------------------------------
    ax.set_yticks(range(n_rows))
    ax.set_yticklabels(labels, fontsize=8)
    ax.set_ylim(n_rows - 0.4, -0.6)
    ax.set_xlim(0, t_end * 1.05)
    ax.set_xlabel("time (s)")
    ax.set_title(title)
    ax.grid(axis="x", color="#dddddd", lw=0.6)
    ax.axvline(t_end, color="#666666", ls=":", lw=0.9)
    ax.text(t_end, -0.55, " end of data", fontsize=7, color="#666666", va="bottom")
    ax.set_axisbelow(True)
    for k, lab in enumerate(labels):  # separate the blocks of rows
        if (k and (lab in perm_labels) != (labels[k - 1] in perm_labels)) or (
            k and (lab in fluent_rows) != (labels[k - 1] in fluent_rows)
        ):
            ax.axhline(k - 0.5, color="#999999", lw=0.8)
    handles = [Patch(color=c, label=_qname(t)) for t, c in type_colour.items()]
    if fluent_labels:
        handles.append(Patch(color=_FLUENT_COLOUR, label="fluent (holds-in)"))
    handles.append(
        Patch(facecolor="#bbbbbb", hatch="///", edgecolor="#777777", label="open (still holding)")
    )
    if n_links:
        handles.append(Line2D([0], [0], color="#555555", lw=0.8, marker="v", ms=4,
                              label="grounded in (interaction → fact)"))  # fmt: skip
    if perm_items:
        handles += [
            Patch(color=_PERMISSION_COLOURS["empty"], label="permitted: empty"),
            Patch(color=_PERMISSION_COLOURS["excused"], label="permitted: excused"),
            Patch(color=_PERMISSION_COLOURS["blocked"], label="blocked"),
        ]
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.005, 1.0),
        fontsize=8,
        frameon=False,
    )
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return TimelineSummary(
        path,
        tuple(labels),
        len(inter_rows),
        len(perm_labels),
        len(fluent_labels),
        n_bars,
        n_links,
    )


def grounding_facts(facts: Facts, evaluation: Evaluation) -> Facts:
    """The fluent facts some derived occurrence was grounded in (what a timeline should show:
    the many fluents that explain nothing, e.g. far-apart pairs, are left out)."""
    keep = np.isin(facts.fact_id, evaluation.grounding.source)
    return Facts(
        types=facts.types,
        type=facts.type[keep],
        args=facts.args[keep],
        begin=facts.begin[keep],
        end=facts.end[keep],
        open_end=facts.open_end[keep],
        fact_id=facts.fact_id[keep],
    )
