import subprocess
import sys
import threading

from instructo.robot.actions import ThreadedGoalHandle
from instructo.robot.interface import GoalStatus


def test_goal_lifecycle_and_result_wait():
    handle = ThreadedGoalHandle(goal="g", server="cartesian")
    assert handle.status is GoalStatus.PENDING and handle.result(timeout=0) is None
    handle.start()
    threading.Timer(0.05, lambda: handle.succeed(value=42)).start()
    result = handle.result(timeout=2)
    assert result is not None and result.succeeded and result.value == 42
    handle.abort("too late")  # a finished goal stays finished
    assert handle.status is GoalStatus.SUCCEEDED


def test_done_callback_runs_once_even_if_added_late():
    handle = ThreadedGoalHandle(goal="g", server="gripper")
    seen = []
    handle.add_done_callback(seen.append)
    handle.reject("busy")
    handle.add_done_callback(seen.append)
    assert [r.status for r in seen] == [GoalStatus.REJECTED, GoalStatus.REJECTED]
    assert seen[0].reason == "busy"


def test_cancel_is_a_request_the_server_honours():
    handle = ThreadedGoalHandle(goal="g", server="cartesian")
    handle.start()
    handle.cancel()
    assert handle.cancel_requested and handle.status is GoalStatus.ACTIVE
    handle.preempt()
    assert handle.status is GoalStatus.PREEMPTED


def test_the_interface_is_protocols_only_and_does_not_import_the_implementation():
    code = (
        "import sys, instructo.robot.interface as i; "
        "assert 'instructo.robot.actions' not in sys.modules, 'interface imported actions'; "
        "from instructo.robot.actions import ThreadedGoalHandle; "
        "assert isinstance(ThreadedGoalHandle('g', 's'), i.GoalHandle)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
