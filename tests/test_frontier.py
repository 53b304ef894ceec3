"""The frontier benchmark runs headless end to end on a tiny setting."""

import csv

import pytest

from benchmarks import frontier


@pytest.mark.slow
def test_a_tiny_frontier_run_writes_its_table_runs_and_plot_with_every_verdict(tmp_path):
    out = tmp_path / "frontier.md"
    assert frontier.main(["--seeds", "1", "--values", "20", "--amps", "30",
                          "--methods", "optimised", "--jobs", "1", "--out", str(out)]) == 0
    rows = list(csv.DictReader(out.with_suffix(".csv").open()))
    assert len(rows) == len(frontier.FAMILIES) + 1  # one per family, one random seed
    assert all(r["status"] in frontier.VERDICTS and r["reason"] for r in rows)
    random_row = next(r for r in rows if r["family"] == "random")
    assert random_row["terrain"] == "random:1:20x10:30"
    text = out.read_text()
    assert "| step-down | 20 | - | 1 | 100% |" in text  # the 20 cm step-down is crossed
    assert "| random | 30 | 1-1 | 1 |" in text
    assert out.with_suffix(".png").stat().st_size > 1000


def test_the_limit_of_a_family_is_its_largest_crossing_and_the_first_report_that_says_no():
    def row(value, status, ok=True, reason="r"):
        return {"family": "bump", "value_cm": value, "method": "optimised", "status": status,
                "checker_ok": ok, "reason": reason}

    rows = [row(10, "reached"), row(20, "reached"), row(30, "blocked", reason="a | b"),
            row(40, "reached", ok=False), row(50, "reached")]
    table = "\n".join(frontier.limits(rows))
    # 50 crossed after 30 failed: the largest crossed, and 30 the first not crossed.
    assert "| bump | optimised | 50 | 30 | blocked | a / b |" in table
    refused = [row(10, "reached"), row(20, "check_failed", ok=False)]
    assert "| bump | optimised | 10 | 20 | check_failed |" in "\n".join(frontier.limits(refused))
    assert frontier.limits([]) == []


def test_the_verdict_table_times_every_run_that_does_not_reach(tmp_path):
    from benchmarks import verdicts

    path = tmp_path / "frontier.csv"
    path.write_text("family,value_cm,seeds,terrain,method,status\n"
                    "step-up,40,-,step-up:40,optimised,reached\n"
                    "step-up,50,-,step-up:50,optimised,blocked\n"
                    "step-up,50,-,step-up:50,baseline,blocked\n", encoding="utf-8")
    assert verdicts.not_reached(path) == ["step-up:50"]
    rows = [{"terrain": t, "status": st, "paces": 3, "wall_s": w, "solves": 9,
             "widened": True} for t, st, w in (("a", "blocked", 40.0), ("b", "blocked", 4.0),
                                               ("c", "impassable", 2.0), ("d", "reached", 99.0))]
    md = verdicts.table(rows, "python benchmarks/verdicts.py")
    assert "Runs that did not reach: 3 of 4" in md
    assert "longest 40.0 s (target <= 30 s: NOT met), median 4.0 s (target <= 10 s: met)" in md
    assert "| a | blocked | 3 | 40.0 | 9 | yes | no |" in md
    assert "| d | reached | 3 | 99.0 | 9 | yes |  |" in md
