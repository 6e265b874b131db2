"""The output folder of a run: staged, committed atomically, never silently replaced.

A run writes everything into a hidden staging folder next to its output folder and renames
it into place when complete (:class:`StagedDir`), so an interrupted or failed run leaves no
partial result that looks real. The rename is the commit: of two runs committing to one
folder, exactly one wins and the other gets :class:`OutputDirError`. An existing run folder
is replaced only with ``overwrite=True``, and only if it holds nothing but what a run writes
(:func:`run_files`): a file of the user's in it is never deleted. What a killed run left
next to its folder (hidden folders named with its process id) is removed by the next run
into that parent folder (:func:`remove_stale`).

The default folder of a run is fresh: ``runs/SCENARIO/CONTROLLER/<timestamp>``
(:func:`default_out_dir`), with a suffix ``-2``, ``-3``, ... if that name is taken, and a
symbolic link ``latest`` next to it pointing at the newest one (:func:`update_latest`).

The writers: :func:`write_json` (``metrics.json``, ``summary.json``),
:func:`write_scenario` (``scenario.yaml``), :func:`write_replay` (``replay.html``),
:func:`write_side_by_side` (the ``replay.html`` of both controllers: their replays in two
panes).
"""

from __future__ import annotations

import errno
import html
import json
import logging
import os
import re
import shutil
import stat
import tempfile
import time
from pathlib import Path
from typing import Self

from pydrake.common.yaml import yaml_dump_typed

from drake_qmpc.errors import QmpcError
from drake_qmpc.run.plot_files import ESTIMATION_PLOT, PLOT_FILES
from drake_qmpc.scenario import CONTROLLERS, Scenario

__all__ = [
    "LATEST",
    "RUN_MARKERS",
    "RUN_SUBFOLDERS",
    "OutputDirError",
    "StagedDir",
    "default_out_dir",
    "run_files",
    "update_latest",
    "write_json",
    "write_replay",
    "write_scenario",
    "write_side_by_side",
]

#: Files that mark a folder as the output of a run.
RUN_MARKERS = ("metrics.json", "summary.json")
#: The subfolders of a run of several controllers: one per controller, each holding what
#: a run of one writes (:func:`run_files`).
RUN_SUBFOLDERS = frozenset(CONTROLLERS)
#: A hidden folder or link a run makes next to its output folder, named with its process
#: id: the staging folder, the earlier run moved aside while replacing it, the new link.
_OWN_HIDDEN = re.compile(r"^\.(?P<name>.+)\.(?P<kind>partial|old)-(?P<pid>\d+)-[a-z0-9_]+$"
                         r"|^\.latest-(?P<link_pid>\d+)-\d+$")
#: A staging folder of a qmpc of before, without its process id.
_OLD_PARTIAL = re.compile(r"^\..+\.partial-[a-z0-9_]+$")
#: Name of the link to the newest run in a default output folder's parent.
LATEST = "latest"
# Errors of rename(2) when the target is a non-empty folder (another run's).
_TAKEN = (errno.EEXIST, errno.ENOTEMPTY)
_log = logging.getLogger("drake_qmpc")


class OutputDirError(QmpcError):
    """The output folder cannot be created or written, or holds something else."""


def default_out_dir(label: str, choice: str, *, root: str | Path = "runs") -> Path:
    """``runs/<label>/<choice>/<timestamp>``, relative to the working folder.

    The timestamp is the local time (``20261215-153012``); :class:`StagedDir` with
    ``unique=True`` adds a suffix if that folder exists when the run commits.
    """
    return Path(root) / label / choice / time.strftime("%Y%m%d-%H%M%S")


def _suffixed(path: Path, k: int) -> Path:
    return path if k == 1 else path.with_name(f"{path.name}-{k}")


