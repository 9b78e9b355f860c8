"""The ``fosmc`` command.

Subcommands so far:

``fosmc soe ORDER [--dt DT] [--horizon T] [--tol TOL]``
    Fit the bounded-memory kernel of a fractional operator of order ORDER and
    report its size, memory and measured accuracy against full-memory L1 or
    product-trapezoid over the whole horizon.

``fosmc simulate [--controller NAME] [--scenario 1|2] [--dt DT] [--control-dt DT]
[--horizon T] [--plot FILE.png] [--save FILE.npz]``
    Run one closed loop on the AKB PUMA 560 and print its metrics.

``fosmc compare [--scenario 1|2] [--out DIR] [--horizon T] [--dt DT] [--control-dt DT]``
    Run every registered controller on the same case; write and print the table.

``fosmc reproduce [--out DIR] [--quick] [--quiet] [--format F] [--fair-data DIR] [--scheduler S]``
    Every figure and table of Sections 5-6 of the paper, with a report and a
    verdict on each claim at equal budgets, checked for robustness.

``fosmc sweep CONFIG.toml [--out DIR] [--restart] [--scheduler local|tcp://HOST:PORT] [--workers N]
[--save-traces] [--quiet]``
    Run a sweep or Monte Carlo study on all cores or a Dask cluster; resumable.

``fosmc tune CONFIG.toml [--out DIR] [--restart] [--trials N] [--workers N] [--quiet]``
    Search gains with Optuna; resumable; writes the best gains as TOML.

``fosmc tune --fair [--trials N] [--case 1 2] [--workers N] [--out DIR]``
    The fair multi-objective search of every compared controller; writes the
    Pareto fronts and chosen gains that ``fosmc reproduce`` reads.

``fosmc bounds [--controller NAME] [--xi-ratio R]``
    The fixed-time settling bounds of eqs. (18), (30), (31), (45), (46).

``fosmc realism [--quick] [--out DIR] [--scheduler ...] [--workers N]``
    Do the paper's claims survive a real PUMA 560? Every condition of a real
    drive, one at a time and combined; resumable.

``fosmc cache [--clear]``
    Where the compiled closed loops are cached, and how much; ``--clear`` removes them.

Errors are reported on one line, with a non-zero exit status and no traceback.
"""

from __future__ import annotations

import argparse
import codecs
import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

