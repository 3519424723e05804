"""Trait order, joint classes and OCEAN codes."""

import numpy as np
import pytest

from gan.data.labels import (
    CONDITIONINGS,
    JOINT,
    TRAITS,
    Conditioning,
    choose_label,
    class_bins,
    code,
    file_bins_to_ocean,
    joint_class,
    parse_code,
)
from gazeexport.core.errors import InputError


def test_file_order_maps_to_ocean():
    # binned_personality.csv: N, E, O, A, C with bins 1..3
    assert file_bins_to_ocean([3, 1, 2, 2, 1]) == (1, 0, 0, 1, 2)  # O=2-1, C=1-1, E=1-1, A=2-1, N=3-1


def test_joint_class_round_trip():
    assert joint_class((0, 0, 0, 0, 0)) == 0 and joint_class((2, 2, 2, 2, 2)) == 242
    assert joint_class((1, 0, 0, 0, 0)) == 81  # O is the most significant digit
    assert all(joint_class(class_bins(c)) == c for c in range(243))
    assert code((2, 1, 0, 2, 0)) == "HMLHL"


def test_parse_codes():
    assert parse_code("HMLHL") == (2, 1, 0, 2, 0)
    assert parse_code(" hmlhl ") == (2, 1, 0, 2, 0)
    assert parse_code("??h??") == (None, None, 2, None, None)
    for bad in ("HMLH", "HMLHX", "", "HMLHLL", "12345"):
        with pytest.raises(InputError, match="five letters L, M, H or \\?"):
            parse_code(bad)


def test_a_conditioning_carries_its_trait_and_class_counts():
    assert (JOINT.name, JOINT.is_joint, JOINT.traits, JOINT.classes) == ("joint", True, 5, 243)
    assert Conditioning.parse("joint") == JOINT and Conditioning.parse(JOINT) is JOINT
    for index, trait in enumerate(TRAITS):
        one = Conditioning.parse(trait)
        assert (one.is_joint, one.traits, one.classes, one.trait, str(one)) == (False, 1, 3, index, trait)
    assert [Conditioning(name).name for name in CONDITIONINGS] == ["joint", *TRAITS]
    with pytest.raises(ValueError):
        JOINT.trait  # noqa: B018  (the joint model has no one trait)
    for bad in ("Joint", "o", "OC", "", " E", None, 5):
        with pytest.raises(InputError, match="condition must be joint or one of O, C, E, A, N"):
            Conditioning.parse(bad)


def test_label_choices():
    rng = np.random.default_rng(0)
    windows = {joint_class((2, 1, 0, 2, 0)): 10, joint_class((2, 0, 0, 0, 0)): 30, joint_class((0, 0, 0, 0, 0)): 5}
    full = choose_label(parse_code("HMLHL"), windows, rng)
    assert (full.conditioning, full.label, full.code) == (JOINT, joint_class((2, 1, 0, 2, 0)), "HMLHL")
    single = choose_label(parse_code("??H??"), windows, rng)
    assert (single.conditioning, single.label, single.code) == (Conditioning("E"), 2, "??H??")
    drawn = [choose_label(parse_code("H?L??"), windows, np.random.default_rng(s)).code for s in range(200)]
    assert set(drawn) == {"HMLHL", "HLLLL"} and 0.6 < drawn.count("HLLLL") / 200 < 0.9  # 30:10 by windows
    unseen = choose_label(parse_code("L?H??"), windows, np.random.default_rng(1))
    assert unseen.code[0] == "L" and unseen.code[2] == "H" and "?" not in unseen.code
