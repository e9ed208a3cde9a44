"""Shell completion of the ``dpexp`` command line, in bash and zsh, through Hydra's completer.

``eval "$(dpexp -sc install=bash)"`` (or ``install=zsh``) installs Hydra's bash completion function for
``dpexp``. On TAB the shell calls ``dpexp -sc query=bash`` with the line typed so far in ``COMP_LINE``
(Hydra's ``BashCompletion.query``). A dpexp line has a command word that a plain Hydra app has not:
the command itself is completed here; the words after ``run``, ``capability``, ``report`` or ``tune``
are handed to Hydra's completer as if they followed the program name, so ``dpexp run sh<TAB>`` offers
``ship=`` and ``dpexp run ship=<TAB>`` the ship options (dpexp's configs, ./conf, $DPEXP_CONF_PATH).
zsh uses the same function through ``bashcompinit`` (Hydra's ``ZshCompletion`` delegates to bash).
"""

from __future__ import annotations

import os
import sys

COMMANDS = ("run", "ship", "sweep", "report", "capability", "tune", "version")
HYDRA_COMMANDS = ("run", "capability", "report", "tune")  # their words are config overrides
SUBCOMMANDS = {"ship": ("import-mss", "convert"), "sweep": ("collect",)}
SHELLS = ("bash", "zsh")


def usage_error(text: str) -> str:
    """The one-line error for a bad ``-sc`` request."""
    return f"-sc: '{text}' is not known; allowed: install=bash, install=zsh, uninstall=bash, query=bash"


def complete(args: list[str]) -> int:
    """``dpexp -sc ACTION=SHELL``: print the install script or the completions of ``$COMP_LINE``.

    Parameters
    ----------
    args : list of str
        The words after ``-sc`` (one: ``install=bash``, ``install=zsh``, ``uninstall=bash`` or
        ``query=bash``).

    Returns
    -------
    int
        0, or 2 for a request that is not one of those (one line on stderr).
    """
    action, _, shell = (args[0] if len(args) == 1 else "").partition("=")
    if action not in ("install", "uninstall", "query") or shell not in SHELLS:
        print(f"dpexp: error: {usage_error(' '.join(args))}", file=sys.stderr)
        return 2
    if action == "query":
        print(" ".join(query(os.environ.get("COMP_LINE", ""))))
        return 0
    if shell == "zsh" and action == "install":  # Hydra's bash function, through zsh's bash emulation
        print("autoload -Uz bashcompinit && bashcompinit")
    _hydra(f"{action}=bash")
    return 0


def query(line: str) -> list[str]:
    """The completions of a command line typed so far (``line`` starts with the program's name).

    Parameters
    ----------
    line : str
        What the shell has in ``COMP_LINE``, e.g. ``"dpexp run sh"``.

    Returns
    -------
    list of str
        The candidates (the shell keeps those that start with the word under the cursor).
    """
    words = line.split()
    new_word = line.endswith(" ")
    if len(words) <= 1 or (len(words) == 2 and not new_word):
        word = words[1] if len(words) == 2 else ""
        return [c for c in COMMANDS if c.startswith(word)]
    cmd = words[1]
    if cmd in SUBCOMMANDS:
        at_sub = len(words) == 2 or (len(words) == 3 and not new_word)
        word = words[2] if len(words) == 3 else ""
        return [s for s in SUBCOMMANDS[cmd] if s.startswith(word)] if at_sub else []
    if cmd not in HYDRA_COMMANDS:
        return []
    rest = line.split(cmd, 1)[1]
    return _hydra_query(f"dpexp{rest}")


def _hydra_query(line: str) -> list[str]:
    """Hydra's completions for ``line`` (program name first), captured from what it prints."""
    import contextlib
    import io

    saved = os.environ.get("COMP_LINE")
    os.environ["COMP_LINE"] = line
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            _hydra("query=bash")
    finally:
        if saved is None:
            os.environ.pop("COMP_LINE", None)
        else:
            os.environ["COMP_LINE"] = saved
    return out.getvalue().split()


def _hydra(request: str) -> None:
    """Run dpexp's Hydra app with ``-sc REQUEST`` (it prints and returns without running a job)."""
    from dpexp.apps.app import hydra_main

    saved = sys.argv
    sys.argv = ["dpexp", "-sc", request]
    try:
        hydra_main()
    finally:
        sys.argv = saved
