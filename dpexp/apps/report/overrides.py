"""Config overrides of ``dpexp report``: any ``dpexp run`` override, applied to every case of the report.

``dpexp report controller.K1_scale=2 sensors=ideal`` composes each case (Table 1's four, the comparison's
and the thruster cases, :mod:`dpexp.apps.report.thrusters`) with the case's own overrides first and the
user's after them, so a user value wins over a config default. Three rules say where an override applies:

1. The keys that define the cases are refused (one line, exit 2): ``experiment`` and ``controller`` (the
   example and the law are what the table compares), ``sim.duration`` and ``sim.seed`` (``report.duration``
   and ``report.seeds``), ``hydra.*`` (``report.out`` names the directory) and sweeps (``a=1,2``).
2. A key a case sets itself (its feed: ``observer``, ``controller.position``, ``controller.velocity``; its
   ``actuators`` and ``actuators.*``) keeps the case's value in that case and applies to the others.
3. A key a case's config does not have (``controller.K1_scale`` on the PID, whose gains are ``omega_n``
   etc.) is skipped for that case, as Hydra reports it (``Could not override``); a key no case has is an
   error. Every case's composed config is validated (:func:`dpexp.config.validation.validate`) before
   anything is written, so a bad value is the same one line as ``dpexp run``'s.

The default output directory with overrides is ``runs/report/<name>``, ``<name>`` from :func:`out_name`.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

REFUSED = {"experiment": "the example is what Table 1 compares (each case sets it)",
           "controller": "the law is what Table 1 compares; its keys may be set, e.g. controller.K1_scale=2",
           "sim.duration": "use report.duration=T", "sim.seed": "use report.seeds=N",
           "hydra": "use report.out=DIR"}
MAX_NAME = 100  # characters of an output directory name before it is shortened with a hash
_UNSAFE = re.compile(r"[^A-Za-z0-9._=,+~-]+")
_CACHE: dict[tuple, tuple[tuple[str, ...], DictConfig]] = {}
_DROPPED: dict[str, str] = {}  # override -> Hydra's one line for a case that lacks its key


class OverrideError(ValueError):
    """A bad override; ``str(err)`` is one line naming the key and what is allowed."""


def _key(override: str) -> str:
    """The key or group an override sets (``+``/``~`` and any ``@package`` dropped)."""
    return override.split("=", 1)[0].lstrip("+~").split("@", 1)[0]


def check_syntax(overrides: list[str]) -> list[str]:
    """``overrides`` parsed by Hydra's override grammar; refused keys and sweeps raise OverrideError.

    Parameters
    ----------
    overrides : list of str
        The non-``report.*`` arguments of ``dpexp report``.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    from dpexp.apps.precheck import _composition_error

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except HydraException as err:
        raise OverrideError(_composition_error(err)) from None
    for ov in parsed:
        key = ov.key_or_group.split("@", 1)[0]
        for refused, why in REFUSED.items():
            if key == refused or (refused == "hydra" and key.startswith("hydra.")):
                raise OverrideError(f"{key}: not an override of dpexp report ({why}); allowed: any other "
                                    "key of dpexp run, e.g. controller.K1_scale=2, sensors=ideal")
        if ov.is_sweep_override():
            raise OverrideError(f"{key}: '{ov.input_line}' is a sweep; allowed: one value (the report "
                                "runs one config per case)")
    return list(overrides)


def _not_there(err: Exception) -> str | None:
    """The key of a Hydra 'Could not override' / 'Could not delete' error, else None."""
    found = re.match(r"Could not (?:override|delete from config\.) '([^']+)'", str(err).strip())
    return found.group(1) if found else None


def compose_case(own: tuple[str, ...], feed: tuple[str, ...], user: tuple[str, ...] = ()
                 ) -> tuple[tuple[str, ...], DictConfig]:
    """The overrides applied to one case at seed 0 and its composed config (cached per arguments).

    Parameters
    ----------
    own : tuple of str
        The case's own overrides at seed 0 (dpexp.apps.report.cases.overrides: example, law, feed,
        horizon, seed).
    feed : tuple of str
        The overrides that make the case (its ``Case.feed``): the keys they set keep the case's value.
    user : tuple of str
        The user's overrides (checked by :func:`check_syntax`).

    Returns
    -------
    tuple
        (the user's overrides that apply to this case, the composed job config). Hydra's errors other than
        a key the case lacks are raised.
    """
    from hydra.errors import ConfigCompositionException

    from dpexp.apps.api import compose

    memo = (tuple(own), tuple(feed), tuple(user), Path.cwd())  # a user's ./conf is searched too
    if memo not in _CACHE:
        fed = {_key(o) for o in feed}
        applied = [o for o in user if _key(o) not in fed and _key(o).split(".")[0] not in fed]
        while True:
            try:
                cfg = compose([*own, *applied])
                break
            except ConfigCompositionException as err:
                missing = _not_there(err)
                drop = [o for o in applied if _key(o) == missing]
                if not drop:
                    raise
                from dpexp.apps.precheck import _composition_error

                _DROPPED.setdefault(drop[0], _composition_error(err))
                applied.remove(drop[0])
        _CACHE[memo] = (tuple(applied), cfg)
    applied, cfg = _CACHE[memo]
    return applied, OmegaConf.create(OmegaConf.to_container(cfg))  # a copy: callers may set seeds


