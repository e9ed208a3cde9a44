"""Write faults and interrupts: one line naming the path and the cause, the pre-run probe of the
output location, and the exit codes.

Exit codes: 2 when the output location is unusable before anything starts
(:func:`dpexp.apps.precheck.check_output`, which probes it with :func:`probe_writable`),
1 for a fault during a run, 130 for Ctrl-C (dpexp.cli.main prints ``dpexp: interrupted``).
"""

from __future__ import annotations

import contextlib
import errno
import os
import time
from pathlib import Path

from dpexp.io.atomic import disk_errno, temporary_name

EXIT_FAULT = 1
EXIT_UNUSABLE = 2
EXIT_INTERRUPTED = 130
PROBE_BYTES = 64 << 10  # written by the probe: room for Hydra's .hydra files and the log
_STARTED = [False]


class OutputError(ValueError):
    """The output location cannot take the run; ``str(err)`` is one line (exit code 2)."""


def mark_started() -> None:
    """Note that a run has started in this process: a write fault from now on is exit code 1.

    In a launcher's worker process (joblib), Ctrl-C is left to the main process, which stops the
    workers and removes what they leave (:func:`clean_interrupted`); a worker that took it itself
    would print tracebacks from wherever it was."""
    _STARTED[0] = True
    import multiprocessing
    import signal
    import threading

    if multiprocessing.parent_process() is not None and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def started() -> bool:
    """Whether a run has started in this process (:func:`mark_started`)."""
    return _STARTED[0]


def fault_line(err: BaseException, path: str | Path | None = None) -> str:
    """One line for ``err``: ``cannot write PATH: CAUSE`` for an error while writing (an OSError
    marked by dpexp.io.atomic, or an HDF5 error quoting an errno), ``PATH: CAUSE`` for another OSError,
    else ``Type: first line of the message``."""
    code = disk_errno(err)
    where = path if path is not None else getattr(err, "filename", None)
    if code is not None:
        cause = os.strerror(code)
        if not where:
            return f"{cause} ({type(err).__name__})"
        verb = "cannot write " if getattr(err, "writing", False) or not isinstance(err, OSError) else ""
        return f"{verb}{shown(where)}: {cause}"
    text = (str(err).strip().splitlines() or [""])[0].strip("'")
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def config_line(err: BaseException) -> str:
    """One line for an error Hydra or OmegaConf raised for the command line: its message's lines
    joined (Hydra's advice is on the second), at most 300 characters."""
    text = str(err).split("\nConfig search path:")[0]  # Hydra's search path: noise on one line
    text = " ".join(line.strip() for line in text.splitlines() if line.strip()).strip("'")
    return text if len(text) <= 300 else text[:297] + "..."


def probe_writable(directory: Path) -> None:
    """Raise OSError unless files can be written in ``directory``, or, where it does not exist yet,
    in its nearest existing ancestor (which must then be a directory): a probe file, named like a
    temporary of this process (dpexp.io.atomic), is created there exclusively, PROBE_BYTES are
    written to it and it is removed."""
    base = Path(os.path.abspath(directory))
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, f"{base} is not a directory", str(directory))
    probe = temporary_name(base / "dpexp-probe")
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as err:
        raise type(err)(err.errno, err.strerror, str(directory)) from None
    try:
        os.write(fd, bytes(PROBE_BYTES))
    except OSError as err:
        raise type(err)(err.errno, err.strerror, str(directory)) from None
    finally:
        os.close(fd)
        probe.unlink(missing_ok=True)


def shown(path: str | Path) -> str:
    """``path`` relative to the working directory when it lies inside it, else as it is."""
    rel = os.path.relpath(path) if os.path.isabs(path) else str(path)
    return str(path) if rel.startswith("..") else rel


def record_failure(run_dir: Path, overrides: list[str], err: BaseException) -> str:
    """Record a failed run where anything can still be written: ``metrics.json`` with status failed,
    then ``error.txt`` (the traceback), each atomic (either may be missing when the disk is full).
    Returns the one line for stderr: ``dpexp: error: cannot write PATH: CAUSE`` for a disk error,
    else ``dpexp: failed: Type: message (details in .../error.txt)``."""
    import traceback

    from dpexp.io.atomic import atomic_write
    from dpexp.io.store import write_metrics

    detail = "".join(traceback.format_exception(err))
    with contextlib.suppress(OSError):  # first: the status matters more than the details
        write_metrics(run_dir / "metrics.json", {}, {}, "failed", overrides)
    wrote = True
    try:
        atomic_write(run_dir / "error.txt", lambda tmp: tmp.write_text(detail))
    except OSError:
        wrote = False
    if disk_errno(err) is not None:
        return f"dpexp: error: {fault_line(err)}"
    where = f" (details in {shown(run_dir / 'error.txt')})" if wrote else ""
    return f"dpexp: failed: {fault_line(err)}{where}"


def clean_interrupted(timeout: float = 2.0) -> int:
    """After Ctrl-C in a multirun: remove from its sweep directory the temporaries whose owner is gone
    (worker processes killed by their launcher cannot remove their own), waiting up to ``timeout``
    seconds for the killed workers to be reaped. Returns how many were removed."""
    try:
        from hydra.core.hydra_config import HydraConfig

        if not HydraConfig.initialized():
            return 0
        sweep = Path(str(HydraConfig.get().sweep.dir))  # only dead owners' files go: harmless elsewhere
    except Exception:  # noqa: BLE001 - no sweep to clean
        return 0
    from dpexp.io.atomic import TMP_SUFFIX, owner_gone

    removed, deadline = 0, time.monotonic() + timeout
    try:  # a second Ctrl-C only cuts this short
        pending = [p for depth in ("", "*/", "*/*/") for p in sweep.glob(f"{depth}.*{TMP_SUFFIX}")]
        while pending:
            for path in [p for p in pending if owner_gone(p)]:
                path.unlink(missing_ok=True)
                pending.remove(path)
                removed += 1
            if not pending or time.monotonic() > deadline:
                break
            time.sleep(0.05)
    except (KeyboardInterrupt, OSError):
        pass
    return removed
