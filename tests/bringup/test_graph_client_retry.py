"""The orchestrator asks an idempotent service again when a reply is lost (no ROS graph)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from amslam_bringup import episodes
from amslam_bringup.launcher import GraphError
from amslam_common.calls import ServiceTimeoutError


def _client(monkeypatch: pytest.MonkeyPatch, outcomes: list[object]) -> tuple[object, list]:
    calls: list[float] = []

    def fake_call(executor, client, request, timeout_s, while_waiting):
        calls.append(timeout_s)
        outcome = outcomes.pop(0)
        if isinstance(outcome, Exception):
            raise outcome
        return outcome

    monkeypatch.setattr(episodes, 'call', fake_call)
    graph = object.__new__(episodes.GraphClient)
    graph.executor = None
    graph.launcher = SimpleNamespace(check=lambda: None)
    return graph, calls


def test_a_lost_reply_is_asked_for_again_up_to_the_attempts(monkeypatch, capsys) -> None:
    lost = ServiceTimeoutError('/amslam/mapping/reset did not answer within 15.0 s')
    graph, calls = _client(monkeypatch, [lost, 'answer'])
    assert graph._call(None, None, 15.0, attempts=3) == 'answer'
    assert calls == [15.0, 15.0]
    assert 'asking again (2/3)' in capsys.readouterr().err
    graph, calls = _client(monkeypatch, [lost, lost])
    with pytest.raises(GraphError, match='did not answer'):
        graph._call(None, None, 15.0, attempts=2)
    graph, calls = _client(monkeypatch, [lost, 'never asked'])
    with pytest.raises(GraphError):  # one attempt: a phase call is never repeated
        graph._call(None, None, 600.0)
    assert calls == [600.0]
