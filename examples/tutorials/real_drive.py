"""Tune controllers on your own robot's real drive, then check them on fresh seeds.

Run:  python examples/tutorials/real_drive.py [--quick] [--out DIR]

The study of the page "What to deploy on a real PUMA 560", on another arm and
drive: a two-link planar arm with an unknown payload, torque limits, 16-bit
encoders behind a 50:1 gear, position noise and one sample of delay. Each
trial is a controller's gains and the drive's estimator (a filtered difference,
Levant's differentiator or a Kalman filter), run on the same seeds (common
random numbers); NSGA-II minimises the worst seed's steady RMS, chattering and
time in saturation. ``make_runs`` is all that knows the arm and the drive.
``--quick`` (or FOSMC_TUTORIAL_QUICK=1) runs 12 trials of 2 seeds over 2 s
with the Kalman filter only, instead of 200 trials of 4 seeds over 5 s with
all three estimators.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
from _options import parser

from fosmc import robots, scenarios, sim
from fosmc.experiments.drive import fronts, space, study, trial
from fosmc.sim.many import Run

RESOLUTION = 2 * np.pi / (65536 * 50)  # rad at the joint: 16-bit encoder, 50:1 gear
NOISE = 2e-5  # rad, σ of the position noise
TAU_MAX = np.array([40.0, 15.0])  # N m, the drive's limits
NAMES = ("STA", "ComputedTorquePD")


def make_runs(name: str, params: dict, seeds: list[int], horizon: float) -> list[Run]:
    """One run per seed: the seed draws the payload (unknown to the model) and the noise."""
    ctrl, _ = space.build(name, params)
    est = space.estimator(params, 1e-3, resolution=RESOLUTION, noise=NOISE)
    sensor = sim.Sensor(resolution=RESOLUTION, estimator=est)
    out = []
    for s in seeds:
        rng = np.random.default_rng(s)
        arm = robots.TwoLinkPlanar(m2=1.0 + rng.uniform(0.0, 0.5))  # up to 0.5 kg more
        drive = sim.Drive(
            tau_max=TAU_MAX,
            sensor=sensor,
            noise=(NOISE, 0.0),
            delay=1,
            seed=int(rng.integers(0, 2**32 - 1)),
        )
        sc = scenarios.joint_sinusoid(2, amplitude=0.4, period=4.0, horizon=horizon)
        out.append(
            Run(
                arm, ctrl, sc, nominal=robots.TwoLinkPlanar(), drive=drive, dt=1e-4, control_dt=1e-3
            )
        )
    return out


def main() -> None:
    args = parser(__doc__).parse_args()
    quick = args.quick
    st = trial.DriveSettings(
        trials=12 if quick else 200,
        population=5 if quick else 20,
        seeds=2 if quick else 4,
        horizon=2.0 if quick else 5.0,
    )
    kinds = ("kalman",) if quick else space.ESTIMATORS
    runs_of = partial(make_runs, horizon=st.horizon)
    print(
        "| controller | feasible | front | least RMS, rad | its chattering, N m/s "
        "| estimator | fresh seeds: RMS, rad |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in NAMES:
        spec = study.StudySpec(0, st.seed + space.CONTROLLERS.index(name), name, math.inf)
        recs = study.run_study(spec, st, make_runs=runs_of, estimators=kinds, threads=2)
        front = fronts.front(recs)
        best = min(front, key=lambda r: r["metrics"]["rms_steady_worst"])
        fresh = trial.seeds_of(st.seed, 8, offset=1)  # none of the search's seeds
        held = trial.simulate_trials(runs_of(name, best["params"], fresh), 8, st.t_w, 2)[0]
        m = best["metrics"]
        print(
            f"| {name} | {sum(fronts.feasible(r) for r in recs)} of {len(recs)} | "
            f"{len(front)} | {m['rms_steady_worst']:.3g} | {m['chattering_steady_worst']:.3g} "
            f"| {best['params']['estimator']} | {held.get('rms_steady_mean', math.nan):.3g} "
            f"(worst {held.get('rms_steady_worst', math.nan):.3g}) |"
        )


if __name__ == "__main__":
    main()
