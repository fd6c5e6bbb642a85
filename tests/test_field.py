import numpy as np
import pytest
import torch

from lognav.configs import FIELD_CONFIGS
from lognav.memory.field import FieldTrainingData, NeuralField, train_field
from lognav.memory.hashgrid import HashGridEncoding


def test_hash_grid_shapes_and_continuity():
    enc = HashGridEncoding(levels=4, features_per_level=2, log2_table_size=10, base_resolution=4, scale=2.0)
    x = torch.rand(50, 3)
    y = enc(x)
    assert y.shape == (50, 8) and enc.output_dim == 8
    with torch.no_grad():
        enc.table.normal_()
    a = torch.tensor([[0.3, 0.3, 0.3]])
    assert torch.allclose(enc(a), enc(a + 1e-6), atol=1e-3)  # trilinear: continuous
    assert not torch.allclose(enc(a), enc(a + 0.2))


def test_field_learns_two_labelled_regions():
    rng = np.random.default_rng(0)
    left = rng.uniform([0, 0, 0], [1, 2, 1], (2000, 3))
    right = rng.uniform([2, 0, 0], [3, 2, 1], (2000, 3))
    points = np.concatenate([left, right]).astype(np.float32)
    targets = np.eye(4, 384, dtype=np.float32)[:2]
    ids = np.repeat([0, 1], 2000)
    data = FieldTrainingData(points, np.ones(len(points), np.float32), {h: targets for h in ("vision", "semantic", "region")},
                             {h: ids for h in ("vision", "semantic", "region")})
    cfg = FIELD_CONFIGS["tiny"]
    field, log = train_field(data, cfg, progress=False)
    out = field.embed(np.array([[0.5, 1.0, 0.5], [2.5, 1.0, 0.5]], np.float32))
    sim = out["semantic"] @ targets.T
    assert sim[0, 0] > sim[0, 1] and sim[1, 1] > sim[1, 0]
    assert np.allclose(np.linalg.norm(out["vision"], axis=1), 1.0, atol=1e-5)
    assert log["history"][-1]["semantic"] < log["history"][0]["semantic"]


def test_training_is_seeded():
    rng = np.random.default_rng(1)
    points = rng.uniform(0, 1, (500, 3)).astype(np.float32)
    targets = np.eye(3, 384, dtype=np.float32)
    ids = rng.integers(0, 3, 500)
    data = FieldTrainingData(points, np.ones(500, np.float32), {"semantic": targets}, {"semantic": ids})
    _, a = train_field(data, FIELD_CONFIGS["tiny"], progress=False)
    _, b = train_field(data, FIELD_CONFIGS["tiny"], progress=False)
    assert a["history"] == b["history"]


def test_paper_size_config_is_topo_field():
    cfg = FIELD_CONFIGS["paper_size"]
    assert (cfg.levels, cfg.features_per_level, cfg.log2_table_size, cfg.base_resolution, cfg.scale, cfg.hidden) == (18, 8, 20, 16, 2.0, 600)
    assert NeuralField(FIELD_CONFIGS["tiny"], [[0, 0, 0], [1, 1, 1]]).log_scale.exp().item() == pytest.approx(1 / 0.07)
