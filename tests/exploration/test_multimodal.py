"""The multimodal exploration transformer and its policy on synthetic inputs (no data, no
graph): shapes, causality, padding, the ablation switches, the policy's guards, the phase's
frames."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from amslam_common.map_frame import GRID_SIZE, MapPose
from amslam_exploration.driver import ExplorationDriver
from amslam_exploration.multimodal.features import (
    ACTIONS,
    START,
    encode_language,
    prepare_explored,
    prepare_frame,
)
from amslam_exploration.multimodal.model import Batch, ExplorationTransformer, ModelConfig
from amslam_exploration.multimodal.policy import MultimodalExplorationPolicy
from amslam_exploration.phase import ExplorationPhase
from amslam_exploration.policy import ExplorationObservation, ExplorationSubgoal, ExplorationTask
from amslam_interaction.parsers.tokenizer import Vocabulary
from amslam_mapping.observations import CameraFrame
from tests.exploration.test_phase import GridWorld

VOCAB = Vocabulary.build(['walk to the counter', 'pick up the apple on the counter'], 1)


def small_model(seed: int = 0) -> ExplorationTransformer:
    torch.manual_seed(seed)
    config = ModelConfig(vocab_size=len(VOCAB), d_model=32, n_heads=2, n_layers=1, d_ff=64,
                         dropout=0.0, frame_size=16, frame_channels=(4, 4, 4, 4),
                         explored_channels=(4, 4, 4, 4), explored_fc=(16, 8), head=(32, 16))
    return ExplorationTransformer(config).eval()


def batch(b: int = 2, t: int = 5, seed: int = 0) -> Batch:
    g = torch.Generator().manual_seed(seed)
    ids, segs = encode_language(VOCAB, 'walk to the counter', 'pick up the apple')
    return Batch(torch.tensor([ids] * b), torch.tensor([segs] * b),
                 torch.randint(0, 255, (b, t, 16, 16, 3), generator=g, dtype=torch.uint8),
                 torch.randint(0, 3, (b, t, GRID_SIZE, GRID_SIZE), generator=g,
                               dtype=torch.uint8),
                 torch.randint(0, START + 1, (b, t), generator=g),
                 torch.ones(b, t, dtype=torch.bool), torch.ones(b, t, dtype=torch.bool),
                 torch.ones(b, dtype=torch.bool))


def test_shapes() -> None:
    out = small_model()(batch())
    assert out.shape == (2, 5, len(ACTIONS))
    assert torch.isfinite(out).all()


def test_causal_a_later_step_does_not_change_earlier_logits() -> None:
    model, x = small_model(), batch()
    before = model(x)
    x.frames[:, 3:] = 0
    x.explored[:, 3:] = 2
    x.prev_actions[:, 3:] = 1
    after = model(x)
    assert torch.allclose(before[:, :3], after[:, :3], atol=1e-5)
    assert not torch.allclose(before[:, 3:], after[:, 3:])


def test_padding_steps_change_nothing() -> None:
    model, x = small_model(), batch(t=4)
    ref = model(x)
    longer = batch(t=6)
    for name in ('frames', 'explored', 'prev_actions'):
        getattr(longer, name)[:, :4] = getattr(x, name)
    longer.step_mask[:, 4:] = False
    assert torch.allclose(model(longer)[:, :4], ref, atol=1e-5)


def test_explored_switch_uses_the_absent_vector() -> None:
    model, x = small_model(), batch()
    x.use_explored[:] = False
    a = model(x)
    x.explored[:] = 1
    assert torch.allclose(a, model(x), atol=1e-6)


def test_language_encoding_partial_drops_the_next_instruction() -> None:
    full, seg = encode_language(VOCAB, 'walk to the counter', 'pick up the apple')
    part, _ = encode_language(VOCAB, 'walk to the counter', 'pick up the apple', use_next=False)
    assert 1 in seg and len(part) < len(full)
    assert full[:len(part)] == part


def test_prepare_frame_and_explored() -> None:
    img = np.full((300, 300, 3), 200, np.uint8)
    assert prepare_frame(img, 64).shape == (64, 64, 3)
    assert prepare_explored(np.array([[0.0, 1.0, 2.0, 7.0]])).tolist() == [[0, 1, 2, 2]]


def obs(pose: MapPose, frame: bool = True) -> ExplorationObservation:
    ego = np.zeros((GRID_SIZE, GRID_SIZE), np.float32)
    ego[18, 18] = 2
    rgb = np.zeros((16, 16, 3), np.uint8) if frame else None
    return ExplorationObservation(pose, 15, ego, frame=CameraFrame(30, rgb))


class AlwaysMove(ExplorationTransformer):
    """A model whose last-step logits always favour MoveAhead, then Stop."""

    def forward(self, batch: Batch, frame_features: torch.Tensor | None = None,
                explored_features: torch.Tensor | None = None) -> torch.Tensor:
        t = batch.prev_actions.shape[1]
        out = torch.zeros(1, t, len(ACTIONS))
        out[..., 0] = 2.0
        out[..., 3] = 1.0
        return out


def test_policy_masks_a_move_that_failed_and_caps_the_subgoal() -> None:
    policy = MultimodalExplorationPolicy(AlwaysMove(small_model().config), VOCAB,
                                         max_subgoal_steps=3)
    policy.reset(ExplorationTask(subgoals=(ExplorationSubgoal('walk to the counter'),)))
    p = MapPose(18, 18, 0)
    assert policy.act(obs(p)) == 'MoveAhead'
    assert policy.act(obs(p)) == 'Stop'  # the move failed: MoveAhead is masked here
    policy.start_subgoal(1)
    assert [policy.act(obs(MapPose(17 - k, 18, 0))) for k in range(4)] == (
        ['MoveAhead'] * 3 + ['Stop'])


def test_policy_history_and_language_modes() -> None:
    model = small_model()
    task = ExplorationTask(subgoals=(ExplorationSubgoal('walk to the counter', 'pick up'),))
    for mode in ('full', 'partial', 'none'):
        policy = MultimodalExplorationPolicy(model, VOCAB, language=mode)
        policy.reset(task)
        actions = [policy.act(obs(MapPose(18, 18, 0))) for _ in range(3)]
        assert all(a in ACTIONS for a in actions)
        assert policy._prev[0] == START
    with pytest.raises(ValueError):
        MultimodalExplorationPolicy(model, VOCAB, language='some')


class FrameWorld(GridWorld):
    """The grid world with camera images: each image records the pose and horizon it shows."""

    def image(self, agent):  # type: ignore[no-untyped-def]
        img = np.zeros((8, 8, 3), np.uint8)
        img[0, 0] = (agent.pose.row, agent.pose.col, agent.horizon_deg)
        img[0, 1, 0] = agent.pose.rot // 90
        return img


class FrameSpy(MultimodalExplorationPolicy):
    def __init__(self) -> None:
        self.frames: list[tuple[tuple[int, ...], CameraFrame | None]] = []
        self.left = ['RotateRight', 'MoveAhead', 'MoveAhead', 'Stop']

    def reset(self, task: ExplorationTask) -> None:
        pass

    def start_subgoal(self, index: int) -> None:
        pass

    def act(self, observation: ExplorationObservation) -> str:
        self.frames.append((tuple(observation.map_pose), observation.frame))
        return self.left.pop(0)


def test_phase_gives_the_policy_the_30_degree_frame_of_its_pose() -> None:
    spy = FrameSpy()
    ExplorationPhase(ExplorationDriver(spy), FrameWorld()).run(ExplorationTask())
    assert len(spy.frames) == 4
    for pose, frame in spy.frames:
        assert frame is not None and frame.horizon_deg == 30
        row, col, h = frame.rgb[0, 0]
        assert (row, col, h) == (pose[0], pose[1], 30)
        assert frame.rgb[0, 1, 0] == pose[2] // 90