class StagedDir:
    """A folder built under a hidden temporary name and renamed into place when complete.

    Opening it checks that ``final`` can be written (creating missing parents), removes
    what killed runs left in its parent (:func:`remove_stale`) and creates the staging
    folder next to it (``.<name>.partial-<pid>-*``), so an unwritable output fails before
    any work is done.
    :meth:`commit` renames the staged folder to ``final``; leaving the ``with`` block
    without committing deletes the staged folder and any parents this created.

    Args:
        final: the output folder.
        overwrite: replace ``final`` if it holds an earlier run, and nothing else (a
            file a run does not write is refused, with or without it). Without it, an existing
            run folder is refused on opening, and a folder another run committed meanwhile
            is refused on :meth:`commit`; an empty folder is taken (nothing is replaced).
        unique: ``final`` is a name to start from: if taken, commit to ``final-2``,
            ``final-3``, ... instead (a fresh default folder); ``overwrite`` is ignored.
        option: how messages name the folder (``"--out"``).

    Raises:
        OutputDirError: ``final`` is not a folder, is a symbolic link, holds an earlier run
            (without ``overwrite``) or files a run does not write, is a non-empty folder
            that does not hold a run, or cannot be created or written.
    """

    def __init__(
        self,
        final: str | Path,
        *,
        overwrite: bool = False,
        unique: bool = False,
        option: str = "--out",
    ):
        self.final = Path(final)  # as given, for messages; the committed name after commit
        self._final = Path(os.path.abspath(final))  # "." and ".." resolved
        self.path: Path | None = None
        self._overwrite = bool(overwrite) and not unique
        self._unique = bool(unique)
        self._option = option
        self._created: list[Path] = []

    def _what(self, path: Path | None = None) -> str:
        return f"{self._option} {path or self.final}"

    def __enter__(self) -> Self:
        final = self._final
        try:
            if not self._unique:
                self._check_target(final)
            missing = []
            parent = final.parent
            while not parent.exists():
                missing.append(parent)
                parent = parent.parent
            for folder in reversed(missing):
                folder.mkdir()
                self._created.append(folder)
            if not missing:
                remove_stale(final.parent)
            self.path = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-{os.getpid()}-",
                                              dir=final.parent))
        except OSError as err:
            self._remove_created()
            raise OutputDirError(f"cannot write {self._what()}: {err.strerror or err}") from err
        except OutputDirError:
            self._remove_created()
            raise
        return self

    def _check_target(self, final: Path) -> None:
        shown = self._what()
        if final.is_symlink():
            raise OutputDirError(f"{shown} is a symbolic link; give the folder itself")
        if not final.exists():
            return
        if not final.is_dir():
            raise OutputDirError(f"{shown} exists and is not a folder")
        entries = [p.name for p in final.iterdir()]
        if entries and not any(m in entries for m in RUN_MARKERS):
            raise OutputDirError(
                f"{shown} is a non-empty folder that does not hold a qmpc run; "
                "refusing to replace it"
            )
        self._check_foreign(final)
        if entries and not self._overwrite:
            raise OutputDirError(f"{shown} holds an earlier run; pass --overwrite to replace it")
        if not os.access(final, os.W_OK | os.X_OK):
            raise OutputDirError(f"{shown} is not writable")

    def _check_foreign(self, final: Path) -> None:
        """Refuse a run folder holding what a run does not write (a user's notes): replacing
        the run would delete it."""
        foreign = foreign_entry(final)
        if foreign is not None:
            raise OutputDirError(
                f"{self._what()} holds {foreign.relative_to(final)}, which a run does not "
                "write; move it away first (--overwrite replaces a run's own files only)")

    def commit(self) -> Path:
        """Rename the staged folder to ``final`` (see the class's ``overwrite``, ``unique``).

        Returns:
            The committed folder (``final``, or its suffixed name with ``unique``).

        Raises:
            OutputDirError: ``final`` was taken meanwhile (without ``overwrite``), or cannot
                be written; the staged folder is then removed on leaving the ``with`` block.
        """
        assert self.path is not None, "commit() outside the with block, or twice"
        os.chmod(self.path, 0o777 & ~_umask())  # mkdtemp makes it 0700
        try:
            if self._unique:
                committed = self._commit_unique()
            elif self._overwrite:
                committed = self._commit_replacing()
            else:
                committed = self._commit_new()
        except OSError as err:
            raise OutputDirError(f"cannot write {self._what()}: {err.strerror or err}") from err
        self.path = None
        self._created = []
        self.final = Path(self.final).with_name(committed.name) if self._unique else self.final
        return self.final

    def _commit_new(self) -> Path:
        try:
            # rename(2) is atomic and fails on a non-empty folder: of two runs, one wins.
            os.rename(self.path, self._final)
        except OSError as err:
            if err.errno in _TAKEN:
                raise OutputDirError(
                    f"{self._what()} was written by another run meanwhile; this run's "
                    "result was discarded (pass --overwrite to replace the other)"
                ) from err
            raise
        return self._final

    def _commit_unique(self) -> Path:
        for k in range(1, 1000):
            target = _suffixed(self._final, k)
            if target.exists() or target.is_symlink():
                continue
            try:
                os.rename(self.path, target)
            except OSError as err:
                if err.errno in _TAKEN:
                    continue  # taken between the check and the rename
                raise
            return target
        raise OutputDirError(f"{self._what()}: no free name among 999 suffixes")

    def _commit_replacing(self) -> Path:
        final = self._final
        self._check_foreign(final)  # (a file added while this run ran)
        for _ in range(100):  # each round loses only to a run committing at the same time
            aside = Path(tempfile.mkdtemp(prefix=f".{final.name}.old-{os.getpid()}-",
                                          dir=final.parent))
            try:
                try:
                    os.rename(final, aside / final.name)
                    moved = True
                except FileNotFoundError:
                    moved = False
                try:
                    os.rename(self.path, final)
                    return final
                except OSError as err:
                    if moved and not final.exists():
                        try:
                            os.rename(aside / final.name, final)  # put the earlier run back
                        except OSError as back:
                            # Another run committed meanwhile: it replaces the earlier one.
                            if back.errno not in _TAKEN:
                                raise
                    if err.errno not in _TAKEN:
                        raise
            finally:
                shutil.rmtree(aside, ignore_errors=True)
        raise OutputDirError(f"cannot write {self._what()}: other runs keep replacing it")

    def __exit__(self, *exc) -> None:
        if self.path is not None:
            shutil.rmtree(self.path, ignore_errors=True)
            self.path = None
            self._remove_created()

    def _remove_created(self) -> None:
        for folder in reversed(self._created):
            try:
                folder.rmdir()
            except OSError:
                break
        self._created = []


