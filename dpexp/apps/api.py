"""The Python API: compose a config, simulate it in memory, read a run file back."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from omegaconf import DictConfig

from dpexp.config.schema import Config
from dpexp.config.validation import ConfigError, validate
from dpexp.io.store import RunFileError, RunResult, config_text, load_run

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"  # dpexp/conf

__all__ = ["compose", "simulate", "load_run", "ConfigError", "RunFileError"]


def compose(overrides: Sequence[str] = (), return_hydra_config: bool = False) -> DictConfig:
    """The job config for ``overrides``, exactly as ``dpexp run`` composes it (without the hydra node
    unless ``return_hydra_config``).

    Examples
    --------
    >>> cfg = compose(["ship=supply", "sea=state3", "sim.duration=100"])
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return hydra_compose(config_name="config", overrides=list(overrides),
                             return_hydra_config=return_hydra_config)


def simulate(config: DictConfig | Config, progress: bool = False) -> RunResult:
    """Validate (if needed) and simulate a config in memory; nothing is written.

    Raises
    ------
    ConfigError
        (a ValueError) one line naming the bad field: a value out of range, or a ``ship.hydro_file``
        (or its *ABC.mat fit) that is missing, damaged, truncated or has non-finite tables.
    """
    from dpexp.apps.runner import simulate_config

    if isinstance(config, Config):
        return simulate_config(config, progress=progress)
    return simulate_config(validate(config), config_text(config), progress=progress)
