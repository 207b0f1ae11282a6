"""The planner process and joining a goal to a motion in progress (no ROS)."""

from pathlib import Path
import time

import numpy as np
import pytest

from flexarm_core.planner import PlannerProcess
from flexarm_core.trajectory import (ArmLimits, feasibility, join_move, PolynomialTrajectory,
                                     voltage)
from flexarm_core.trajectory.reference import Step, Superposition

ROOT = Path(__file__).resolve().parent.parent


def _wait(planner, n, timeout=60.0):
    out = []
    deadline = time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        out += planner.poll()
        time.sleep(0.01)
    return out


def test_the_planner_process_designs_in_order_and_names_the_constraint_it_refuses(carbon):
    planner = PlannerProcess()
    try:
        planner.submit(1, carbon, 0.06082, 0.0, 1.0, 1.0, 'min-snap')
        planner.submit(2, carbon, 0.06082, 0.0, 1.0, 0.1, 'max-accel')    # 400 rad/s^2 needed
        replies = _wait(planner, 2)
    finally:
        planner.close()
    assert [r.id for r in replies] == [1, 2]
    ok, refused = replies
    # the lowest snap: the three kinematic bounds (3.19)-(3.21) meet at (8 rad/s^2, 512)
    assert ok.kind == 'ok'
    assert (ok.alpha, ok.delta) == (pytest.approx(8.0, rel=1e-6), pytest.approx(512, rel=1e-6))
    # 4 theta_f / t_f^2 = 400 rad/s^2 > the (3.26) limit c 0.2 / (m l^2) of the carbon arm
    assert refused.kind == 'refused'
    assert 'material limit' in refused.alpha and '400 rad/s^2' in refused.alpha


def test_a_dead_planner_reports_its_request_and_the_next_request_starts_a_new_one(carbon):
    planner = PlannerProcess()
    try:
        planner.submit(7, carbon, 0.06082, 0.0, 1.0, 1.0, 'min-energy')   # ~2 s of design
        planner._proc.kill()                                            # ... cut short
        died = _wait(planner, 1)
        assert [(r.id, r.kind) for r in died] == [(7, 'died')]
        planner.submit(8, carbon, 0.06082, 0.0, 1.0, 1.0, 'min-snap')   # a new child
        assert [(r.id, r.kind) for r in _wait(planner, 1)] == [(8, 'ok')]
        assert planner.alive
    finally:
        planner.close()
    assert not planner.alive


def test_a_flood_of_requests_never_blocks_the_caller_and_the_newest_wins(carbon):
    import os
    import signal
    import threading
    planner = PlannerProcess()
    replies = []
    try:
        planner.submit(1, carbon, 0.06082, 0.0, 1.0, 1.0, 'min-snap')
        os.kill(planner._proc.pid, signal.SIGSTOP)     # the child busy for as long as it takes
        # 300 requests behind it (each pickle holds a platform: far more than a pipe's 64 KB
        # if they were written to the child); the caller must come back from every one
        done = threading.Event()

        def flood():
            for i in range(2, 302):
                planner.submit(i, carbon, 0.06082, 0.0, 0.5 + i * 1e-3, 1.0, 'min-snap')
            done.set()
        th = threading.Thread(target=flood, daemon=True)
        th.start()
        finished = done.wait(60)
        os.kill(planner._proc.pid, signal.SIGCONT)
        assert finished, 'submit blocked behind a busy planner'
        replies = _wait(planner, 301)
    finally:
        planner.close()
    kinds = {r.id: r.kind for r in replies}
    assert len(replies) == 301 and set(kinds) == set(range(1, 302))   # every request answered
    # the one in flight and the newest designed; every other one superseded, never designed
    assert kinds[1] == 'ok' and kinds[301] == 'ok'
    assert all(kinds[i] == 'superseded' for i in range(2, 301))
    newest = [r for r in replies if r.id == 301][0]
    # the newest request's own move (0.801 rad in 1 s), not an older one's
    ref = [r for r in replies if r.id == 1][0]
    assert newest.alpha != ref.alpha


@pytest.fixture()
def lim226(carbon):
    return ArmLimits.for_platform(carbon, 0.06082, vt=1.2, km=0.226)


