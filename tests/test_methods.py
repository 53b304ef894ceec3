"""The compared methods: one name each, the run carrying that name."""

from ptinto_opt.ground import load_terrain
from ptinto_opt.methods import COMPARED, run_method


def test_each_compared_method_runs_under_its_own_name():
    terrain = load_terrain("flat")
    for method in COMPARED:
        result = run_method(method, terrain, max_paces=2)
        assert result.method == method
        assert result.paces == 2 and len(result.trajectory) > 1
