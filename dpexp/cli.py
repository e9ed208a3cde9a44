"""The ``dpexp`` command line: ``run`` (a Hydra app), ``ship import-mss``, ``ship convert``,
``sweep collect``, ``report``, ``capability``, ``tune``, ``version``.

Bad input is caught before Hydra creates anything: the overrides are composed and validated here first,
so an error is one line on stderr, exit code 2, and no run directory content.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import threading
from pathlib import Path

CONF_DIR = Path(__file__).resolve().parent / "conf"
USAGE = """usage: dpexp <command> [args]

commands:
  run [overrides]            one run (Hydra app; -m for a multirun, --help for Hydra's help)
  ship import-mss PATH --name NAME [--out DIR]
                             write a ship config that points at an MSS vessel .mat file
  ship convert PATH --out FILE.h5 [--mss-commit C]
                             convert an MSS vessel .mat file (and its *ABC.mat) to a dpexp hydro file
  sweep collect DIR          rebuild DIR/metrics.csv from the run files of a sweep
  report [report.seeds=N] [report.duration=T] [report.out=DIR] [report.spread.eta0=V] [overrides]
                             the paper's Table 1, its Monte Carlo table and Figs. 1-2 (runs what is missing)
  report sweep DIR [--metric NAME]
                             metric-against-gain plots from a sweep's metrics.csv
  capability [-m] [overrides]
                             static and dynamic DP capability per direction -> capability.csv/.png/.md
                             (-m controller=pid,proposed: several laws on one plot)
  tune [tune=NAME] [tune.n_trials=N] [tune.storage=URL] [overrides]
                             an Optuna study (SQLite under tune.out, or any RDB URL)
                             -> trials.csv, best.yaml (or the Pareto set), figures
  version                    print the version
"""
_NO_CHECK = {"--cfg", "-c", "--help", "-h", "--hydra-help", "--info", "-i", "--shell-completion", "-sc",
             "--resolve", "--package", "-p"}


class BadInputError(Exception):
    """Raised for user errors; main() prints the one-line message and exits 2."""


def _sweep_dir(overrides: list[str]) -> list[str]:
    """The overrides of a multirun with its sweep directory fixed and checked (dpexp.apps.sweepdir)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from dpexp.apps import sweepdir
    from dpexp.apps.precheck import _expand

    parsed = OverridesParser.create().parse_overrides(overrides)
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    return sweepdir.prepare(overrides, fixed, _expand(overrides))


def _run(args: list[str]) -> int:
    multirun = "-m" in args or "--multirun" in args
    if not any(a.split("=")[0] in _NO_CHECK for a in args):
        from dpexp.apps.precheck import PrecheckError, check_overrides, plugin_sweeper

        overrides = [a for a in args if not a.startswith("-")]
        plugin = multirun and plugin_sweeper(overrides)  # a plugin's jobs are not known beforehand
        try:
            total = check_overrides(overrides, multirun)
            if multirun and not plugin:
                args = [*(a for a in args if a.startswith("-")), *_sweep_dir(overrides)]
        except (PrecheckError, ValueError) as err:
            raise BadInputError(str(err)) from None
        os.environ["DPEXP_SWEEP_TOTAL"] = "?" if plugin else str(total)
    if multirun:  # one BLAS/OpenMP thread per worker process
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
            os.environ.setdefault(var, "1")
    from dpexp.apps.app import hydra_main

    sys.argv = ["dpexp", *args]
    hydra_main()
    return 0


def _ship(args: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="dpexp ship")
    sub = parser.add_subparsers(dest="cmd", required=True)
    imp = sub.add_parser("import-mss", help="write a ship config for an MSS vessel .mat file")
    imp.add_argument("path", type=Path)
    imp.add_argument("--name", required=True, help="the ship option's name: letters, digits, _ and -")
    imp.add_argument("--force", action="store_true", help="replace an existing NAME.yaml (never a built-in)")
    imp.add_argument("--out", type=Path, default=Path("conf") / "ship",
                     help="directory for NAME.yaml (default: ./conf/ship)")
    conv = sub.add_parser("convert", help="convert an MSS vessel .mat file (and its *ABC.mat) to a dpexp "
                          ".h5 hydro file")
    conv.add_argument("path", type=Path)
    conv.add_argument("--out", type=Path, required=True, help="the .h5 file to write")
    conv.add_argument("--mss-commit", default="unknown", help="the MSS commit the file comes from")
    ns = parser.parse_args(args)
    return _convert(ns) if ns.cmd == "convert" else _import_mss(ns)


def _convert(ns) -> int:
    """``dpexp ship convert PATH --out FILE.h5`` (dpexp.io.vessel_file.convert_mss)."""
    from dpexp.apps.ship_import import out_problem, path_problem
    from dpexp.io.vessel_file import convert_mss
    from dpexp.physics.mss_file import HydroFileError

    problem = path_problem(ns.path)
    if problem:
        raise BadInputError(f"PATH: {problem}")
    out_why = (f"{ns.out}: not a .h5 file name" if ns.out.suffix != ".h5" else
               f"{ns.out} is a directory" if ns.out.is_dir() else out_problem(ns.out.parent))
    if out_why:
        raise BadInputError(f"--out: {out_why}")
    try:
        out = convert_mss(ns.path, ns.out, ns.mss_commit)
    except HydroFileError as err:
        raise BadInputError(f"PATH: {err}") from None
    except OSError as err:
        raise BadInputError(f"--out: cannot write {ns.out} ({err.strerror or err})") from None
    print(f"wrote {out} ({out.stat().st_size} bytes) from {ns.path}")
    return 0


def _import_mss(ns) -> int:
    """``dpexp ship import-mss PATH --name NAME``: a ship config pointing at the MSS file."""
    from dpexp.apps.ship_import import builtin_ships, out_problem, path_problem, write_ship_config
    from dpexp.physics.hydro import load_mss
    from dpexp.physics.mss_file import HydroFileError

    problem = path_problem(ns.path)
    if problem:
        raise BadInputError(f"PATH: {problem}")
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]{0,63}", ns.name):
        raise BadInputError(f"--name: '{ns.name}' is not allowed; use letters, digits, _ and - "
                            "(a letter first, at most 64)")
    builtin = builtin_ships()
    if ns.name in builtin:
        raise BadInputError(f"--name: '{ns.name}' is a built-in ship ({builtin[ns.name]}), never replaced "
                            "(not even with --force); choose another name")
    problem = out_problem(ns.out)
    if problem:
        raise BadInputError(f"--out: {problem}")
    target = ns.out / f"{ns.name}.yaml"
    if target.exists() and (not ns.force or target.is_dir()):
        raise BadInputError(f"--name: {target} exists{' (a directory)' if target.is_dir() else ''}; "
                            "choose another name" + ("" if target.is_dir() else " or --force"))
    try:
        db = load_mss(ns.path)
    except HydroFileError as err:
        raise BadInputError(f"PATH: {err}") from None
    except Exception as err:  # noqa: BLE001 - any other reader error means: not an MSS vessel file
        raise BadInputError(f"PATH: {ns.path} is not an MSS vessel file ({type(err).__name__}: {err})"
                            ) from None
    try:
        out = write_ship_config(db, ns.name, target, str(ns.path.resolve()), check=True)
    except HydroFileError as err:
        raise BadInputError(f"PATH: {err}") from None
    except OSError as err:
        raise BadInputError(f"--out: cannot write {target} ({err.strerror or err})") from None
    print(f"wrote {out}; use it with: dpexp run ship={ns.name}{_search_hint(out.resolve().parent.parent)}")
    return 0


