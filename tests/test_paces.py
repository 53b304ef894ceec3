"""The pace loop every method shares: its stop rules, in their order."""

from __future__ import annotations

from ptinto_opt.planners.paces import PaceEnd, StopRules, run_paces


def _walk(ends):
    """A pace function returning ``ends`` in turn."""
    it = iter(ends)
    return lambda n: next(it)


def test_the_goal_ends_the_run_at_the_end_of_the_pace_that_reaches_it():
    end = run_paces(_walk([PaceEnd(1.0), PaceEnd(2.0), PaceEnd(3.5)]), StopRules(3.0, 10))
    assert end.status == "reached" and end.paces == 3 and "end of pace 3" in end.reason


def test_a_goal_already_reached_takes_no_pace():
    end = run_paces(_walk([]), StopRules(3.0, 10), first=5, start_x=4.0)
    assert end.status == "reached" and end.paces == 4 and "before the first pace" in end.reason


def test_two_short_paces_in_a_row_block_the_run_but_the_goal_comes_first():
    short = [PaceEnd(1.0, short=True), PaceEnd(1.0, short=True)]
    blocked = run_paces(_walk(short), StopRules(5.0, 10))
    assert blocked.status == "blocked" and blocked.paces == 2
    assert "2 paces in a row advanced less than one Step" in blocked.reason
    reached = run_paces(_walk([PaceEnd(1.0, short=True), PaceEnd(5.0, short=True)]),
                        StopRules(5.0, 10))
    assert reached.status == "reached" and reached.short == 2


def test_the_short_count_goes_on_across_calls():
    end = run_paces(_walk([PaceEnd(1.0, short=True)]), StopRules(None, 1), short=1)
    assert end.status == "blocked"
    fresh = run_paces(_walk([PaceEnd(1.0, short=True)]), StopRules(None, 1), short=0)
    assert fresh.status == "paces_exhausted" and fresh.short == 1


def test_a_method_with_its_own_impasse_rule_has_no_short_limit():
    shorts = [PaceEnd(1.0, short=True)] * 3
    end = run_paces(_walk(shorts), StopRules(None, 3, short_limit=None, where=" (L:2)"))
    assert end.status == "paces_exhausted" and end.reason.endswith("(L:2)")
    assert end.reason.startswith("3 paces done")


def test_a_blocked_pace_ends_the_run_with_its_reason_and_is_timed():
    seen = []
    end = run_paces(_walk([PaceEnd(1.0), PaceEnd(1.5, blocked="no way on")]),
                    StopRules(9.0, 10), progress=seen.append)
    assert (end.status, end.reason, end.paces) == ("blocked", "no way on", 2)
    assert seen == [1, 2] and len(end.pace_times) == 2


def test_one_pace_is_named_in_the_singular():
    end = run_paces(_walk([PaceEnd(1.0)]), StopRules(9.0, 1))
    assert end.reason.startswith("1 pace done")
