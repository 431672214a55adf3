"""The one rule for what a command writes: never one of its inputs, never a stranger's file.

Every command that writes files states, before any work, what it will write (its
outputs) and what it reads (its inputs), and :func:`check_outputs` applies the rule:

- an output that is one of the inputs is refused, whatever the options: the same path,
  a symbolic link to it, or a hard link of it (the same device and inode);
- two outputs that are one file are refused;
- an output that exists and that the command did not make is refused unless the user
  said ``--force`` (``force=True``). What the command made is its own: a search's
  ``run.json`` beside its checkpoint, a report's files listed in its ``report.json``,
  a store it resumes. The caller says which outputs are its own (:class:`Output`).

Each refusal is one :class:`OutputError` naming the option, the path and what to do.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from totter.errors import InputError


class OutputError(InputError):
    """An output that would overwrite an input or a file the command did not make."""


@dataclass(frozen=True)
class Output:
    """A file a command will write.

    Attributes:
        option: How the user named it (``--gif``, ``--dir``...), for the message.
        path: The file.
        own: True when the file, if it exists, is the command's own (it made it: a
            checkpoint's run file, a resumed store), so it may be replaced without
            ``--force``.
    """

    option: str
    path: Path
    own: bool = False


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether two paths name one file: the same resolved path, or the same inode.

    Symbolic links are followed (``os.path.realpath``) and hard links compared by
    ``(st_dev, st_ino)``; a path that does not exist is one file with another only when
    both resolve to the same place.
    """
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        sa, sb = os.stat(a), os.stat(b)
    except (OSError, ValueError):
        return False
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def check_outputs(
    outputs: Iterable[Output | tuple[str, str | os.PathLike[str] | None]],
    inputs: Iterable[tuple[str, str | os.PathLike[str] | None]] = (),
    *,
    force: bool = False,
) -> None:
    """Apply the rule for outputs (see the module's docstring) before any work.

    Args:
        outputs: What the command writes: :class:`Output` items, or ``(option, path)``
            pairs (not the command's own); a ``None`` path (an option not given) is skipped.
        inputs: What it reads, as ``(option, path)`` pairs; ``None`` paths are skipped.
        force: The user's ``--force``: an existing file the command did not make may be
            replaced. An output that is an input is refused even then.

    Raises:
        OutputError: Naming the option, the path and the way out.
    """
    outs = [
        o if isinstance(o, Output) else Output(o[0], Path(o[1]))
        for o in outputs
        if (o.path if isinstance(o, Output) else o[1]) is not None
    ]
    ins = [(name, Path(p)) for name, p in inputs if p is not None]
    for out in outs:
        for name, path in ins:
            if same_file(out.path, path):
                raise OutputError(
                    f"{out.option} {out.path} is the {name} {path} this command reads: "
                    "writing it would destroy the input; write to another path"
                )
    for i, first in enumerate(outs):
        for second in outs[i + 1 :]:
            if same_file(first.path, second.path):
                raise OutputError(
                    f"{first.option} {first.path} and {second.option} {second.path} are one "
                    "file; give each output a path of its own"
                )
    if force:
        return
    for out in outs:
        if out.own or not os.path.lexists(out.path):
            continue
        raise OutputError(
            f"{out.option} {out.path} exists and was not written by this command; "
            "add --force to replace it, or choose another path"
        )
