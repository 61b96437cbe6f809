"""The execution core's stop reasons and planner codes are the constants of the .srv files."""

from __future__ import annotations

from amslam_interaction import execution
from amslam_msgs.srv import Execute, PlanToObject


def test_stop_reasons_are_the_execute_constants() -> None:
    codes = Execute.Response
    assert (execution.DONE, execution.FAILURES, execution.STEPS, execution.ERROR) == (
        codes.STOP_DONE, codes.STOP_FAILURES, codes.STOP_STEPS, codes.STOP_ERROR)


def test_the_planner_code_the_phase_acts_on_is_the_plan_to_object_constant() -> None:
    assert execution.NOT_OBSERVED == PlanToObject.Response.NOT_OBSERVED
