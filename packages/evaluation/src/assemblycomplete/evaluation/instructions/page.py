"""``instructions.html``: the steps in order with their parts, and the total parts list.

One self-contained page: inline CSS, no scripts, no external resources; the step images are
relative links (``steps/step_01.png``), so the folder can be moved, zipped or served as it is.
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape

from .colours import colour
from .parts import PartRow

_CSS = """
body { font-family: sans-serif; margin: 2em auto; max-width: 60em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.5em 0; } td, th { border: 1px solid #ccc; padding: 0.2em 0.6em; }
th { background: #f2f2f2; text-align: left; } td.n { text-align: right; }
.swatch { display: inline-block; width: 1em; height: 1em; border: 1px solid #555; vertical-align: middle;
  margin-right: 0.4em; }
.step { display: flex; gap: 1.5em; align-items: flex-start; page-break-inside: avoid; border-top: 1px solid #ddd;
  padding-top: 0.8em; margin-top: 0.8em; }
.step img { border: 1px solid #ddd; }
.meta { color: #666; font-size: 0.9em; }
"""


def _colour_cell(code: int) -> str:
    c = colour(code)
    return (f'<span class="swatch" style="background:{c.rgb}"></span>{escape(c.name.replace("_", " "))} '
            f'<span class="meta">({code})</span>')


def _table(rows: Sequence[PartRow], *, split: bool) -> str:
    head = "<tr><th>part</th><th>description</th><th>colour</th>" + (
        "<th>given</th><th>added</th><th>total</th>" if split else "<th>count</th>") + "</tr>"
    body = []
    for r in rows:
        nums = (f'<td class="n">{r.given}</td><td class="n">{r.added}</td><td class="n">{r.total}</td>' if split
                else f'<td class="n">{r.total}</td>')
        body.append(f"<tr><td>{escape(r.piece.part)}</td><td>{escape(r.piece.description)}</td>"
                    f"<td>{_colour_cell(r.piece.colour)}</td>{nums}</tr>")
    return "<table>" + head + "".join(body) + "</table>"


def instructions_html(*, title: str, renderer: str, total: Sequence[PartRow], start: tuple[str, Sequence[PartRow]] | None,
                      steps: Sequence[tuple[str, Sequence[PartRow]]], files: Sequence[str],
                      size: tuple[int, int] = (400, 400), taken_off: Sequence[str] = (),
                      put_back: Sequence[int] = (), lefts: Sequence[str] | None = None) -> str:
    """The page. ``start``: the starting picture and its parts (the given structure), or None;
    ``steps``: (image, parts added) per step; ``files``: the other outputs to link; ``size``:
    the pictures' width and height in pixels. ``taken_off``: a repaired model's bricks to take
    off the given structure first (one line each, where they are), listed before the start;
    ``put_back``: the steps (1-based) that put such bricks back on; ``lefts``: the inventory
    left after each step, as a line of text (None: no inventory)."""
    dims = f'width="{int(size[0])}" height="{int(size[1])}"'
    given = sum(r.given for r in total)
    added = sum(r.added for r in total)
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{escape(title)}: building instructions</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>{escape(title)}: building instructions</h1>",
        f'<p>{len(steps)} step{"s" if len(steps) != 1 else ""}; {added} part{"s" if added != 1 else ""} to add'
        + (f" to a given structure of {given}" if given else "") + f". Pictures: {escape(renderer)}. "
        + "Files: " + ", ".join(f'<a href="{escape(f)}">{escape(f)}</a>' for f in files) + ".</p>",
        "<h2>Parts</h2>",
        _table(total, split=True),
    ]
    if taken_off:
        out += ['<h2 id="take-off">First: take these bricks off</h2>',
                "<p>The given structure does not stand as it is. Take these bricks off it before the first "
                "step; the steps marked <em>put back</em> return them once what holds them is built.</p>",
                "<ul>" + "".join(f"<li>{escape(t)}</li>" for t in taken_off) + "</ul>"]
    if start is not None:
        image, rows = start
        out += ['<h2 id="start">Start: the given structure</h2>', '<div class="step">',
                f'<img src="{escape(image)}" {dims} alt="the given structure">',
                f"<div><p>{sum(r.total for r in rows)} parts already built.</p>{_table(rows, split=False)}</div></div>"]
    if steps:
        out.append("<h2>Steps</h2>")
    for k, (image, rows) in enumerate(steps, start=1):
        n = sum(r.total for r in rows)
        out += [f'<div class="step" id="step-{k}">', f'<img src="{escape(image)}" {dims} alt="step {k}">',
                f"<div><h3>Step {k} of {len(steps)}</h3><p>{'put back' if k in put_back else 'add'} "
                f"{n} part{'s' if n != 1 else ''}:</p>"
                f"{_table(rows, split=False)}"
                + ("" if lefts is None else f'<p class="meta">left in the inventory: {escape(lefts[k - 1])}</p>')
                + "</div></div>"]
    if not steps:
        out.append("<p>Nothing to add: the model is the given structure.</p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
