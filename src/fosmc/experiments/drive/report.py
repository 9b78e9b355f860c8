"""The page "What to deploy on a real PUMA 560": recommendations, fronts, held-out table, verdicts.

:func:`page` writes the markdown from the search's data and the held-out rows
(the recommendations of :mod:`~fosmc.experiments.drive.recommend`; the figure
of :mod:`~fosmc.experiments.drive.figure`).
"""

from __future__ import annotations

import math
from typing import Any

from ..realism import conditions as cd
from ..realism.sources import TORQUE_LIMITS
from .fronts import REFERENCE, RULES
from .heldout import VARIANTS
from .recommend import config_key, describe, heldout_index, recommend, remedy, steadiest

__all__ = ["CONVERGED", "page"]

CONVERGED = 0.05  # a front whose hypervolume moved less in its second half is converged


def _g(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and not math.isfinite(x):
        return "∞" if x > 0 else "NaN"
    return f"{x:.3g}" if isinstance(x, float) else str(x)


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


def _heldout_notes(rows: list[dict], configs: list[str]) -> list[str]:
    """What the held-out table says across conditions: where all fail, and the steadiest."""
    idx = heldout_index(rows)
    out = []
    failed = [v for v in VARIANTS[1:]
              if all(idx.get((k, v.key), {}).get("status") != "ok" for k in configs)]  # fmt: skip
    if any(v.key == "dist_x5" for v in failed):
        rs = [idx[(k, "dist_x5")] for k in configs if (k, "dist_x5") in idx]
        n = max(r.get("n_diverged", 0) for r in rs)
        fewer = [f"{r['config']} ({r.get('n_diverged', 0)} of {n})" for r in rs
                 if r.get("n_diverged", 0) < n]  # fmt: skip
        t = min(r.get("t_diverged_first", math.inf) for r in rs)
        peak = 5 * 20.5
        speed = math.asin(TORQUE_LIMITS[0] / peak)
        out.append(
            "- Under τ_f, τ_d ×5 every configuration diverges on every seed"
            + (f" but {', '.join(fewer)}" if fewer else "")
            + f", the first at {t:.3g} s: joint 1's τ_d = 5 × 20.5 sin(q̇1) N m pushes the way "
            f"the joint moves and reaches its torque limit, {TORQUE_LIMITS[0]:.1f} N m, at "
            f"q̇1 = asin({TORQUE_LIMITS[0]:.1f} / {peak:.1f}) = {speed:.2f} rad/s; once the "
            "joint moves faster, the drive cannot stop it.")  # fmt: skip
    ranked, others = steadiest(rows, configs)
    if ranked:
        (k0, w0), rest, (kl, wl) = ranked[0], ranked[1:4], ranked[-1]
        out.append(
            f"- Over the other conditions ({', '.join(v.label for v in others)}), the steadiest "
            f"configuration is {k0} (its RMS at most × {w0:.3g} its tuned one), then "
            f"{', '.join(f'{k} (× {w:.3g})' for k, w in rest)}; the least steady is {kl} "
            f"(× {wl:.3g}).")  # fmt: skip
    return out


def _target_growth(ranked: list[tuple[str, float]], met: list[str]) -> str:
    grown = ", ".join(f"× {w:.3g} ({k})" for k, w in ranked if k in met)
    return f"The configurations that meet the target grow {grown}." if grown else ""


def _minutes(seconds: float | None) -> str:
    if seconds is None:
        return "time not recorded"
    return f"{seconds:.0f} s ({seconds / 60:.0f} min)"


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
    idx = heldout_index(heldout)
    L: list[str] = ["# What to deploy on a real PUMA 560", ""]
    L += [
        "The drive: "
        + cond.describe().replace(
            f"q̇ = difference low-passed at {cond.cutoff:g} Hz",
            "q̇ (and q̈) from the estimator searched",
        )
        + f" (Case 2's reference and disturbance; `fosmc realism`'s `{cond.key}` condition).",
        "",
        f"The search: every controller tuned by the same NSGA-II search (population "
        f"{st['population']}), {st['trials']} trials each, over its gains, its chattering "
        f"remedy and the drive's estimator (filtered difference, Levant's differentiator, a "
        f"Kalman filter per joint); each trial run on the same {st['seeds']} seeds (common "
        f"random numbers: model error, payload, noise). Objectives, all the worst seed's: "
        f"steady RMS error (rad), steady chattering (N m/s) and time in saturation over the "
        f"run (s). Every trial's start-up chattering is bounded by "
        f"{data['bound']:.3g} N m/s (1.1 times the paper's AFoFxNTSM on the same seeds). "
        f"Searched by `{prov['command']}` on {prov['date']}: {_minutes(prov.get('wall_seconds'))} "
        "on this machine's 2 cores.",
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
        "| objective | controller | estimator and remedy | search (worst seed) | "
        "held-out (mean) | held-out worst seed |",
        "|---|---|---|---|---|---|",
    ]
    rec = recommend(data)
    gains_lines = []
    for rule, pick in rec.items():
        if pick is None:
            L.append(f"| {RULES[rule][0]} | none: no front point meets the bounds | | | | |")
            continue
        name, r = pick
        _, gains = describe(name, r["params"])
        gains_lines.append(f"- {RULES[rule][0]}: {name} (trial {r['trial']}), {gains}.")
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
            f"| {RULES[rule][0]} | {name} | {remedy(name, r['params'])} | "
            f"{m['rms_steady_worst']:.3g} / "
            f"{m['chattering_steady_worst']:.3g} / {m['saturated_seconds_worst']:.3g} | "
            f"{_cell(h)} | {worst} |"
        )
    if gains_lines:
        L += [
            "",
            "Their gains (the searched ones; every other is the law's default):",
            "",
            *gains_lines,
        ]
    met = [k for k in _configs(heldout) if _meets(idx.get((k, "tuned")))]
    ranked, _ = steadiest(heldout, _configs(heldout))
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
    if ranked:
        k0, w0 = ranked[0]
        h0 = idx[(k0, "tuned")]
        L += ["", "### Away from the tuning", "",
              f"A configuration is only as good as its worst condition. Over the held-out "
              f"conditions (below), the steadiest is {k0}: its RMS grows at most × {w0:.3g} "
              f"(as tuned, on fresh seeds: {_cell(h0)}). "
              + _target_growth(ranked, met)]  # fmt: skip
    conv = {n: c["convergence"]["relative"] for n, c in data["controllers"].items()}
    loose = [f"{n} {v:.0%}" for n, v in conv.items() if not v < CONVERGED]
    L += [
        "",
        "### Convergence",
        "",
        f"A front counts as converged if the second half of its trials moved its hypervolume "
        f"(log space) by less than {CONVERGED:.0%}. "
        + (
            f"Not converged at {st['trials']} trials: {', '.join(loose)}. Their fronts, and "
            "every choice and verdict read off them, may still move with more trials; the "
            "search noise of the verdicts measures by how much."
            if loose
            else f"Every front is converged at {st['trials']} trials."
        ),
    ]
    L += [
        "",
        "## Each controller's front",
        "",
        "| controller | trials | feasible | diverged | front | front after half | ε (decades) "
        "| hypervolume moved in the second half "
        "| estimators on the front (difference/Levant/Kalman) | least chattering at RMS <= "
        "reference | least RMS at chattering <= reference / 10 | points on a box's "
        "non-physical end |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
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
            f"{c['convergence']['relative']:.1%} | "
            f"{e['difference']}/{e['levant']}/{e['kalman']} | {sm} | {tm} | {bs} |"
        )
    L += [
        "",
        "Each controller's front, worst seed: steady RMS against steady chattering, coloured "
        "by the time saturated; the star is the reference row, the dashed line 10 times "
        "less chattering than it.",
        "",
        "![fronts](figures/drive_fronts.png)",
        "",
    ]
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
    L += ["", *_heldout_notes(heldout, configs)]
    L += [
        "",
        "## Verdicts on the real drive",
        "",
        "The rule of the ideal arm: each controller's best value among its feasible trials "
        "within the budget of AFoFxNTSM's paper gains, here on the real drive (its start "
        "trial: the paper's gains with the 50 Hz filtered difference; the other two "
        "objectives' worst-seed values, + 10 %); the claim holds if A's is lower by more "
        "than 10 %. The ideal arm's column applies the same rule to the shipped fair fronts "
        "(steady window, the paper gains' budget there); the findings page's verdicts read "
        "the paper's own window. The search noise is the factor by which either "
        "controller's best value at that budget moved between the search and its repeat "
        "with another seed (its samplers' and its Monte Carlo seeds): a ratio within it is "
        "the search's, not the controllers'. The robustness recomputes each verdict with "
        "half the trials, the mean over seeds, a slack of 5 % and 20 %, issue 25's "
        "reference row as the budget, and at every budget of the two searches (the share "
        "each controller wins).",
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
    changed = [v for v in data.get("verdicts", [])
               if v["values"].get("ideal_arm") not in (None, v["verdict"])]  # fmt: skip
    if changed:
        L += [
            "",
            "What the two controllers of each changed verdict use on the real drive "
            "(the point of each front chosen at the reference row's budget, 'accurate'):",
            "",
        ]
        for v in changed:
            parts = []
            for side in ("a", "b"):
                name = v["values"][side]
                pick = data["controllers"][name]["chosen"].get("accurate")
                parts.append(f"{name}: " + ("no point within the budget" if pick is None
                                            else remedy(name, pick["params"])))  # fmt: skip
            L.append(f"- {v['claim']}: " + "; ".join(parts) + ".")
    L += [
        "",
        "## Reproduce",
        "",
        f"- the fronts: `{prov['command']}` ({_minutes(prov.get('wall_seconds'))} on 2 "
        "cores; `--scheduler tcp://HOST:PORT` runs the same studies on a Dask cluster, with "
        "identical fronts for identical seeds);",
        f"- the held-out validation and this page: `{command}`.",
        "",
    ]
    return "\n".join(L)
