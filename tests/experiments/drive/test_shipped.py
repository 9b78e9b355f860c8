"""The shipped real-drive data and the page made of it (issue 25)."""

from pathlib import Path

from fosmc.experiments.drive import fronts, noise, report, summary
from fosmc.experiments.drive.heldout import VARIANTS
from fosmc.experiments.drive.space import CONTROLLERS

ROOT = Path(__file__).resolve().parents[3]
COMMAND = "fosmc drive validate"


def test_the_shipped_search_covers_every_controller_at_the_issues_budget():
    data = summary.load_fronts()
    st = data["provenance"]["settings"]
    assert st["trials"] >= 1000 and st["seeds"] >= 4
    assert list(data["controllers"]) == list(CONTROLLERS)
    for name, c in data["controllers"].items():
        assert c["n_trials"] == st["trials"], name
        assert c["front"], name
        # the chosen points are points of the front, picked by their rule
        for rule, pick in c["chosen"].items():
            want = fronts.choose(c["front"], rule)
            assert (pick is None) == (want is None), (name, rule)
            if pick is not None:
                assert pick["trial"] == want["trial"], (name, rule)
                assert len(pick["metrics"]["seeds"]) == st["seeds"]


def test_the_shipped_held_out_rows_are_fresh_seeds_of_every_chosen_configuration():
    data, held = summary.load_fronts(), summary.load_heldout()
    assert held["seeds"] >= 16
    keys = {r["config"] for r in held["rows"]}
    for name, c in data["controllers"].items():
        for rule, pick in c["chosen"].items():
            if pick is not None:
                assert any(k.startswith(f"{name}/") for k in keys), (name, rule)
    assert len(held["rows"]) == len(keys) * len(VARIANTS)


def test_the_deploy_page_is_made_of_the_shipped_data():
    data, held = summary.load_fronts(), summary.load_heldout()
    repeats = summary.shipped_repeats()
    assert [r["provenance"]["settings"]["seed"] for r in repeats] == [1]
    data["verdicts"] = noise.with_noise(data["verdicts"], [data, *repeats])
    want = report.page(data, held["rows"], held["seeds"], COMMAND)
    got = (ROOT / "docs" / "deploy.md").read_text(encoding="utf-8")
    assert got == want, "docs/deploy.md is stale: run fosmc drive validate and copy deploy.md"


def test_the_repeat_differs_only_in_its_seed():
    a, (b,) = summary.load_fronts(), summary.shipped_repeats()
    sa, sb = a["provenance"]["settings"], b["provenance"]["settings"]
    assert {k for k in sa if sa[k] != sb[k]} == {"seed"}
    assert a["provenance"]["spaces"] == b["provenance"]["spaces"]
    # another seed, another search: its fronts are not the first one's
    assert a["controllers"]["STA"]["front"] != b["controllers"]["STA"]["front"]
