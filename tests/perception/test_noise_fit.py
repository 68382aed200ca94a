"""Fitting the error model to measured errors recovers planted rates."""

from __future__ import annotations

from types import MappingProxyType as ro

import pytest

from agrilogic.errors import InputError
from agrilogic.scene import scene_from_json
from perception.data.synthetic import draw_canopy
from perception.noise import ErrorModel, perturb_scene
from perception.noise_fit import fit_error_model


def test_planted_rates_are_recovered():
    gts = [scene_from_json(draw_canopy(s)[1]) for s in range(30)]
    planted = ErrorModel(object_miss=ro({"fruit": 0.3}), relation_miss=ro({"attached_to": 0.5}),
                         relation_fp=ro({"near": 0.02}), object_score_tp=0.8, score_concentration=40.0)
    noisy = [perturb_scene(g, planted, k) for k, g in enumerate(gts)]
    fit = fit_error_model(gts, noisy)
    assert fit.object_miss["fruit"] == pytest.approx(0.3, abs=0.1)
    assert fit.object_miss["leaf"] == 0.0
    assert fit.relation_miss["attached_to"] == pytest.approx(0.5, abs=0.1)
    assert fit.relation_fp["near"] == pytest.approx(0.02, abs=0.01)
    assert fit.object_score_tp == pytest.approx(0.8, abs=0.05)
    assert fit.box_noise == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(InputError, match="pair up"):
        fit_error_model(gts, noisy[:-1])