def run_files() -> frozenset[str]:
    """The files a run writes into its folder (and, with several controllers, into each
    of :data:`RUN_SUBFOLDERS`): ``overwrite`` replaces a folder that holds nothing else."""
    return frozenset({*RUN_MARKERS, "log.npz", "scenario.yaml", "replay.html", ESTIMATION_PLOT,
                      *PLOT_FILES.values()})


def foreign_entry(folder: Path) -> Path | None:
    """The first file or folder in a run folder that a run does not write
    (:func:`run_files`, in :data:`RUN_SUBFOLDERS`), or None (also if it is gone: another
    run is replacing it)."""
    known = run_files()

    def not_a_run_file(entry: Path) -> bool:
        try:
            return entry.name not in known or not stat.S_ISREG(entry.lstat().st_mode)
        except FileNotFoundError:
            return False  # gone meanwhile: another run is replacing the folder

    try:
        for entry in sorted(Path(folder).iterdir()):
            if entry.name in RUN_SUBFOLDERS and entry.is_dir() and not entry.is_symlink():
                inner = [p for p in sorted(entry.iterdir()) if not_a_run_file(p)]
                if inner:
                    return inner[0]
            elif not_a_run_file(entry):
                return entry
    except FileNotFoundError:
        pass
    return None


def remove_stale(folder: Path) -> list[Path]:
    """Remove what killed runs left in ``folder`` (a run folder's parent): their hidden
    staging folders, earlier runs moved aside (put back if the run replacing them had not
    committed), temporary links. Such a thing is stale if the process its name records is
    gone, or started after it was last changed (its process id reused). A staging folder
    of a qmpc of before (no process id) is reported, not removed.

    Returns:
        What was removed (each also logged as a warning).
    """
    removed = []
    for entry in sorted(Path(folder).glob(".*")):
        match = _OWN_HIDDEN.match(entry.name)
        if match is None:
            if _OLD_PARTIAL.match(entry.name) and entry.is_dir():
                _log.warning("%s: left by an interrupted run of an earlier qmpc; remove it",
                             entry)
            continue
        pid = int(match["pid"] or match["link_pid"])
        try:
            changed = entry.lstat().st_mtime
        except FileNotFoundError:
            continue  # removed meanwhile (by its run)
        if not _process_gone(pid, since=changed):
            continue
        if match["kind"] == "old" and (entry / match["name"]).is_dir() \
                and not (entry.parent / match["name"]).exists():
            os.rename(entry / match["name"], entry.parent / match["name"])
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
        _log.warning("removed %s (left by a run that was killed: process %d)", entry, pid)
        removed.append(entry)
    return removed


