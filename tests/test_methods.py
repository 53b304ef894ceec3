"""The compared methods: one name each, the run carrying that name."""

from ptinto_opt.planners.methods import COMPARED, run_method
from ptinto_opt.terrain.ground import load_terrain


def test_each_compared_method_runs_under_its_own_name():
    terrain = load_terrain("flat")
    for method in COMPARED:
        result = run_method(method, terrain, max_paces=2)
        assert result.method == method
        assert result.paces == 2 and len(result.trajectory) > 1
