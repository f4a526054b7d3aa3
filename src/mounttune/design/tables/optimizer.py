"""The ``[optimizer]`` table: the method, and each optimiser's settings in ``[optimizer.<method>]``."""

from __future__ import annotations

from typing import Any

from ...optimizers.contract import Settings, get_optimizer, optimizer_names
from ._common import keys, string, table

__all__ = ["parse_optimizer"]


def parse_optimizer(t: dict[str, Any], objectives: tuple[str, ...]) -> tuple[str, dict[str, Settings]]:
    """The method and every optimiser's settings; each settings class validates its own table."""
    names = optimizer_names()
    keys("optimizer", t, ("method",) + names)
    method = string("optimizer.method", t.get("method", "grid"))
    get_optimizer(method, "optimizer.method")
    settings: dict[str, Settings] = {}
    for opt in names:
        where = f"optimizer.{opt}"
        settings[opt] = get_optimizer(opt).settings.from_mapping(table(where, t.get(opt, {})), where)
        settings[opt].check_objectives(objectives, where)  # scipy's objective and weights name them
    return method, settings