def check_all(cases: list[tuple[str, tuple[str, ...], tuple[str, ...]]], user: tuple[str, ...]
              ) -> dict[str, tuple[str, ...]]:
    """Compose and validate every case with ``user``; return the overrides applied, per case key.

    ``cases``: (key, own overrides, feed) per case, as :func:`compose_case` takes them.

    Raises OverrideError (one line, as ``dpexp run``'s) for a bad value, a key no case has, or a Hydra
    error, before anything is written.
    """
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from dpexp.apps.precheck import _composition_error
    from dpexp.config.validation import ConfigError, validate

    applied: dict[str, tuple[str, ...]] = {}
    try:
        _, base = compose_case(*cases[0][1:], ())
        for o in user:  # a key outside every group (nosuch.key=1): Hydra's line at once, not per case
            if not o.startswith("+") and _key(o).split(".")[0] not in base:
                compose_case(*cases[0][1:], (o,))
                raise OverrideError(_DROPPED.get(o, f"{_key(o)}: unknown key"))
        for key, own, feed in cases:
            applied[key], cfg = compose_case(own, feed, tuple(user))
            validate(cfg)
    except ConfigError as err:
        raise OverrideError(f"{err} (case {key})") from None
    except (HydraException, OmegaConfBaseException) as err:
        raise OverrideError(_composition_error(err)) from None
    for o in user:
        if not any(o in a for a in applied.values()):  # no case has the key: Hydra's line for it
            raise OverrideError(_DROPPED.get(o, f"{_key(o)}: no case of the report has this key"))
    return applied


def out_name(overrides: list[str]) -> str:
    """A directory name that says what was overridden: the overrides joined by ',', characters other
    than letters, digits and ``. _ = , + ~ -`` replaced by '_' (so ``sim.eta0=[1,2,3]`` is
    ``sim.eta0=_1,2,3_``), shortened beyond :data:`MAX_NAME` characters with 8 hex digits of the SHA-1 of
    the whole list (so two long lists never share a name)."""
    name = _UNSAFE.sub("_", ",".join(overrides)).strip("._") or "overrides"
    if len(name) > MAX_NAME:
        digest = hashlib.sha1("\0".join(overrides).encode()).hexdigest()[:8]
        name = f"{name[:MAX_NAME - 9]}-{digest}"
    return name


def default_out(base: Path, overrides: list[str]) -> Path:
    """``base`` (``runs/report``) without overrides, ``base / out_name(overrides)`` with them."""
    return Path(base) / out_name(overrides) if overrides else Path(base)


def with_seed(cfg: DictConfig, seed: int, eta0: list[float] | None = None) -> DictConfig:
    """A copy of a composed config with ``sim.seed`` (and ``sim.eta0``, m, m, deg) set: the same config as
    composing with ``sim.seed=<seed>`` (a test checks the resolved text), without composing again."""
    out = OmegaConf.create(OmegaConf.to_container(cfg))
    out.sim.seed = int(seed)
    if eta0 is not None:
        out.sim.eta0 = [float(v) for v in eta0]
    return out


def set_values(cfg: DictConfig, values: list[str]) -> DictConfig:
    """Set value overrides (``key=value`` of keys the config has, no groups) on ``cfg`` in place, as Hydra
    sets them (``OmegaConf.update(..., merge=True)`` of the parsed value), and return it: the same config
    as composing with them last (a test checks the resolved text), without composing again. ``cfg`` is
    a copy (:func:`compose_case` returns one)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    for ov in OverridesParser.create().parse_overrides(list(values)):
        OmegaConf.update(cfg, ov.key_or_group, ov.value(), merge=True)
    return cfg
