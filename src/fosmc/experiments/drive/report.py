"""The page "What to deploy on a real PUMA 560": recommendations, fronts, held-out table, verdicts.

:func:`recommend` picks, for each rule of :data:`~fosmc.experiments.drive.fronts.RULES`,
the controller whose chosen point is best by the rule; :func:`page` writes the
markdown from the search's data and the held-out rows; :func:`fronts_figure`
draws every controller's front.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..._io import atomic_savefig
from ..realism import conditions as cd
from .fronts import REFERENCE, RULES
from .heldout import VARIANTS

__all__ = ["describe", "fronts_figure", "page", "recommend"]


def _g(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and not math.isfinite(x):
        return "∞" if x > 0 else "NaN"
    return f"{x:.3g}" if isinstance(x, float) else str(x)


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
        f"{k} = {v:.4g}" for k, v in params.items() if k != "estimator" and not k.startswith("est_")
    )
    return est, gains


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


def _heldout_index(rows: list[dict]) -> dict[tuple[str, str], dict]:
    return {(r["config"], r["variant"]): r for r in rows}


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


def _meets(r: dict | None) -> bool:
    ref = REFERENCE
    return (
        r is not None
        and r["status"] == "ok"
        and r["chattering_steady_mean"] <= ref["chattering_steady"] / 10
        and r["rms_steady_mean"] <= ref["rms_steady"]
        and r["saturated_seconds_mean"] < ref["saturated_seconds"]
    )


def _cell(r: dict | None) -> str:
    if r is None:
        return "—"
    if r["status"] != "ok":
        return f"{r.get('n_diverged', '?')} diverged"
    return (
        f"{r['rms_steady_mean']:.3g} / {r['chattering_steady_mean']:.3g} / "
        f"{r['saturated_seconds_mean']:.3g}"
    )


def _configs(rows: list[dict]) -> list[str]:
    out: list[str] = []
    for r in rows:
        if r["config"] not in out:
            out.append(r["config"])
    return out


def page(data: dict, heldout: list[dict], seeds: int, command: str) -> str:
    """The markdown page.

    Parameters
    ----------
    data : dict
        The search's data.
    heldout : list of dict
        :func:`~fosmc.experiments.drive.heldout.validate`'s rows.
    seeds : int
        Fresh seeds of the validation.
    command : str
        The command that wrote the held-out rows.

    Returns
    -------
    str
    """
    prov = data["provenance"]
    st = prov["settings"]
    cond = cd.condition(st["condition"])
    idx = _heldout_index(heldout)
    L: list[str] = ["# What to deploy on a real PUMA 560", ""]
    L += [
        f"The drive: {cond.describe()} (Case 2's reference and disturbance; "
        f"`fosmc realism`'s `{cond.key}` condition).",
        "",
        f"The search: every controller tuned by the same NSGA-II search (population "
        f"{st['population']}), {st['trials']} trials each, over its gains, its chattering "
        f"remedy and the drive's estimator (filtered difference, Levant's differentiator, a "
        f"Kalman filter per joint); each trial run on the same {st['seeds']} seeds (common "
        f"random numbers: model error, payload, noise). Objectives, all the worst seed's: "
        f"steady RMS error (rad), steady chattering (N m/s) and time in saturation over the "
        f"run (s). Every trial's start-up chattering is bounded by "
        f"{data['bound']:.3g} N m/s (1.1 times the paper's AFoFxNTSM on the same seeds). "
        f"Searched by `{prov['command']}` on {prov['date']} in "
        f"{_g(prov.get('wall_seconds'))} s on this machine's 2 cores.",
        "",
    ]
    ref = REFERENCE
    L += [
        "## Recommendations",
        "",
        f"The reference row is issue 25's best combined-realistic row (tuned AFoFxNTSM): "
        f"{ref['rms_steady']:.3g} rad, {ref['chattering_steady']:.3g} N m/s, "
        f"{ref['saturated_seconds']:.3g} s saturated. Held-out: the mean over {seeds} fresh "
        "seeds (none of the search's), as steady RMS (rad) / steady chattering (N m/s) / "
        "time saturated (s).",
        "",
        "| objective | controller | estimator | gains and remedy | search (worst seed) | "
        "held-out (mean) | held-out worst seed |",
        "|---|---|---|---|---|---|---|",
    ]
    rec = recommend(data)
    for rule, pick in rec.items():
        if pick is None:
            L.append(f"| {RULES[rule][0]} | none: no front point meets the bounds | | | | | |")
            continue
        name, r = pick
        est, gains = describe(name, r["params"])
        m = r["metrics"]
        h = idx.get((config_key(heldout, name, rule) or "", "tuned"))
        worst = (
            "—"
            if h is None or h["status"] != "ok"
            else (
                f"{h['rms_steady_worst']:.3g} / {h['chattering_steady_worst']:.3g} / "
                f"{h['saturated_seconds_worst']:.3g}"
            )
        )
        L.append(
            f"| {RULES[rule][0]} | {name} | {est} | {gains} | {m['rms_steady_worst']:.3g} / "
            f"{m['chattering_steady_worst']:.3g} / {m['saturated_seconds_worst']:.3g} | "
            f"{_cell(h)} | {worst} |"
        )
    met = [k for k in _configs(heldout) if _meets(idx.get((k, "tuned")))]
    L += [
        "",
        "### The issue's target",
        "",
        "At least 10 times less steady chattering than the reference row "
        f"(<= {ref['chattering_steady'] / 10:.3g} N m/s), with no worse steady RMS "
        f"(<= {ref['rms_steady']:.3g} rad) and less time saturated "
        f"(< {ref['saturated_seconds']:.3g} s), on the held-out seeds (mean): "
        + (
            f"met by {', '.join(met)}."
            if met
            else "met by no configuration. The fronts show why: the column 'least RMS at "
            "chattering <= reference / 10' below is each controller's best steady RMS at "
            "that chattering on its front."
        ),
    ]
    L += [
        "",
        "## Each controller's front",
        "",
        "| controller | trials | feasible | diverged | front | front after half | ε (decades) "
        "| estimators on the front (difference/Levant/Kalman) | least chattering at RMS <= "
        "reference | least RMS at chattering <= reference / 10 | points on a box's "
        "non-physical end |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, c in data["controllers"].items():
        e = c["estimators_on_front"]
        s = c["chosen"].get("smooth")
        t = c["chosen"].get("target")
        sm = "none" if s is None else f"{s['metrics']['chattering_steady_worst']:.3g} N m/s"
        tm = "none" if t is None else f"{t['metrics']['rms_steady_worst']:.3g} rad"
        bs = ", ".join(f"{k} {v:.0%}" for k, v in c["bound_share"].items() if v >= 0.05) or "<5 %"
        L.append(
            f"| {name} | {c['n_trials']} | {c['n_feasible']} | {c['n_diverged']} | "
            f"{len(c['front'])} | {c['front_half']} | {c['convergence']['epsilon']:.3g} | "
            f"{e['difference']}/{e['levant']}/{e['kalman']} | {sm} | {tm} | {bs} |"
        )
    L += ["", "![fronts](figures/drive_fronts.png)", ""]
    configs = sorted(
        {r["config"] for r in heldout}, key=lambda k: [r["config"] for r in heldout].index(k)
    )
    L += [
        "## Held-out validation",
        "",
        f"Each configuration on {seeds} fresh seeds, as tuned and under conditions it was "
        "not tuned for: mean steady RMS (rad) / chattering (N m/s) / time saturated (s), "
        "or the number of seeds that diverged.",
        "",
        "| configuration | " + " | ".join(v.label for v in VARIANTS) + " |",
        "|---|" + "---|" * len(VARIANTS),
    ]
    for k in configs:
        L.append(f"| {k} | " + " | ".join(_cell(idx.get((k, v.key))) for v in VARIANTS) + " |")
    L += [
        "",
        "What each loses away from its tuning: the held-out mean steady RMS / chattering "
        "under each condition over those as tuned (× 1: nothing lost; above 1: worse).",
        "",
        "| configuration | " + " | ".join(v.label for v in VARIANTS[1:]) + " |",
        "|---|" + "---|" * (len(VARIANTS) - 1),
    ]
    for k in configs:
        base = idx.get((k, "tuned"))
        cells = []
        for v in VARIANTS[1:]:
            r = idx.get((k, v.key))
            if base is None or r is None or base["status"] != "ok" or r["status"] != "ok":
                cells.append("diverged" if r is not None and r["status"] != "ok" else "—")
            else:
                cells.append(
                    f"× {r['rms_steady_mean'] / base['rms_steady_mean']:.3g} / "
                    f"× {r['chattering_steady_mean'] / base['chattering_steady_mean']:.3g}"
                )
        L.append(f"| {k} | " + " | ".join(cells) + " |")
    L += [
        "",
        "## Verdicts on the real drive",
        "",
        "The same rule on both drives: at every budget of either controller's trials, "
        "each one's best value within it (10 % slack; ties within 10 %). The ideal arm's "
        "column applies it to the shipped fair fronts (steady window); the findings page's "
        "verdicts read the paper's own budget and window. The search noise is the largest "
        "factor by which either controller's front moved, at a shared budget, between the "
        "search and its repeat with another seed (its sampler's and its Monte Carlo "
        "seeds): a ratio within it is the search's, not the controllers'.",
        "",
        "| claim | real drive | ideal arm (same rule) | changed | measured | search noise "
        "| robustness |",
        "|---|---|---|---|---|---|---|",
    ]
    for v in data.get("verdicts", []):
        ideal = v["values"].get("ideal_arm")
        changed = "—" if ideal is None else ("yes" if ideal != v["verdict"] else "no")
        noise = v.get("search_noise")
        before = v.get("verdict_before_noise")
        verdict = v["verdict"] + (f" (else {before})" if before else "")
        L.append(
            f"| {v['claim']} | {verdict} | {ideal or '—'} | {changed} | {v['measured']} | "
            f"{'—' if noise is None else f'× {_g(float(noise))}'} | {v['robustness_summary']} |"
        )
    L += [
        "",
        "## Reproduce",
        "",
        f"- the fronts: `{prov['command']}` (about {_g(prov.get('wall_seconds'))} s on 2 "
        "cores; `--scheduler tcp://HOST:PORT` runs the same studies on a Dask cluster, with "
        "identical fronts for identical seeds);",
        f"- the held-out validation and this page: `{command}`.",
        "",
    ]
    return "\n".join(L)


def fronts_figure(data: dict, path: str | Path) -> Path:
    """Every controller's front: worst-seed steady RMS against chattering, coloured by saturation.

    Parameters
    ----------
    data : dict
        The search's data.
    path : path
        The figure's file.

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(data["controllers"])
    fig, axes = plt.subplots(
        1,
        len(names),
        figsize=(2.9 * len(names) + 1.0, 3.4),
        sharex=True,
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    ref = data["reference"]
    for ax, name in zip(axes[0], names, strict=True):
        pts = data["controllers"][name]["front"]
        x = np.array([p["metrics"]["chattering_steady_worst"] for p in pts])
        y = np.array([p["metrics"]["rms_steady_worst"] for p in pts])
        c = np.array([max(p["metrics"]["saturated_seconds_worst"], 1e-4) for p in pts])
        if len(pts):
            sc = ax.scatter(x, y, c=np.log10(c), s=10, cmap="viridis", vmin=-4, vmax=1.3)
        ax.plot([ref["chattering_steady"]], [ref["rms_steady"]], "r*", ms=10, label="reference")
        ax.axvline(ref["chattering_steady"] / 10, color="r", lw=0.7, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("steady chattering, N m/s")
    axes[0][0].set_ylabel("steady RMS, rad (worst seed)")
    axes[0][0].legend(fontsize=7, loc="lower left")
    if any(data["controllers"][n]["front"] for n in names):
        fig.colorbar(sc, ax=axes[0].tolist(), label="log10 time saturated, s", shrink=0.9, pad=0.01)
    out = atomic_savefig(fig, Path(path), dpi=110)
    plt.close(fig)
    return out
