"""The results cache of the book: ``tuken/data/results/campaign_<strategy>[...].json``."""
from __future__ import annotations

import json
from pathlib import Path

from tuken import __version__

from .campaign import Campaign
from .result import _clean

__all__ = ["RESULTS_DIR", "CACHE_VARIANTS", "campaign_variant", "campaign_results_name", "save_campaign_results",
           "load_campaign_results"]

RESULTS_DIR = Path(__file__).resolve().parent.parent / "data" / "results"


#: strategy options that the results cache stores, and the name suffix of each
CACHE_VARIANTS = {(("serial_loss", True),): "serial-loss", (("config", "robust"),): "robust",
                  # the fixed controller's robust alternative: the re-identified design with the robust
                  # configuration (the default fixed controller, ENGINE's, has no configuration)
                  (("config", "robust"), ("model", "nominal-cell")): "robust"}


def campaign_variant(strategy_options: dict | None) -> str | None:
    """Name suffix of a cached strategy configuration.

    Parameters
    ----------
    strategy_options : dict or None
        Keyword arguments of the strategy.

    Returns
    -------
    str or None
        None for the defaults, ``"serial-loss"`` for ``{"serial_loss": True}`` (the adaptive
        regulator under Table 6.12's conditions), ``"robust"`` for ``{"config": "robust"}``.

    Raises
    ------
    ValueError
        For options the cache does not hold (:data:`CACHE_VARIANTS`).
    """
    opts = tuple(sorted((strategy_options or {}).items()))
    if not opts:
        return None
    if opts not in CACHE_VARIANTS:
        raise ValueError(f"the results cache holds the listing's configurations only, not {dict(opts)}")
    return CACHE_VARIANTS[opts]


def campaign_results_name(strategy: str, prefilter: float | None = None, variant: str | None = None,
                          cell: str | None = None) -> str:
    """File stem of a cached campaign.

    Parameters
    ----------
    strategy : str
        Strategy name (``"one-shot"``, ...).
    prefilter : float, optional
        Torque prefilter (rad/s); 1.45 (the default cell) or None adds nothing, otherwise
        ``_prefilter<x>`` (x as in ``6.5``).
    variant : str, optional
        :func:`campaign_variant` suffix (``_serial-loss``, ``_robust``).
    cell : str, optional
        ``"identified"`` adds ``_identified`` (the cell built from the dissertation's identified
        models); ``"physical"`` or None adds nothing.

    Returns
    -------
    str
        ``campaign_<strategy>[_<variant>][_prefilter<x>][_identified]``.

    Raises
    ------
    ValueError
        For another ``cell``.
    """
    name = f"campaign_{strategy}"
    if variant:
        name += f"_{variant}"
    if prefilter is not None and float(prefilter) != 1.45:
        name += f"_prefilter{float(prefilter):g}"
    if cell not in (None, "physical"):
        if cell != "identified":
            raise ValueError(f"cell must be 'physical' or 'identified', got {cell!r}")
        name += "_identified"
    return name


def save_campaign_results(result: Campaign, directory=None, *, prefilter: float | None = None,
                          cell_options: dict | None = None, strategy_options: dict | None = None) -> Path:
    """Store a campaign in the results cache.

    The JSON holds the package version, strategy, seeds, the cell variant (the options of
    the default cell plus what the cell reported of itself), the strategy options, the
    number of valid tests, the Table 6.5-style statistics and one
    :meth:`~tuken.run.CycleRun.record` per run.

    Parameters
    ----------
    result : Campaign
    directory : path, optional
        Default ``tuken/data/results``.
    prefilter : float, optional
        Prefilter of the cell (rad/s); default the one in ``cell_options``.
    cell_options, strategy_options : dict, optional
        What the campaign ran with; only the default strategy options and the
        :data:`CACHE_VARIANTS` are stored.

    Returns
    -------
    pathlib.Path
        The file written (``<directory>/<campaign_results_name(...)>.json``).

    Raises
    ------
    TypeError
        If ``result`` is not a :class:`Campaign`.
    ValueError
        For strategy options the cache does not hold.
    """
    if not isinstance(result, Campaign):
        raise TypeError(f"result must be a tuken.run.Campaign, got {type(result).__name__}")
    opts = dict(cell_options or {})
    if prefilter is None:
        prefilter = opts.get("prefilter", opts.get("prefilter_rad_s"))
    variant = campaign_variant(strategy_options)
    d = Path(directory) if directory is not None else RESULTS_DIR
    d.mkdir(parents=True, exist_ok=True)
    cell_model = opts.get("model", "physical")
    name = campaign_results_name(result.strategy, prefilter, variant, cell_model)
    doc = _clean({
        "name": name,
        "tuken_version": __version__,
        "strategy": result.strategy,
        "n": result.n,
        "n_valid": result.n_valid,
        "seeds": list(result.seeds),
        "cycle_length_s": len(result.runs[0].reference) if result.runs else None,
        "cell_model": cell_model,
        "cell_variant": {"options": opts, "prefilter_rad_s": 1.45 if prefilter is None else float(prefilter),
                         "cell": result.runs[0].cell_info if result.runs else {}},
        "strategy_options": dict(strategy_options or {}),
        "variant": variant,
        "workers": result.workers,
        "wall_s": result.wall_s,
        "stats": result.stats_dict(),
        "runs": [r.record() for r in result.runs],
    })
    path = d / f"{name}.json"
    path.write_text(json.dumps(doc, indent=1))
    return path


def load_campaign_results(name: str, directory=None) -> dict:
    """A cached campaign by name.

    Parameters
    ----------
    name : str
        ``"one-shot"``, ``"campaign_one-shot"``, ``"fixed_prefilter6.5"`` ... (see
        :func:`save_campaign_results`; ``.json`` may be given).
    directory : path, optional
        Default ``tuken/data/results``.

    Returns
    -------
    dict
        The stored document.

    Raises
    ------
    TypeError
        If ``name`` is not a non-empty string.
    FileNotFoundError
        Naming the cached campaigns, if there is no such file.
    """
    if not isinstance(name, str) or not name:
        raise TypeError("name must be a non-empty string")
    d = Path(directory) if directory is not None else RESULTS_DIR
    stem = name[:-5] if name.endswith(".json") else name
    if not stem.startswith("campaign_"):
        stem = "campaign_" + stem
    path = d / f"{stem}.json"
    if not path.exists():
        have = sorted(p.stem for p in d.glob("campaign_*.json")) if d.exists() else []
        raise FileNotFoundError(f"no cached campaign {stem!r} in {d}; cached: {', '.join(have) or 'none'}")
    return json.loads(path.read_text())
