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
