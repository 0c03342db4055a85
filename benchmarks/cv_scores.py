"""Table I's verdicts over segmented real objects, counted as the selection benchmarks count them:
AO, CO most people and CO at least one, over objects × pipeline seeds."""

from __future__ import annotations

from selection import score  # Table I's verdict, as booleans


def verdict(seg, label: int) -> dict[str, bool]:
    """Table I verdict of choosing part ``label`` on a segmented real object."""
    return score(seg.item.entry, list(seg.covers[[p.label for p in seg.parts].index(label)]))


def right(seg, label: int) -> bool:
    """Whether choosing part ``label`` counts: AO for an AO object, most people's part for a CO one."""
    return verdict(seg, label)["AO" if seg.item.entry["class"] == "AO" else "MP"]


def tally(segs, choices) -> dict[str, tuple[int, int]]:
    """(successes, trials) of AO, MP, ALO."""
    out = {"AO": [0, 0], "MP": [0, 0], "ALO": [0, 0]}
    for seg, label in zip(segs, choices):
        v = verdict(seg, label)
        if seg.item.entry["class"] == "AO":
            out["AO"][0] += v["AO"]
            out["AO"][1] += 1
        else:
            for key in ("MP", "ALO"):
                out[key][0] += v[key]
                out[key][1] += 1
    return {k: (a, b) for k, (a, b) in out.items()}


def pct(cell: tuple[int, int]) -> str:
    a, b = cell
    return f"{100 * a / max(b, 1):.0f} % ({a}/{b})"
