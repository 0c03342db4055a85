"""Table I's verdicts over segmented real objects, counted as the selection benchmarks count them:
AO, CO most people and CO at least one, over objects × pipeline seeds."""

from __future__ import annotations

import numpy as np
from selection import score  # Table I's verdict, as booleans


def covers_of(seg, label: int) -> tuple[str, ...]:
    """The labelled parts that choosing part ``label`` of a segmented real object takes in."""
    return seg.covers[[p.label for p in seg.parts].index(label)]


def verdict(seg, label: int) -> dict[str, bool]:
    """Table I verdict of choosing part ``label`` on a segmented real object."""
    return score(seg.item.entry, list(covers_of(seg, label)))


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


def best_part(seg) -> int:
    """The label of the part with the most votes: the oracle's choice."""
    return seg.parts[int(np.argmax(seg.votes))].label


def covered(seg, label: int) -> str:
    """What choosing part ``label`` of a segmented real object takes in: its labelled parts, or none."""
    names = covers_of(seg, label)
    return " + ".join(names) if names else "no labelled part"


def wrong_choice_lines(segs, choices_by_scheme: dict[str, list[int]]) -> list[str]:
    """A table of the objects some scheme gets wrong on some seed: per scheme, the seeds wrong and
    what the wrong choice took in (first such seed), and the seeds on which some part would be right."""
    names = sorted({s.item.name for s in segs})
    rows = []
    for name in names:
        members = [k for k, s in enumerate(segs) if s.item.name == name]
        cells = []
        for choices in choices_by_scheme.values():
            wrong = [k for k in members if not right(segs[k], choices[k])]
            cells.append(f"{len(wrong)}: {covered(segs[wrong[0]], choices[wrong[0]])}" if wrong else "")
        if any(cells):
            possible = sum(right(segs[k], best_part(segs[k])) for k in members)
            family = segs[members[0]].item.family
            rows.append(f"| {name} | {family} | " + " | ".join(cells) + f" | {possible}/{len(members)} |")
    return [
        "",
        "Objects chosen wrongly (seeds wrong of the object's seeds: what the wrong choice takes in, on the "
        "first such seed), and the seeds on which some part of the segmentation would be right:",
        "",
        "| object | family | " + " | ".join(choices_by_scheme) + " | a right part exists |",
        "|---|---|" + "---|" * len(choices_by_scheme) + "---:|",
        *rows,
    ]
