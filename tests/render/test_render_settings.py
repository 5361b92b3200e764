"""The [render] settings model."""

from __future__ import annotations

import tomllib

import pytest
from pydantic import ValidationError

from kazakami.render import RenderSettings


def test_defaults():
    st = RenderSettings()
    assert (st.width, st.height) == (640, 360)
    assert st.camera.position is None and st.camera.target is None and st.camera.view == "front"
    assert st.hot_air is False


def test_unknown_keys_are_rejected_also_in_sub_models():
    with pytest.raises(ValidationError):
        RenderSettings(colour="red")
    with pytest.raises(ValidationError):
        RenderSettings.model_validate({"camera": {"zoom": 2}})


@pytest.mark.parametrize(
    "bad",
    [
        {"width": 0},
        {"voxel_size": -1},
        {"ramp": [[300, 0, 0, 0]]},
        {"ramp": [[300, 0, 0, 0], [300, 1, 1, 1]]},
        {"background": [2, 0, 0]},
        {"camera": {"fov": 0}},
    ],
)
def test_bad_values_are_rejected(bad):
    with pytest.raises(ValidationError):
        RenderSettings.model_validate(bad)


def test_from_a_toml_table():
    doc = tomllib.loads(
        """
        [render]
        width = 320
        height = 200
        exposure = 1.5
        hot_air = true
        ramp = [[288, 0, 0, 0], [1000, 1, 0.1, 0], [1800, 5, 4, 3]]
        [render.camera]
        position = [25, 10, -30]
        fov = 30
        """
    )
    st = RenderSettings.model_validate(doc["render"])
    assert (st.width == 320 and st.camera.position == (25.0, 10.0, -30.0)
            and st.camera.target is None)
    assert st.ramp[-1] == (1800.0, 5.0, 4.0, 3.0)
    # A dump (None left out, as TOML has no null) reads back the same.
    again = RenderSettings.model_validate(st.model_dump(exclude_none=True))
    assert again == st
