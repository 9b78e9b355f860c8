"""Studies on the real drive (issue 25): fronts tuned there, held-out validation, verdicts.

``fosmc drive tune`` searches every compared controller on the combined
realistic PUMA 560 (torque and speed limits, encoders, noise, delay, model
error, payload, ×2 disturbance) over its gains, its chattering remedy and the
drive's estimator, with the same NSGA-II search, budget, Monte Carlo seeds and
objectives; ``fosmc drive validate`` runs the configurations chosen on the
fronts on fresh seeds and under conditions they were not tuned for, and
writes the page "What to deploy on a real PUMA 560".

Modules
-------
:mod:`fosmc.experiments.drive.space`
    Every controller's searched gains, remedy and estimator.
:mod:`fosmc.experiments.drive.trial`
    One trial's runs over the Monte Carlo seeds, and its scores.
:mod:`fosmc.experiments.drive.study`
    The NSGA-II study of each controller, on the study runner.
:mod:`fosmc.experiments.drive.fronts`
    Feasibility, fronts, convergence and the choices on them.
:mod:`fosmc.experiments.drive.summary`
    The search's data file, written and read.
:mod:`fosmc.experiments.drive.heldout`
    The held-out validation.
:mod:`fosmc.experiments.drive.verdicts`
    The paper's Case 2 claims and the practitioner's comparisons, on the real drive.
:mod:`fosmc.experiments.drive.noise`
    The verdicts' search-noise margins.
:mod:`fosmc.experiments.drive.recommend`
    Each rule's recommended controller, and a configuration in words.
:mod:`fosmc.experiments.drive.report`
    The page "What to deploy on a real PUMA 560".
:mod:`fosmc.experiments.drive.figure`
    The figure of the fronts.
:mod:`fosmc.experiments.drive.cli`
    The commands.
"""
