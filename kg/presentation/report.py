"""Plain-text answers for people: the demo's report, in the style of the paper's examples."""

from __future__ import annotations

from collections.abc import Iterable

import pyoxigraph as ox

from kg.base.vocab import DATA_BASE, PREFIXES, qname

__all__ = ["interactions", "may_enter", "name", "seconds"]

_SHORT = {**PREFIXES, "data": DATA_BASE}


def _value(term: object) -> str | None:
    if term is None:
        return None
    return term.value if isinstance(term, ox.NamedNode | ox.Literal | ox.BlankNode) else str(term)


def name(term: object) -> str:
    """The short readable form of a term: an entity's name within its episode, a qname for
    ontology terms, the lexical form of a literal."""
    text = _value(term)
    if text is None:
        return "-"
    if text.startswith(DATA_BASE):
        return text[len(DATA_BASE) :].split("/", 1)[-1]
    return qname(text, _SHORT) or text


def _episode(term: object) -> str:
    text = _value(term) or ""
    return text[len(DATA_BASE) :].split("/", 1)[0] if text.startswith(DATA_BASE) else ""


def seconds(term: object) -> str:
    text = _value(term)
    return "…" if text is None else f"{float(text):.2f}"


def interactions(rows: Iterable[dict]) -> list[str]:
    """Group ``queries/interactions.rq`` rows into one block per occurrence with its grounding."""
    blocks: dict[str, dict] = {}
    for r in rows:
        key = _value(r["interaction"])
        block = blocks.setdefault(key, {"row": r, "grounds": []})
        if r.get("groundedIn") is not None:
            block["grounds"].append(r)
    lines = []
    # One episode after the other (the IRI starts with the episode), each in time order.
    ordered = sorted(
        blocks.values(),
        key=lambda blk: (_episode(blk["row"]["interaction"]), float(_value(blk["row"]["begin"]))),
    )
    episode = None
    for block in ordered:
        r = block["row"]
        if _episode(r["interaction"]) != episode:
            episode = _episode(r["interaction"])
            lines.append(f"  episode {episode}:")
        roles = [
            f"{role} {name(r[role])}"
            for role in ("agent", "patient", "recipient", "place")
            if r.get(role) is not None
        ]
        lines.append(
            f"  [{seconds(r['begin'])} s, {seconds(r['end'])} s)  {name(r['type'])}  "
            + "  ".join(roles)
        )
        for g in block["grounds"]:
            args = ", ".join(
                name(g[a]) for a in ("groundSubject", "groundObject") if g.get(a) is not None
            )
            lines.append(
                f"      ← {name(g['groundType'])}{f'({args})' if args else ''} "
                f"[{seconds(g['groundBegin'])}, {seconds(g['groundEnd'])})"
            )
    return lines


def may_enter(time_s: float, rows: list[dict]) -> list[str]:
    """The answer of ``queries/may_enter.rq`` at one time, with its reason."""
    if not rows:
        return [f"  t = {time_s:g} s: no permission is defined for that structure and time"]
    first = rows[0]
    verdict = "yes" if _value(first["permitted"]) == "true" else "NO"
    return [f"  t = {time_s:g} s: {verdict} ({_value(first['kind'])}): {_value(first['reason'])}"]
