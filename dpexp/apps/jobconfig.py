"""The config of one job exactly as Hydra will compose it, for the pre-check (:mod:`dpexp.apps.precheck`).

One composition per distinct set of group choices (cached), then the job's value overrides applied by
Hydra's own code (``ConfigLoaderImpl._apply_overrides_to_config``: a mapping is merged, ``+`` adds, ``~``
deletes) and the ``${...}`` interpolations resolved with the job's Hydra config set (``${hydra:...}``
works). Plain value overrides of a config without interpolations take a fast path of dict updates that
gives the same result.
"""

from __future__ import annotations

import copy


class JobConfigError(ValueError):
    """An override Hydra cannot apply, or an interpolation that does not resolve (one line)."""


def is_group(override: str) -> bool:
    """A group choice (``ship=semisub``, ``+sweep=k2``, ``hydra/launcher=joblib``) or a hydra.* key:
    these need a composition; a dotted value override (``controller.K2_scale=2``) does not."""
    key = override.split("=", 1)[0].lstrip("+~")
    return "." not in key or "/" in key or key.startswith("hydra.")


def _override_error(o, err: Exception, law: object, cfg_has) -> str:
    """One line for an override that Hydra cannot apply to the composed config."""
    from dpexp.config.validation import allowed_keys

    key, text = o.key_or_group, str(err)
    if text.startswith("Could not override") and isinstance(o.value(), dict) and cfg_has(key):
        return (f"{key}: a mapping is merged into the existing one, and a key of it is not there; to add "
                f"keys use +{o.input_line}")
    if text.startswith("Could not override"):
        return f"{key}: unknown key; allowed: {', '.join(allowed_keys(key, law)) or 'see dpexp/conf'}"
    if text.startswith("Could not append"):
        return f"{key}: already in the config; set it with {o.input_line[1:]} (or force with +{o.input_line})"
    cause = err.__cause__ or err
    return f"{getattr(cause, 'full_key', '') or key}: {str(cause).strip().splitlines()[0]}"


def _composed(groups: tuple, cache: dict) -> tuple:
    """(composed config with hydra node, plain unresolved job config, the same resolved or None when it
    has interpolations) for one set of group choices, composed once."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from dpexp.apps.api import compose

    if groups not in cache:
        full = compose(list(groups), return_hydra_config=True)
        base = OmegaConf.to_container(full, resolve=False)
        base.pop("hydra", None)
        HydraConfig.instance().set_config(full)
        try:
            plain = OmegaConf.to_container(OmegaConf.create(base), resolve=True)
        except OmegaConfBaseException:
            plain = None
        cache[groups] = (full, base, plain if plain == base else None)
    if cache.get("hydra") is not cache[groups][0]:
        HydraConfig.instance().set_config(cache[groups][0])  # for ${hydra:...} interpolations
        cache["hydra"] = cache[groups][0]
    return cache[groups]


def _plain_value(value) -> bool:
    """A value that Hydra sets as it is: no mapping (Hydra merges those), no ${...} interpolation."""
    if isinstance(value, list):
        return all(_plain_value(v) for v in value)
    return not isinstance(value, dict) and not (isinstance(value, str) and "${" in value)


def _fast(values: list, plain: dict | None) -> dict | None:
    """The job config by plain dict updates when Hydra's would give the same (existing keys set to
    plain values in a config without interpolations); else None. Much cheaper than OmegaConf."""
    if plain is None:
        return None
    cfg = copy.deepcopy(plain)
    for o in values:
        *parents, leaf = o.key_or_group.split(".")
        node = cfg
        for part in parents:
            node = node.get(part) if isinstance(node, dict) else None
        if (o.is_add() or o.is_delete() or o.is_force_add() or o.package is not None
                or not isinstance(node, dict) or leaf not in node or not _plain_value(o.value())):
            return None
        node[leaf] = o.value()
    return cfg


def job_config(job: list[str], cache: dict, parser) -> tuple[dict, object]:
    """The resolved plain config of one job and its composed config with the hydra node: one
    composition per distinct set of group choices, then the value overrides applied to a copy by
    Hydra's own code and the ``${...}`` interpolations resolved (hydra: resolvers included)."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.errors import ConfigCompositionException
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    full, base, plain = _composed(tuple(o for o in job if is_group(o)), cache)
    values = parser.parse_overrides([o for o in job if not is_group(o)])
    fast = _fast(values, plain)
    if fast is not None:
        return fast, full
    cfg = OmegaConf.create(base)
    OmegaConf.set_struct(cfg, True)
    ctl = base.get("controller")
    law = ctl.get("name") if isinstance(ctl, dict) else None
    for o in values:
        try:
            ConfigLoaderImpl._apply_overrides_to_config([o], cfg)
        except ConfigCompositionException as err:
            has = lambda k: OmegaConf.select(cfg, k) is not None  # noqa: E731
            raise JobConfigError(_override_error(o, err, law, has)) from None
    try:
        return OmegaConf.to_container(cfg, resolve=True), full
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", "") or "config"
        raise JobConfigError(f"{key}: {str(err).splitlines()[0]}") from None
