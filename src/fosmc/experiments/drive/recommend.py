"""What a front recommends: each rule's best controller, and a configuration in words."""

from __future__ import annotations

import math

from .fronts import RULES
from .heldout import VARIANTS

__all__ = ["config_key", "describe", "heldout_index", "recommend", "remedy", "steadiest"]


def describe(name: str, params: dict) -> tuple[str, str]:
    """A configuration's estimator and its gains, in words.

    Parameters
    ----------
    name : str
        The controller.
    params : dict
        Its trial's values.

    Returns
    -------
    (str, str)
        The estimator (with its parameter), and the gains and remedy.
    """
    kind = params.get("estimator", "difference")
    est = {
        "difference": f"filtered difference, {params.get('est_cutoff', 0):.3g} Hz",
        "levant": f"Levant RED, L = {params.get('est_lipschitz', 0):.3g} rad/s³",
        "kalman": f"Kalman, S = {params.get('est_process', 0):.3g} rad²/s⁵",
    }[kind]
    gains = ", ".join(
        f"{k} = {v:.6g}" for k, v in params.items() if k != "estimator" and not k.startswith("est_")
    )
    return est, gains


def remedy(name: str, params: dict) -> str:
    """A configuration's estimator and chattering remedy, in words.

    Parameters
    ----------
    name : str
        The controller.
    params : dict
        Its trial's values.

    Returns
    -------
    str
    """
    est, _ = describe(name, params)
    if name == "ATDENTSM":
        cut = params.get("tde_cutoff", math.inf)
        tde = "no TDE filter" if cut >= 500.0 else f"TDE low-pass at {cut:.3g} Hz"
        return f"{est}, {tde}, boundary layer φ = {params.get('phi', 0):.3g}"
    if "phi" in params:
        phi = params["phi"]
        return f"{est}, " + ("sign(s)" if phi <= 1e-7 else f"boundary layer φ = {phi:.3g}")
    return est


def recommend(data: dict) -> dict[str, tuple[str, dict] | None]:
    """Per rule, the controller whose chosen point is best by it, and that point.

    Parameters
    ----------
    data : dict
        The search's data (:func:`~fosmc.experiments.drive.summary.load_fronts`).

    Returns
    -------
    dict
        Rule -> (controller, record), or None if no controller has a point within its bounds.
    """
    out: dict[str, tuple[str, dict] | None] = {}
    for rule, (_, key, _) in RULES.items():
        picks = [
            (n, c["chosen"][rule])
            for n, c in data["controllers"].items()
            if c["chosen"].get(rule) is not None
        ]
        out[rule] = min(picks, key=lambda p: p[1]["metrics"][key]) if picks else None
    return out


def config_key(rows: list[dict], name: str, rule: str) -> str | None:
    """The held-out configuration of ``name`` chosen by ``rule`` (``"NAME/rule+rule"``).

    Parameters
    ----------
    rows : list of dict
        The held-out rows.
    name, rule : str
        The controller and the rule.

    Returns
    -------
    str or None
    """
    for r in rows:
        head, _, rules = r["config"].partition("/")
        if head == name and rule in rules.split("+"):
            return r["config"]
    return None


def heldout_index(rows: list[dict]) -> dict[tuple[str, str], dict]:
    """The held-out rows by (configuration, variant).

    Parameters
    ----------
    rows : list of dict
        The held-out rows.

    Returns
    -------
    dict
    """
    return {(r["config"], r["variant"]): r for r in rows}


def steadiest(rows: list[dict], configs: list[str]) -> tuple[list[tuple[str, float]], list]:
    """The configurations by their worst loss of RMS over the held-out conditions.

    The conditions in which every configuration diverges on some seed are left out;
    a configuration that diverges in another is left out too.

    Parameters
    ----------
    rows : list of dict
        The held-out rows.
    configs : list of str
        The configurations.

    Returns
    -------
    (list of (str, float), list of Variant)
        (configuration, largest held-out mean RMS over its tuned one), steadiest first;
        and the conditions counted.
    """
    idx = heldout_index(rows)
    failed = [v for v in VARIANTS[1:]
              if all(idx.get((k, v.key), {}).get("status") != "ok" for k in configs)]  # fmt: skip
    others = [v for v in VARIANTS[1:] if v not in failed]
    worst = {}
    for k in configs:
        base = idx.get((k, "tuned"))
        rs = [idx.get((k, v.key)) for v in others]
        if base is None or base["status"] != "ok" or any(r is None or r["status"] != "ok"
                                                         for r in rs):  # fmt: skip
            continue
        worst[k] = max(r["rms_steady_mean"] / base["rms_steady_mean"] for r in rs)
    return sorted(worst.items(), key=lambda kv: kv[1]), others
