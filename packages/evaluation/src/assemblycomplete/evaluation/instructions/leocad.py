"""Render the steps of an LDraw model with LeoCAD, headless.

``leocad -i OUT.png -w W -h H -f FIRST -t LAST --fade-steps --highlight MODEL.ldr`` writes one
PNG per LDraw building step (``OUT01.png``, ``OUT02.png``, ...: the step number, at least two
digits; a single step is written to ``OUT.png`` itself), parts of earlier steps faded and the
step's new parts highlighted, all steps from the same camera. LeoCAD needs an X display and
OpenGL, so it runs under ``xvfb-run -a`` (a private virtual display; Mesa's software renderer
draws). Each run gets a fresh temporary home and runtime folder, so the user's LeoCAD settings
never change the pictures and LeoCAD never writes into the user's settings.

Debian/Ubuntu: ``apt-get install leocad xvfb xauth libgl1-mesa-dri``. LeoCAD brings its own
parts library for the standard bricks; ``library`` points it at an LDraw parts library
(``-l DIR``) for others.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from assemblycomplete.core.atomic import track_pending
from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.core.processes import guarded, track_group

__all__ = ["RenderError", "find_leocad", "leocad_available", "picture_has_content", "render_ldraw_steps"]

INSTALL_HINT = "install LeoCAD and a virtual display (Debian/Ubuntu: apt-get install leocad xvfb xauth libgl1-mesa-dri)"


class RenderError(AssemblyError):
    """A renderer that is missing or failed (``file``: the model being rendered)."""


def find_leocad() -> tuple[str, str] | None:
    """``(leocad, xvfb-run)`` paths where both are on ``PATH``, else None."""
    leocad, xvfb = shutil.which("leocad"), shutil.which("xvfb-run")
    return (leocad, xvfb) if leocad and xvfb else None


def leocad_available() -> bool:
    return find_leocad() is not None


def picture_has_content(path: str | os.PathLike, *, threshold: float = 0.1, fraction: float = 0.002) -> bool:
    """Whether the image at ``path`` shows something: more than ``fraction`` of its pixels differ
    from the background (its corner pixel) by more than ``threshold`` in some channel (0-1). A
    file that is not a readable image is False."""
    import matplotlib.image as mpimg
    import numpy as np

    try:
        img = np.asarray(mpimg.imread(path), dtype=float)
    except (OSError, ValueError, SyntaxError):
        return False
    if img.ndim != 3 or img.shape[0] == 0 or img.shape[1] == 0:
        return False
    rgb = img[..., :3] / (255.0 if img.max() > 1.5 else 1.0)
    diff = np.abs(rgb - rgb[0, 0]).max(axis=2)
    return bool((diff > threshold).mean() > fraction)


def _collect(folder: Path, stem: str, first: int, last: int) -> dict[int, Path]:
    """The step images LeoCAD wrote for steps ``first..last`` (by step number)."""
    if first == last:
        single = folder / f"{stem}.png"
        return {first: single} if single.is_file() else {}
    pat = re.compile(re.escape(stem) + r"([0-9]+)\.png")
    found = {}
    for p in folder.iterdir():
        m = pat.fullmatch(p.name)
        if m and first <= int(m.group(1)) <= last:
            found[int(m.group(1))] = p
    return found


def render_ldraw_steps(model: str | os.PathLike, targets: Sequence[str | os.PathLike], *, first: int = 1,
                       size: tuple[int, int] = (400, 400), fade: bool = True, highlight: bool = True,
                       library: str | os.PathLike | None = None, timeout: float | None = None,
                       on_image: Callable[[int], None] | None = None) -> None:
    """Render LDraw steps ``first .. first + len(targets) - 1`` of ``model`` to ``targets`` (PNG).

    ``fade``/``highlight``: earlier steps faded, each step's new parts highlighted.
    ``timeout``: seconds for the whole run (default 60 + 2 per step). ``on_image(n)``: called
    as images appear (``n`` written so far), for a progress bar. Raises :class:`RenderError`
    naming ``model`` when LeoCAD or xvfb-run is missing, fails, times out or leaves an image
    missing or empty.
    """
    tools = find_leocad()
    if tools is None:
        raise RenderError(f"LeoCAD rendering needs leocad and xvfb-run on PATH: {INSTALL_HINT}", file=str(model))
    if not targets:
        return
    last = first + len(targets) - 1
    timeout = 60.0 + 2.0 * len(targets) if timeout is None else timeout
    with tempfile.TemporaryDirectory(prefix="assemblycomplete-leocad-") as tmp:
        tmpdir = Path(tmp)
        track_pending(tmpdir)  # a command stopped by a signal removes it
        try:
            out = tmpdir / "out"
            out.mkdir()
            cmd = [tools[1], "-a", "-s", "-screen 0 1280x1024x24", tools[0], "-i", str(out / "step.png"),
                   "-w", str(int(size[0])), "-h", str(int(size[1])), "-f", str(first), "-t", str(last),
                   "--fade-steps" if fade else "--no-fade-steps", "--highlight" if highlight else "--no-highlight"]
            if library is not None:
                cmd += ["-l", str(library)]
            cmd.append(str(Path(model).resolve()))

            def count() -> int:
                return len(_collect(out, "step", first, last))

            code, said = _run(cmd, tmpdir, timeout, model, f"steps {first}-{last}", count, on_image)
            found = _collect(out, "step", first, last)
            detail = f"; LeoCAD said: {said}" if said else ""
            if code != 0:
                raise RenderError(f"LeoCAD exited with status {code}{detail}", file=str(model))
            missing = [s for s in range(first, last + 1) if s not in found or found[s].stat().st_size == 0]
            if missing:
                raise RenderError(f"LeoCAD wrote no image for step(s) {', '.join(map(str, missing[:10]))}{detail}",
                                  file=str(model))
            blank = [s for s in range(first, last + 1) if not picture_has_content(found[s])]
            if blank:  # e.g. no working OpenGL under the virtual display
                raise RenderError(f"LeoCAD drew a blank or unreadable picture for step(s) "
                                  f"{', '.join(map(str, blank[:10]))} (is Mesa's OpenGL, libgl1-mesa-dri, "
                                  f"installed?){detail}", file=str(model))
            for step, target in zip(range(first, last + 1), targets):
                shutil.move(str(found[step]), os.fspath(target))
        finally:
            track_pending(tmpdir, False)
    if on_image is not None:
        on_image(len(targets))


def _run(cmd: list[str], tmpdir: Path, timeout: float, model, what: str, count: Callable[[], int],
         on_image: Callable[[int], None] | None) -> tuple[int, str]:
    """Run ``cmd`` in a session of its own with a private home in ``tmpdir``, at most ``timeout``
    seconds (then its whole process group is killed: xvfb-run, its X server, LeoCAD); returns the
    exit status and the last lines it printed. ``count()``: pictures written so far."""
    home = tmpdir / "home"
    home.mkdir(mode=0o700)
    env = dict(os.environ, HOME=str(home), TMPDIR=str(tmpdir), XDG_CONFIG_HOME=str(home / ".config"), XDG_CACHE_HOME=str(home / ".cache"),
               XDG_DATA_HOME=str(home / ".local"), XDG_RUNTIME_DIR=str(home))
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    log = tmpdir / "leocad.log"
    with open(log, "wb") as fh:
        try:
            # the guard kills the session's group (xvfb-run, its X server, LeoCAD) when we end, SIGKILL included
            proc = subprocess.Popen(guarded(cmd, tmpdir), stdin=subprocess.DEVNULL, stdout=fh,
                                    stderr=subprocess.STDOUT, env=env, cwd=tmpdir, start_new_session=True)
        except OSError as exc:
            raise RenderError(f"cannot start LeoCAD: {exc}", file=str(model)) from None
        track_group(proc.pid)  # a command stopped by a signal kills the whole group
        start, seen = time.monotonic(), 0
        try:
            while proc.poll() is None:
                if time.monotonic() - start > timeout:
                    raise RenderError(f"LeoCAD did not finish within {timeout:g} s rendering {what}", file=str(model))
                if on_image is not None and (n := count()) != seen:
                    seen = n
                    on_image(n)
                time.sleep(0.1)
        finally:
            if proc.poll() is None:  # timed out or interrupted: the guard kills LeoCAD's group
                proc.terminate()
                try:
                    proc.wait(5)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
            track_group(proc.pid, False)
    lines = [ln for ln in log.read_text(errors="replace").splitlines()
             if ln.strip() and not ln.startswith(("Saved '", "QStandardPaths:"))]
    return proc.returncode, " | ".join(lines[-5:])
