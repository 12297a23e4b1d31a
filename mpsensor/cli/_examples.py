"""``--example NAME``: the packaged input files named on the command line (layer 6, private).

- :func:`resolve_example`: ``--example NAME`` -> the packaged file; for a
  sweep, the bare spec name (``smoke`` for ``sweeps/smoke``) when it names
  one spec only, a did-you-mean otherwise;
- :func:`example_hint`: `` did you mean --example scenario2?`` for a missing
  input file named like an example.
"""

from __future__ import annotations

import argparse
import difflib
from pathlib import Path

from mpsensor._validation import fail

__all__ = ["WHAT", "example_hint", "example_key", "resolve_example"]

#: What an ``--example`` of each kind is, in messages.
WHAT = {"scenario": "scenario file", "sweep": "sweep spec file"}


def _known(kind: str) -> tuple[str, ...]:
    from mpsensor.examples import names

    try:
        return names(kind)
    except FileNotFoundError:  # a package built without its data
        return ()


def example_key(name: str, kind: str) -> str | None:
    """The example of ``kind`` that ``name`` means, or ``None``.

    ``name`` is a name of :func:`mpsensor.examples.names` (a trailing
    ``.toml`` accepted) or its last part when that is one example's only
    (``"smoke"`` -> ``"sweeps/smoke"``).

    Examples
    --------
    >>> example_key("smoke", "sweep"), example_key("scenario2.toml", "scenario")
    ('sweeps/smoke', 'scenario2')
    >>> example_key("nothing", "sweep") is None
    True
    """
    known = _known(kind)
    key = str(name).removesuffix(".toml")
    if key in known:
        return key
    bare = [n for n in known if n.rsplit("/", 1)[-1] == key]
    return bare[0] if len(bare) == 1 else None


def _unknown(name: str, kind: str) -> None:
    """Fail for an unknown ``--example``: the names, and the closest ones (by
    the whole name or by its last part)."""
    known = _known(kind)
    key = str(name).removesuffix(".toml")
    last = {n.rsplit("/", 1)[-1]: n for n in known}
    close = difflib.get_close_matches(key, known, n=3, cutoff=0.6)
    close += [last[b] for b in difflib.get_close_matches(key, list(last), n=3, cutoff=0.6)]
    close = list(dict.fromkeys(close))[:3]
    hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
    fail("--example", f"must be one of {', '.join(known) or 'none shipped'}{hint}", name)


def resolve_example(args: argparse.Namespace) -> None:
    """``--example NAME`` -> the input file (the packaged one); one of the two is required."""
    if not hasattr(args, "_example_input"):
        return
    dest, kind = args._example_input
    if args.example is not None:
        if getattr(args, dest) is not None:
            fail("--example", f"must not be given with a {WHAT[kind]}", args.example)
        from mpsensor.examples import path

        key = example_key(args.example, kind)
        if key is None:
            _unknown(args.example, kind)
        setattr(args, dest, str(path(key, flag="--example", kind=kind)))
    elif getattr(args, dest) is None:
        fail(dest, f"is required: a {WHAT[kind]} (TOML) or --example NAME")


def example_hint(args: argparse.Namespace, dest: str) -> str:
    """``"; did you mean --example NAME?"`` when the input ``dest`` is a missing
    file whose name (``scenario2``, ``smoke.toml``) is an example's, else ``""``."""
    value = getattr(args, dest, None)
    if getattr(args, "_example_input", (None,))[0] != dest or value is None:
        return ""
    p = Path(value)
    if p.exists() or p.is_symlink():
        return ""
    _, kind = args._example_input
    key = example_key(p.name, kind)
    if key is None:
        return ""
    shown = key.rsplit("/", 1)[-1] if example_key(key.rsplit("/", 1)[-1], kind) == key else key
    return f"; did you mean --example {shown}?"
