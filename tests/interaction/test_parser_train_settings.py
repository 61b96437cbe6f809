"""``parsers train --set KEY=VALUE``: settings and model sizes from the command line."""

from __future__ import annotations

import pytest

from amslam_interaction.parsers import cli
from amslam_interaction.parsers.training import TrainSettings


def test_settings_and_model_sizes_are_overridden() -> None:
    settings = cli.apply_overrides(TrainSettings(), ['word_dropout=0', 'label_smoothing=0.1',
                                                     'model.d_model=192', 'tokenizer=folded'])
    assert settings.word_dropout == 0 and settings.label_smoothing == pytest.approx(0.1)
    assert settings.model == {'d_model': 192} and settings.tokenizer == 'folded'
    assert settings.epochs == TrainSettings().epochs  # the rest untouched


@pytest.mark.parametrize('item, message', [
    ('bogus=1', "unknown training setting 'bogus'"),
    ('model.vocab_size=3', "unknown model setting 'vocab_size'"),
    ('model=1', "unknown training setting 'model'"),
    ('word_dropout', 'expects key=value'),
])
def test_bad_overrides_are_refused(item: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        cli.apply_overrides(TrainSettings(), [item])


def test_the_command_line_refuses_them_before_loading_data(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exit_info:
        cli.main(['train', '--set', 'bogus=1'])
    assert exit_info.value.code == 2
    assert "unknown training setting 'bogus'" in capsys.readouterr().err
