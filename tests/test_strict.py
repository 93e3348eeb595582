"""Strict config building: a partial nested mapping keeps the field's own defaults."""
from dataclasses import dataclass, field

from percept.data.config import dataset_config_from_dict
from percept.strict import from_dict


@dataclass
class Inner:
    a: float = 1.0
    b: float = 2.0


@dataclass
class Outer:
    inner: Inner = field(default_factory=lambda: Inner(a=5.0))


def test_partial_nested_mapping_keeps_the_fields_default_not_the_class_default():
    assert from_dict(Outer, {"inner": {"b": 3.0}}).inner == Inner(a=5.0, b=3.0)
    assert from_dict(Outer, {}).inner == Inner(a=5.0, b=2.0)


def test_dataset_nulls_are_the_kinds_defaults():
    """configs/dataset/*.yaml list keys as null: the built config equals the kind's defaults
    (the obb_keypoints appearance jitter is 0.1, not Appearance's class default 0.25)."""
    _, cfg = dataset_config_from_dict({"kind": "obb_keypoints", "appearance": {"lighting": None, "colors": False},
                                       "camera": {"preset": None, "scale": None}})
    assert cfg.appearance.color_jitter == 0.1 and cfg.appearance.colors is False
    assert cfg.camera.preset == "d435_wrist"