def _search_hint(conf: Path) -> str:
    """What ``dpexp run`` needs beside ``ship=NAME`` to find a config written under ``conf``: nothing for
    dpexp's own folder, ``./conf`` or a folder of $DPEXP_CONF_PATH (hydra_plugins.dpexp_searchpath), a
    ``hydra.searchpath`` otherwise (or run from the folder holding ``conf``)."""
    from hydra_plugins.dpexp_searchpath import user_conf_dirs

    if conf == CONF_DIR or conf in user_conf_dirs():
        return ""
    return (f" hydra.searchpath=[file://{conf}]\n(or add {conf} to $DPEXP_CONF_PATH, or name it conf and "
            f"run dpexp from the folder holding it)")


def _sweep(args: list[str]) -> int:
    if len(args) != 2 or args[0] != "collect":
        raise BadInputError("usage: dpexp sweep collect DIR")
    from dpexp.apps.sweep import collect

    try:
        path = collect(args[1])
    except FileNotFoundError as err:
        raise BadInputError(str(err)) from None
    except OSError as err:  # an unwritable DIR: nothing was replaced (atomic write)
        where = err.filename or Path(args[1]) / "metrics.csv"
        raise BadInputError(f"DIR: cannot write {where} ({err.strerror or err})") from None
    print(f"wrote {path}")
    return 0


def _report(args: list[str]) -> int:
    from dpexp.apps.report.main import main as report_main

    return report_main(args)


