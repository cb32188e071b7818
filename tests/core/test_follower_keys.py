"""All of an accessory's shape keys in one product equal the keys made one at a time."""

import numpy as np
import pytest

from emotional_avatar.accessories import AccessoryFollower, register_accessory
from emotional_avatar.errors import InvalidInputError

from accessory_setup import displaced_accessory
from makehuman_head import face_unit

UNITS = ("jawOpen", "browInnerUp", "mouthSmileLeft", "eyeBlinkRight", "cheekPuff")


@pytest.mark.parametrize("name", ["eyebrow001", "short02"])
def test_batched_keys_equal_keys_one_by_one(makehuman_dir, name):
    head, base, base_index, fit, truth, accessory, st = displaced_accessory(makehuman_dir, name, seed=1)
    follower = AccessoryFollower.from_registration(register_accessory(head, accessory, st=st))
    keys = np.stack([face_unit(makehuman_dir, unit, base.n_vertices)[base_index] for unit in UNITS])
    batched = follower.shape_keys(keys)
    assert batched.shape == (len(UNITS), accessory.n_vertices, 3)
    for key, together in zip(keys, batched):
        alone = follower.shape_key(key)
        assert np.abs(alone).max() > 0 or name == "short02"          # eyebrows move with these units
        np.testing.assert_allclose(together, alone, atol=1e-6)
    with pytest.raises(InvalidInputError):
        follower.shape_keys(keys[0])                                  # one key is not a stack
