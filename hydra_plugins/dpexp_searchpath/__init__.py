"""A Hydra search-path plugin: a user's own ``./conf`` folder is searched after dpexp's configs.

So ``conf/controller/NAME.yaml`` (or ``conf/ship/NAME.yaml``, ...) in the folder dpexp runs from is the
option ``controller=NAME``, with no ``hydra.searchpath`` override. dpexp's own options keep precedence:
a user file of the same name as a built-in option is not used (choose another name). Hydra discovers
the plugin in the ``hydra_plugins`` namespace package (Hydra's plugin mechanism).
"""

from __future__ import annotations

from pathlib import Path

from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin


class DpexpUserConf(SearchPathPlugin):
    """Appends ``file://$PWD/conf`` when that folder exists and is not dpexp's own."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        conf = Path.cwd() / "conf"
        try:
            if not conf.is_dir() or conf.resolve() == _package_conf():
                return
        except OSError:
            return
        search_path.append(provider="dpexp-user", path=f"file://{conf.resolve()}")


def _package_conf() -> Path:
    import dpexp.conf

    return Path(dpexp.conf.__file__).resolve().parent
