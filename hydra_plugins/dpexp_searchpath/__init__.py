"""A Hydra search-path plugin: a user's own config folders are searched after dpexp's configs.

``./conf`` of the folder dpexp runs from, then each folder of ``$DPEXP_CONF_PATH`` (separated by
``os.pathsep``, ``:`` on Linux): ``conf/controller/NAME.yaml`` (or ``conf/ship/NAME.yaml``, ...) in one of
them is the option ``controller=NAME``, with no ``hydra.searchpath`` override. dpexp's own options keep
precedence: a user file of the same name as a built-in option is not used (choose another name). Hydra
discovers the plugin in the ``hydra_plugins`` namespace package (Hydra's plugin mechanism).
"""

from __future__ import annotations

import os
from pathlib import Path

from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin

ENV = "DPEXP_CONF_PATH"


class DpexpUserConf(SearchPathPlugin):
    """Appends ``file://$PWD/conf`` and the folders of ``$DPEXP_CONF_PATH`` that exist and are not
    dpexp's own."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        for folder in user_conf_dirs():
            search_path.append(provider="dpexp-user", path=f"file://{folder}")


def user_conf_dirs() -> list[Path]:
    """The user's config folders in search order (resolved; missing ones and dpexp's own left out)."""
    found: list[Path] = []
    for text in ["conf", *os.environ.get(ENV, "").split(os.pathsep)]:
        if not text:
            continue
        try:
            folder = Path(text).expanduser().resolve()
            if folder.is_dir() and folder != _package_conf() and folder not in found:
                found.append(folder)
        except OSError:
            continue
    return found


def _package_conf() -> Path:
    import dpexp.conf

    return Path(dpexp.conf.__file__).resolve().parent
