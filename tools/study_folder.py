"""The output folder of a finished study, as the tools read it: refused in one line if it is not.

``tools/make_findings.py`` and ``tools/compare_realism.py`` read the JSON of
``fosmc reproduce`` and ``fosmc realism`` folders. A folder that is missing,
empty or foreign, a file that is missing, not UTF-8, truncated or not a JSON
object, the ``MANIFEST.json`` of another command, a ``--quick`` run, or JSON
that lacks a part the tool reads, is each one line on stderr, naming the
folder or the file, and exit status 2 (:class:`Refused`), never a traceback.
"""

from __future__ import annotations

import contextlib
import json
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path


class Refused(SystemExit):
    """One line ``<tool>: <message>`` on stderr, and exit status 2."""

    def __init__(self, tool: str, message: str) -> None:
        print(f"{tool}: {message}", file=sys.stderr)
        super().__init__(2)


def read_json(folder: Path, name: str, tool: str) -> dict:
    """The JSON object in ``folder / name``; :class:`Refused` if there is none.

    Parameters
    ----------
    folder : Path
        A study's output folder.
    name : str
        A file of it, e.g. ``"realism.json"``.
    tool : str
        The tool, as the message names it.

    Returns
    -------
    dict
    """
    path = folder / name
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise Refused(tool, f"{folder} is not the folder of a finished study: no {name}") from None
    except OSError as exc:
        raise Refused(tool, f"{path}: cannot read it ({exc.strerror or exc})") from None
    except (ValueError, RecursionError) as exc:  # not UTF-8, not JSON (truncated, say)
        raise Refused(tool, f"{path} is not the JSON a finished study writes ({exc})") from None
    if not isinstance(data, dict):
        raise Refused(tool, f"{path} holds a JSON {type(data).__name__}, not the object a "
                            "study writes")  # fmt: skip
    return data


def check_folder(folder: Path, command: str, needs: Mapping[str, tuple[str, ...]],
                 tool: str) -> dict[str, dict]:  # fmt: skip
    """The files ``needs`` of a finished full ``fosmc <command>``'s folder, or :class:`Refused`.

    Parameters
    ----------
    folder : Path
        The folder.
    command : {"reproduce", "realism"}
        The command that should have written it.
    needs : mapping
        File name -> the keys it must hold at its top.
    tool : str
        The tool, as the message names it.

    Returns
    -------
    dict
        File name -> its JSON.
    """
    if not folder.is_dir():
        raise Refused(tool, f"{folder}: no such folder" if not folder.exists() else
                      f"{folder} is a file, not the output folder of fosmc {command}")  # fmt: skip
    out = {}
    for name, keys in needs.items():
        data = read_json(folder, name, tool)
        missing = [k for k in keys if k not in data]
        if missing:
            raise Refused(tool, f"{folder / name} is not what fosmc {command} writes: no "
                                f"{', '.join(missing)}")  # fmt: skip
        # a MANIFEST.json written before the signature names no command
        if name == "MANIFEST.json" and data.get("command", command) != command:
            raise Refused(tool, f"{folder} is the folder of fosmc {data['command']}, not of "
                                f"fosmc {command}")  # fmt: skip
        if data.get("quick"):
            raise Refused(tool, f"{folder} is a --quick run; compare or publish full ones")
        out[name] = data
    return out


@contextlib.contextmanager
def made_from(folder: Path, command: str, tool: str) -> Iterator[None]:
    """Turn a fault of ``folder``'s JSON met inside the block into one line naming it.

    Parameters
    ----------
    folder : Path
        The folder whose JSON the block reads.
    command : str
        The command that wrote it.
    tool : str
        The tool, as the message names it.
    """
    try:
        yield
    except (KeyError, IndexError, TypeError, AttributeError, ValueError, StopIteration) as exc:
        raise Refused(tool, f"{folder} does not hold what a full fosmc {command} of this fosmc "
                            f"writes ({type(exc).__name__}: {exc}); run the study "
                            "again") from None  # fmt: skip
