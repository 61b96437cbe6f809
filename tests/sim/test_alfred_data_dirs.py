"""Where the ALFRED data comes from: extra split files, the setting, and the errors."""

from __future__ import annotations

import pytest

from amslam_sim.alfred import data as alfred_data
from amslam_sim.benchmark import registry as benchmark
from tests.support.alfred import mini_data_dir

pytestmark = [
    pytest.mark.data,
    pytest.mark.skipif(not alfred_data.has_data(),
                       reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)'),
]


def test_an_extra_file_loads_as_split_alfred_name(tmp_path):
    from amslam_sim.alfred.replica import AlfredReplicaProvider

    root, trajs = mini_data_dir(tmp_path)
    provider = AlfredReplicaProvider(str(root))
    assert provider.splits() == ['alfred_mini']
    assert provider.size('alfred_mini') == sum(len(t['turk_annotations']['anns']) for t in trajs)
    last = provider.size('alfred_mini') - 1
    spec = provider.episode('alfred_mini', last)
    assert spec.task.task_id.startswith(trajs[1]['task_id'] + '/')
    assert spec.scene.name == f"alfred/{trajs[1]['scene']['floor_plan']}"
    assert [r.task_id for r in provider.trajectory_refs('alfred_mini')] == \
        [t['task_id'] for t in trajs]


def test_the_data_directory_is_a_setting(tmp_path, monkeypatch):
    from amslam_sim.alfred.replica import AlfredReplicaProvider

    root, _ = mini_data_dir(tmp_path, 'other')
    monkeypatch.setenv(alfred_data.ENV_VAR, str(root))
    assert alfred_data.data_dir() == root
    provider = AlfredReplicaProvider()
    assert provider.splits() == ['alfred_other']
    assert provider.size('alfred_other') > 0


def test_missing_data_directory_is_a_clear_error(tmp_path, monkeypatch):
    from amslam_sim.alfred.replica import AlfredReplicaProvider, AlfredUnavailableError
    from amslam_sim.errors import SimError

    missing = tmp_path / 'nowhere'
    with pytest.raises(AlfredUnavailableError, match='nowhere') as info:
        AlfredReplicaProvider(str(missing)).size('alfred_train')
    assert isinstance(info.value, SimError)  # sim_node turns it into a refused reset
    monkeypatch.setattr(alfred_data, 'candidate_dirs', lambda: [missing])
    provider = AlfredReplicaProvider()
    assert 'alfred_train' in provider.splits()  # names known, data not there
    with pytest.raises(AlfredUnavailableError, match=alfred_data.ENV_VAR):
        provider.episode('alfred_train', 0)


def test_unknown_split_is_a_clear_error(tmp_path):
    from amslam_sim.alfred.replica import AlfredReplicaProvider, AlfredUnavailableError

    root, _ = mini_data_dir(tmp_path)
    with pytest.raises(AlfredUnavailableError, match=r'alfred_nope.*alfred_mini'):
        AlfredReplicaProvider(str(root)).size('alfred_nope')
    with pytest.raises(benchmark.UnknownBenchmarkSplitError, match='alfred_valid_seen'):
        benchmark.episode('alfred_nope', 0)