from .. import __version__
from . import cache, ros2, runs, studies

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``fosmc`` command, with every subcommand.

    Returns
    -------
    argparse.ArgumentParser
        The parser; ``parse_args`` gives the namespace that :func:`main` runs.
    """
    from ..experiments.drive import cli as drive
    from ..experiments.realism import cli as realism

    p = argparse.ArgumentParser(
        prog="fosmc",
        description="Fractional-order, fixed-time, adaptive sliding-mode control of manipulators.",
    )
    p.add_argument("--version", action="version", version=f"fosmc {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    runs.add_parsers(sub)
    studies.add_parsers(sub)
    realism.add_parser(sub)
    drive.add_parser(sub)
    cache.add_parsers(sub)
    ros2.add_parsers(sub)
    return p


# What a stream that cannot encode them (LC_ALL=C without UTF-8 mode, PYTHONIOENCODING=ascii)
# prints for the symbols fosmc's output uses; any other character is written as \uXXXX.
_ASCII = {"Ξ": "Xi", "ξ": "xi", "τ": "tau", "µ": "u", "μ": "u", "σ": "sigma", "π": "pi",
          "α": "alpha", "β": "beta", "γ": "gamma", "δ": "delta", "ε": "eps", "ζ": "zeta",
          "ι": "iota", "λ": "lambda", "ω": "omega", "θ": "theta", "φ": "phi", "Δ": "Delta",
          "—": "--", "–": "-", "≤": "<=", "≥": ">=", "≈": "~", "±": "+/-", "×": "x", "·": "*",
          "→": "->", "…": "...", "’": "'", "‘": "'", "“": '"', "”": '"', "²": "^2", "³": "^3",
          "°": " deg", "√": "sqrt", "∞": "inf", "\u0307": "dot", "\u0302": "hat"}  # fmt: skip


def _to_ascii(exc: UnicodeError) -> tuple[bytes, int]:
    """The codec error handler of :func:`_printable`: a spelling, or ``\\uXXXX``.

    A lone surrogate U+DC80-U+DCFF stands for a byte that the locale could not
    decode (a path's, in ``sys.argv``): the byte itself is written back.
    """
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    out = []
    for c in exc.object[exc.start : exc.end]:
        if 0xDC80 <= ord(c) <= 0xDCFF:
            out.append(bytes([ord(c) - 0xDC00]))
        else:
            out.append(_ASCII.get(c, c.encode("ascii", "backslashreplace").decode()).encode())
    return b"".join(out), exc.end


codecs.register_error("fosmc.ascii", _to_ascii)


def _printable() -> None:
    """Make stdout and stderr write what their encoding cannot as ASCII, not a codec error.

    Under ``LC_ALL=C`` (with Python's UTF-8 mode off) or ``PYTHONIOENCODING=ascii``
    a print of "Ξ" or of a path with accents would end the command in a
    ``UnicodeEncodeError``, after its work is written. A stream whose encoding
    is not a UTF is reconfigured with the ``fosmc.ascii`` error handler.
    """
    for stream in (sys.stdout, sys.stderr):
        enc = getattr(stream, "encoding", None) or "ascii"
        try:
            utf = codecs.lookup(enc).name.startswith("utf")
        except LookupError:
            utf = False
        if not utf and hasattr(stream, "reconfigure"):
            try:
                stream.reconfigure(errors="fosmc.ascii")
            except (ValueError, OSError):  # a closed or detached stream: leave it
                pass


def _caused_by_interrupt(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is in the exception's chain (its causes and contexts)."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[list[int]]:
    """Treat SIGTERM (``kill PID``, a scheduler's stop) as a Ctrl-C while a command runs.

    Yields a list that holds the signal's number once it came. Only in the main
    thread, and only where SIGTERM has its default action (a caller's own
    handler is left alone); the previous action is restored at the end. Worker
    processes put SIGTERM back to its default (``runs.executors.worker_init``),
    so that a pool can still be stopped by it.
    """
    got: list[int] = []
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:  # fmt: skip
        yield got
        return

    def on_term(signum: int, frame: object) -> None:
        got.append(signum)
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    try:
        yield got
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _interrupted(args: argparse.Namespace) -> int:
    """Say what a Ctrl-C left behind, for the command that was running; return 130."""
    if args.command == "reproduce":
        msg = "interrupted; the output folder was left as it was (nothing half-written)"
    elif args.command in ("sweep", "realism") or (args.command == "tune" and not args.fair):
        msg = "interrupted; run the same command to resume"
    elif args.command == "tune":  # --fair: each finished study is a run file
        msg = "interrupted; the finished studies are kept: run the same command to resume"
    else:
        msg = "interrupted"
    print(msg, file=sys.stderr, flush=True)
    return 130


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fosmc`` command; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Errors are one line on stderr with status 2 (1 for a partial ``cache
    --clear``); Ctrl-C prints one line and gives 130 (SIGTERM: the same stop,
    143); a closed stdout (``fosmc simulate | head -1``) ends the command
    quietly with status 0.

    Returns
    -------
    int
        The exit status: 0 on success, 2 for an error (1 for a partial ``cache --clear``), 130
        after Ctrl-C, 143 after SIGTERM (the same clean stop as Ctrl-C: one line, no
        half-written output, the workers stopped).
    """
    import warnings

    _printable()
    parser = build_parser()
    given = list(sys.argv[1:] if argv is None else argv)
    argv, i = [], 0
    while i < len(given):  # "--dt -1e-4": argparse would take -1e-4 for an option
        tok, nxt = given[i], given[i + 1] if i + 1 < len(given) else ""
        if tok.startswith("--") and "=" not in tok and nxt.startswith("-") and len(nxt) > 1:
            try:
                float(nxt)
            except ValueError:
                pass
            else:
                argv.append(f"{tok}={nxt}")
                i += 2
                continue
        argv.append(tok)
        i += 1
    args = parser.parse_args(argv)

    def one_line(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"fosmc: warning: {message}", file=file or sys.stderr, flush=True)

    warnings.showwarning = one_line
    with _sigterm_as_interrupt() as term:
        try:
            return _run(args)
        except KeyboardInterrupt:  # Ctrl-C, or SIGTERM: the same clean stop
            status = _interrupted(args)
            return 128 + term[0] if term else status  # 143 after SIGTERM


def _run(args: argparse.Namespace) -> int:
    """Run the parsed command; an error is one line (see :func:`main`)."""
    import os

    try:
        status = int(args.func(args))
        sys.stdout.flush()  # here, so that a closed pipe is caught below and not at exit
        return status
    except SystemError as exc:
        # A Ctrl-C that lands while numba unpickles a compiled function's constants comes
        # back as "SystemError: ... returned a result with an exception set", caused by the
        # KeyboardInterrupt (seen in CI): it is an interrupt, not an error of fosmc.
        if _caused_by_interrupt(exc):
            raise KeyboardInterrupt from None
        raise
    except BrokenPipeError:  # the reader went away: stop quietly, and let exit not flush again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except ImportError as exc:
        extra = {"pinocchio": "urdf", "example_robot_data": "urdf", "distributed": "dist",
                 "dask": "dist", "pyarrow": "dist", "optuna": "tune"}.get(
                     (exc.name or "").split(".")[0])  # fmt: skip
        if extra:
            print(f"fosmc: error: fosmc {args.command} needs the optional dependency "
                  f"{exc.name!r}: pip install 'fosmc[{extra}]'", file=sys.stderr)  # fmt: skip
        else:
            print(f"fosmc: error: cannot import {exc.name or 'a module'}: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError, RuntimeError) as exc:  # URDFError is a ValueError
        print(f"fosmc: error: {exc}", file=sys.stderr)
        return 2
