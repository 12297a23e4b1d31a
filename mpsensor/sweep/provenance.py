r"""Where a sweep's record comes from: the package version, the git commit,
the numerical libraries' versions and the spec's hash.

Every record of :func:`mpsensor.sweep.run_sweep` carries them
(:class:`~mpsensor.sweep.records.GameRecord` fields ``mpsensor_version``,
``commit``, ``dirty``, ``versions`` and ``spec_hash``), so that a record can
be replayed at the code that wrote it (``mpsensor replay``).  The commit is
looked up once per process (``git rev-parse HEAD`` and ``git status
--porcelain --untracked-files=no`` in the package's checkout, each with a
timeout) and cached; outside a git checkout (an installed wheel) it is
None.
"""

from __future__ import annotations

import functools
import hashlib
import json
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = [
    "DIST_VERSIONS",
    "PROVENANCE_FIELDS",
    "git_output",
    "git_state",
    "provenance",
    "spec_hash",
    "versions",
]

#: The distributions whose versions a record carries (its ``versions`` dict).
DIST_VERSIONS = ("mpsensor", "casadi", "shapely", "numpy", "scipy")

#: The record fields that say where a record comes from, not what the game
#: did: ``mpsensor replay`` does not compare them.
PROVENANCE_FIELDS = ("versions", "mpsensor_version", "commit", "dirty", "spec_hash")

_GIT_TIMEOUT = 5.0  # s, per git call


def versions() -> dict[str, str | None]:
    """Distribution name -> installed version (None if not installed), :data:`DIST_VERSIONS`."""
    out: dict[str, str | None] = {}
    for dist in DIST_VERSIONS:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def git_output(root: Path, *args: str, timeout: float = _GIT_TIMEOUT) -> str | None:
    """The stripped output of ``git -C root args``, None on any failure.

    Parameters
    ----------
    root : Path
        The folder git runs in.
    *args : str
        git's arguments (no shell: each is one argument).
    timeout : float
        Seconds before the call is abandoned (None is returned).

    Returns
    -------
    str or None
    """
    try:
        done = subprocess.run(
            ["git", "-C", str(root), *args],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def git_state() -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the checkout the package is imported from.

    Returns
    -------
    commit : str or None
        The 40 hex digits of ``HEAD``; None when the package does not sit
        at the top of a git work tree (an installed wheel), git is missing
        or times out.
    dirty : bool or None
        Whether tracked files differ from ``HEAD`` (untracked files are not
        counted); None with ``commit``.
    """
    root = Path(__file__).resolve().parent.parent.parent
    top = git_output(root, "rev-parse", "--show-toplevel")
    if top is None or Path(top).resolve() != root:
        return None, None
    commit = git_output(root, "rev-parse", "HEAD")
    if commit is None:
        return None, None
    status = git_output(root, "status", "--porcelain", "--untracked-files=no")
    return commit, None if status is None else bool(status)


def spec_hash(spec: Any) -> str:
    """16 hex digits of the SHA-256 of a spec's canonical JSON.

    Parameters
    ----------
    spec : SweepSpec
        Its fields (as normalised by the spec) as JSON with sorted keys and
        no spaces; ``motion_options`` left out at its default (the models'
        defaults), so that a spec's hash is the one it had before the key
        existed.

    Returns
    -------
    str
    """
    import dataclasses

    from mpsensor.io import to_jsonable

    body = {f.name: getattr(spec, f.name) for f in dataclasses.fields(spec) if f.init}
    if body.get("motion_options") == ((),):
        del body["motion_options"]
    text = json.dumps(to_jsonable(body), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def provenance() -> dict[str, Any]:
    """The provenance fields of a record written by this process (``spec_hash`` None).

    Returns
    -------
    dict
        ``versions`` (:func:`versions`), ``mpsensor_version``
        (``mpsensor.__version__``), ``commit``,
        ``dirty`` (:func:`git_state`), ``spec_hash`` (None: the sweep sets it).
    """
    from mpsensor import __version__

    commit, dirty = git_state()
    return {
        "versions": versions(),
        "mpsensor_version": __version__,
        "commit": commit,
        "dirty": dirty,
        "spec_hash": None,
    }