def _process_gone(pid: int, *, since: float) -> bool:
    """Whether process ``pid`` no longer runs, or started after ``since`` (a time.time())
    and so reuses the id of the one that ran then (Linux's /proc; elsewhere: the first)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        pass  # another user's process: it runs
    started = _process_start(pid)
    return started is not None and started > since + 2.0  # /proc's times: to a second


def _process_start(pid: int) -> float | None:
    """When process ``pid`` started (time.time()), from Linux's /proc; None elsewhere."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        boot = next(float(line.split()[1]) for line in Path("/proc/stat").read_text()
                    .splitlines() if line.startswith("btime "))
        return boot + float(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, StopIteration, IndexError, ValueError):
        return None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_latest(folder: Path) -> None:
    """Raise OutputDirError if ``folder/latest`` exists and is not a symbolic link."""
    link = Path(folder) / LATEST
    if (link.exists() or link.is_symlink()) and not link.is_symlink():
        raise OutputDirError(f"{link} exists and is not a symbolic link; move it away")


def update_latest(run_dir: Path) -> Path:
    """Point ``latest`` next to ``run_dir`` at it, atomically (a new link renamed over it).

    Returns:
        The link.

    Raises:
        OutputDirError: ``latest`` is a folder or file, not a link.
    """
    run_dir = Path(run_dir)
    link = run_dir.parent / LATEST
    check_latest(run_dir.parent)
    tmp = run_dir.parent / f".{LATEST}-{os.getpid()}-{time.monotonic_ns()}"
    try:
        os.symlink(run_dir.name, tmp, target_is_directory=True)
        os.replace(tmp, link)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise OutputDirError(f"cannot update {link}: {err.strerror or err}") from err
    return link


def write_json(path: Path, content: dict) -> None:
    """Write ``content`` as indented JSON (NaN refused: the metrics are plain numbers)."""
    Path(path).write_text(json.dumps(content, indent=2, allow_nan=False) + "\n")


def write_scenario(path: Path, scenario: Scenario) -> None:
    """Write the scenario as run (``scenario.yaml``), loadable by ``load_scenario``."""
    Path(path).write_text(yaml_dump_typed(scenario))


def write_replay(path: Path, html: str) -> None:
    """Write a Meshcat recording (``Meshcat.StaticHtml()``) as ``replay.html``."""
    Path(path).write_text(html)


def write_side_by_side(path: Path, panes: dict[str, str], *, title: str = "") -> None:
    """Write a page showing several replays side by side, one pane (an iframe) each.

    Each pane is a separate Meshcat scene with its own camera and time controls; both
    replays start playing when the page is opened.

    Args:
        path: the page to write (``replay.html`` of a run of both controllers).
        panes: pane label -> the replay's path relative to ``path``'s folder
            (``{"proposed": "proposed/replay.html", ...}``).
        title: the page's title.
    """
    e = html.escape
    cells = "\n".join(
        f'<div class="pane"><div class="label">{e(label)}</div>'
        f'<iframe src="{e(src)}" title="{e(label)}"></iframe></div>'
        for label, src in panes.items()
    )
    Path(path).write_text(f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{e(title or " vs ".join(panes))}</title>
<style>
html, body {{ margin: 0; height: 100%; font-family: sans-serif; }}
body {{ display: flex; }}
.pane {{ flex: 1; display: flex; flex-direction: column; border-left: 1px solid #ccc; }}
.label {{ padding: 4px 8px; background: #eee; font-weight: bold; }}
iframe {{ flex: 1; border: 0; width: 100%; }}
</style>
</head>
<body>
{cells}
</body>
</html>
""")