def _capability(args: list[str]) -> int:
    from dpexp.apps.capability_main import CapabilityInputError
    from dpexp.apps.capability_main import main as capability_main

    try:
        return capability_main(args)
    except CapabilityInputError as err:
        raise BadInputError(str(err)) from None


def _tune(args: list[str]) -> int:
    from dpexp.apps.tune_main import main as tune_main
    from dpexp.apps.tune_space import TuneInputError

    try:
        return tune_main(args)
    except TuneInputError as err:
        raise BadInputError(str(err)) from None


_INTERRUPTED: list[bool] = []  # set by the SIGINT handler, even where Python swallows the interrupt


def _on_sigint(signum, frame) -> None:
    """Ctrl-C: remember it, then raise KeyboardInterrupt as Python's own handler does."""
    _INTERRUPTED.append(True)
    raise KeyboardInterrupt


def _unraisable(info) -> None:
    """Drop the "Exception ignored" report of a Ctrl-C that landed in a finaliser (main() still ends
    the process as interrupted); anything else is reported as usual."""
    if not isinstance(info.exc_value, KeyboardInterrupt):
        sys.__unraisablehook__(info)


def _interrupted() -> int:
    from dpexp.io import faults

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # one Ctrl-C is enough: no second interrupt here
    print("dpexp: interrupted", file=sys.stderr)
    faults.clean_interrupted()
    return faults.EXIT_INTERRUPTED


def _check_command(cmd: str, rest: list[str], commands: dict) -> None:
    """BadInputError for an unknown command; for ``run``, the output location checked before Hydra."""
    if cmd not in commands:
        known = ", ".join([*commands, "version"])
        raise BadInputError(f"command: '{cmd}' is not known; allowed: {known}")
    if cmd == "run" and not any(a.split("=")[0] in _NO_CHECK for a in rest):
        from dpexp.apps.precheck import check_output

        check_output(rest)


def _failed(err: Exception) -> int:
    """One line for an unexpected error, and its exit code: 2 for a Hydra or OmegaConf config error or an
    OS error before anything started, 1 otherwise."""
    from dpexp.io import faults

    config_error = type(err).__module__.split(".")[0] in ("hydra", "omegaconf")
    line = faults.config_line(err) if config_error else faults.fault_line(err)
    print(f"dpexp: error: {line}", file=sys.stderr)
    if config_error or (isinstance(err, OSError) and not faults.started()):
        return faults.EXIT_UNUSABLE
    return faults.EXIT_FAULT


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dpexp`` console script. Exit codes: 0 success; 2 bad input or an output
    location that cannot be written before anything starts; 1 a fault during a run; 130 Ctrl-C.
    Each failure is one line on stderr, never a traceback (the user's own HYDRA_FULL_ERROR=1 shows
    one): Hydra is told to raise its errors here instead of printing them."""
    from dpexp.io import faults

    args = sys.argv[1:] if argv is None else list(argv)
    if not args or args[0] in ("-h", "--help", "help"):
        print(USAGE, end="")
        return 0
    cmd, rest = args[0], args[1:]
    if cmd in ("-sc", "--shell-completion"):  # what the completion function installed by -sc calls
        from dpexp.apps.completion import complete

        return complete(rest)
    commands = {"run": _run, "ship": _ship, "sweep": _sweep, "report": _report, "capability": _capability,
                "tune": _tune}
    handlers = None
    saved = os.environ.get("HYDRA_FULL_ERROR")
    debug = saved == "1"
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        if cmd == "version":
            from dpexp._version import __version__

            print(__version__)
            return 0
        _check_command(cmd, rest, commands)
        _INTERRUPTED.clear()
        if threading.current_thread() is threading.main_thread():
            handlers = (signal.signal(signal.SIGINT, _on_sigint), sys.unraisablehook)
            sys.unraisablehook = _unraisable
        code = commands[cmd](rest)
        return _interrupted() if _INTERRUPTED else code
    except (BadInputError, faults.OutputError) as err:
        from dpexp.config.suggest import with_hint

        print(f"dpexp: error: {with_hint(str(err))}", file=sys.stderr)
        return faults.EXIT_UNUSABLE
    except KeyboardInterrupt:
        return _interrupted()
    except Exception as err:  # noqa: BLE001 - anything else: one line, never a traceback
        if debug:
            raise
        return _failed(err)
    finally:
        if handlers is not None:
            signal.signal(signal.SIGINT, handlers[0])
            sys.unraisablehook = handlers[1]
        if saved is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = saved


if __name__ == "__main__":
    sys.exit(main())
