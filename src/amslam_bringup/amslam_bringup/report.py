"""Episode results as a line, a summary (ALFRED's metrics) and a table per task type."""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from amslam_sim.benchmark.metrics import EpisodeScore, summarise

METRIC_COLUMNS = ('sr', 'gc', 'plw_sr', 'plw_gc', 'coverage', 'coverage_efficiency')


def score_of(row: Mapping[str, Any]) -> EpisodeScore:
    """The metrics' view of one results.jsonl row."""
    return EpisodeScore(
        success=bool(row['success']),
        goal_conditions_met=int(row['goal_conditions_met']),
        goal_conditions_total=int(row['goal_conditions_total']),
        expert_steps=int(row['expert_steps']),
        agent_steps=int(row['steps']),
        coverage=int(row['exploration']['coverage']),
        policy_steps=int(row['exploration']['policy_steps']),
    )


def summarise_results(rows: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Overall and per-task-type metrics of a list of results."""
    rows = list(rows)
    by_type: dict[str, list[EpisodeScore]] = defaultdict(list)
    for row in rows:
        by_type[row['task_type']].append(score_of(row))
    summary: dict[str, Any] = dict(summarise(score_of(r) for r in rows))
    summary['by_task_type'] = {t: summarise(s) for t, s in sorted(by_type.items())}
    return summary


def build_summary(rows: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """summary.json of a results file (eval and merge alike): the metrics, the variant and its
    parts (from the rows), and every episode that did not finish, with why."""
    rows = list(rows)
    summary = summarise_results(rows)
    if rows:
        summary['variant'] = rows[0].get('variant')
        summary['parts'] = rows[0].get('parts', {})
    failed = [row for row in rows if row.get('error')]
    summary['errors'] = dict(Counter(row['error']['kind'] for row in failed))
    summary['failed_episodes'] = [
        {'split': row['split'], 'index': row['index'], 'seed': row['seed'],
         'kind': row['error']['kind'], 'node': row['error'].get('node', ''),
         'reason': row['error']['reason']} for row in failed]
    return summary


def write_summary(out: Path, summary: Mapping[str, Any]) -> Path:
    """``out/summary.json``, written whole (a reader never sees half of it)."""
    path = out / 'summary.json'
    tmp = out / 'summary.json.tmp'
    tmp.write_text(json.dumps(summary, indent=2) + '\n', encoding='utf-8')
    tmp.replace(path)
    return path


def format_episode_line(row: Mapping[str, Any]) -> str:
    """The one-line result of ``orchestrate.py episode``."""
    explore = row['exploration']
    verdict = 'SUCCESS' if row['success'] else 'FAILURE'
    return (f"{row['split']}/{row['index']} {row['task_type']} [{row['variant']}]: {verdict} "
            f"goal conditions {row['goal_conditions_met']}/{row['goal_conditions_total']} "
            f"steps {row['steps']} failures {row['failures']} "
            f"coverage {explore['coverage']} "
            f"coverage efficiency {explore['coverage_efficiency']:.2f} "
            f"wall {row['wall_time_s']:.1f} s")


def _percent(value: float) -> str:
    return f'{100 * value:6.2f}'


def format_table(summary: Mapping[str, Any]) -> str:
    """SR / GC / PLW-SR / PLW-GC (%) and coverage, overall and per task type."""
    header = (f"{'task type':38s} {'n':>4s} {'SR':>6s} {'GC':>6s} {'PLW-SR':>6s} {'PLW-GC':>6s} "
              f"{'cov':>6s} {'cov.eff':>7s}")
    lines = [header, '-' * len(header)]

    def row(name: str, s: Mapping[str, Any]) -> str:
        if not s.get('episodes'):
            return f'{name:38s} {0:4d}'
        return (f"{name:38s} {s['episodes']:4d} {_percent(s['sr'])} {_percent(s['gc'])} "
                f"{_percent(s['plw_sr'])} {_percent(s['plw_gc'])} {s['coverage']:6.2f} "
                f"{_percent(s['coverage_efficiency']):>7s}")

    for name, sub in summary.get('by_task_type', {}).items():
        lines.append(row(name, sub))
    lines.append('-' * len(header))
    lines.append(row('all', summary))
    return '\n'.join(lines)