def test_a_joined_move_keeps_the_motion_smooth_and_ends_at_rest_on_the_new_target(lim226):
    current = PolynomialTrajectory(8.0, 600.0, 1.0, 1.0, 0.2, 3.0)      # 0.2 -> 1.2 rad
    t0 = 3.6                                    # mid-move: moving, decelerating
    small = PolynomialTrajectory(2.4, 300.0, -0.3, 1.0)
    # the parts' peak commands add up to less than the budget: the sum cannot exceed it
    assert (np.max(np.abs(voltage(current, lim226, np.linspace(3, 4, 4001))))
            + np.max(np.abs(voltage(small, lim226, np.linspace(0, 1, 4001))))) < 1.2
    ref, why = join_move(current, 2.4, 300.0, -0.3, 1.0, t0, lim226)
    assert why == '' and isinstance(ref, Superposition)
    # the move is at rest at its start: position..jerk of the motion are kept at t0
    np.testing.assert_allclose(ref.derivatives(t0)[:4], current.derivatives(t0)[:4],
                               atol=1e-12)
    assert ref.derivatives(t0)[1] > 0.1                # it was moving
    assert ref.end_time == pytest.approx(4.6)
    np.testing.assert_allclose(ref.derivatives(4.6 + 1e-9), [0.9, 0, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(ref.derivatives(100.0), [0.9, 0, 0, 0, 0], atol=1e-12)


def test_a_move_joined_at_the_peak_command_is_refused_naming_the_budget(lim226):
    # both on the (3.27) boundary: V = Vt at the end of segment 1 of the first, and the
    # second starts with snap +deltaM (V > 0): the sum exceeds Vt just after t0
    row = feasibility(9.0, 1.0, 1.0, lim226)
    current = PolynomialTrajectory(9.0, row.delta_max, 1.0, 1.0)
    t1 = current.segment_times[1]
    ref, why = join_move(current, 9.0, row.delta_max, 1.0, 1.0, t1, lim226)
    assert ref is None and 'budget Vt = 1.2 V' in why


def test_a_move_after_the_motion_is_a_plain_move_from_its_end(lim226):
    ref, why = join_move(Step(0.5, 0.0, 1.0), 9.0, 1500.0, 1.0, 1.0, 2.0, lim226)
    assert why == '' and isinstance(ref, PolynomialTrajectory)
    assert (ref.start, ref.target, ref.t0) == (0.5, 1.5, 2.0)


def test_the_planner_process_finds_the_delay_margin_of_a_scenario_with_a_polynomial_reference():
    # robust_carbon's reference is a polynomial, a builder the scenario module enters on use:
    # the scenario unpickled in the planner's own process must still build it (it did not:
    # the node computed the margin in its loop instead)
    from flexarm_core.deadline import delay_margin
    from flexarm_core.scenario import load_scenario
    sc = load_scenario(str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml'))
    assert sc.data['reference']['type'] == 'polynomial'
    planner = PlannerProcess()
    try:
        planner.submit_margin(3, sc, 12)
        (reply,) = _wait(planner, 1)
    finally:
        planner.close()
    assert reply.kind == 'ok', reply
    here = delay_margin(sc, d_max=12)
    assert reply.value.samples == here.samples and 0 < here.samples <= 12


def test_a_planner_started_from_a_realtime_thread_runs_at_the_normal_policy(carbon):
    import os
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))   # no reset on fork
    except (AttributeError, PermissionError):
        pytest.skip('SCHED_FIFO not permitted here')
    try:
        planner = PlannerProcess()
    finally:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    try:
        planner.submit(1, carbon, 0.06082, 0.0, 1.0, 1.0, 'min-snap')
        assert [r.kind for r in _wait(planner, 1)] == ['ok']     # its loop has started
        assert os.sched_getscheduler(planner._proc.pid) == os.SCHED_OTHER
    finally:
        planner.close()


def test_the_normal_policy_block_lowers_only_the_calling_thread_and_restores_it():
    # the fork inherits the forking thread's policy: the block puts that thread at
    # SCHED_OTHER and back; a thread made meanwhile elsewhere keeps the realtime policy
    import os
    import threading
    from flexarm_core.planner import normal_policy
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
    except (AttributeError, PermissionError):
        pytest.skip('SCHED_FIFO not permitted here')
    try:
        with normal_policy():
            assert os.sched_getscheduler(0) == os.SCHED_OTHER
        assert os.sched_getscheduler(0) == os.SCHED_FIFO
        assert os.sched_getparam(0).sched_priority == 10
        seen = []
        t = threading.Thread(target=lambda: seen.append(os.sched_getscheduler(0)))
        t.start()
        t.join()
        assert seen == [os.SCHED_FIFO]          # threads inherit it (no reset on fork)
    finally:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
