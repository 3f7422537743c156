"""Fault descriptions, their text form and the scenario's faults."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math

import pytest

from redundancy.episode import Scenario
from redundancy.errors import InvalidInputError
from redundancy.faults import FAULT_KINDS, Fault, format_faults, parse_faults


def test_parse_reads_every_part_and_defaults():
    dropout, supply, valve = parse_faults(
        "imu-dropout@10+2, supply-drop:0.5@10+5,valve-stuck:-0.3/2@8"
    )
    assert (dropout.kind, dropout.onset, dropout.duration, dropout.target) == (
        "imu-dropout",
        10,
        2,
        -1,
    )
    assert (supply.size, supply.end) == (0.5, 15.0)
    assert (valve.size, valve.target, valve.duration) == (-0.3, 2, math.inf)
    assert parse_faults("joint-jump@1+1")[0].size == FAULT_KINDS["joint-jump"].default_size


def test_text_form_round_trips():
    text = "imu-accel-bias:1.5/0@2+3,overrun:2@4+0.5,leakage:0.2/1@1"
    faults = parse_faults(text)
    assert parse_faults(format_faults(faults)) == faults
    assert format_faults(faults) == text


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("imu-explode@1", "valid kinds: imu-dropout"),
        ("supply-drop:2@1", "0.05..1.0"),
        ("valve-stuck/3@1", "target 0..2"),
        ("imu-dropout/1@1", "takes no target"),
        ("imu-dropout:3@1", "takes no size"),
        ("joint-jump@-1", "onset"),
        ("joint-jump@1+0", "duration"),
        ("joint-jump@x", "not a number"),
        ("joint-jump", "KIND[:SIZE][/TARGET]@ONSET"),
    ],
)
def test_bad_specs_raise_naming_what_is_wrong(text, needle):
    with pytest.raises(InvalidInputError) as info:
        parse_faults(text)
    assert needle in str(info.value)


def test_fault_free_keys_are_those_of_before():
    scenario = Scenario(duration=4.0, settle=1.0)
    fields = dataclasses.asdict(scenario)
    del fields["faults"]  # the scenario as it was before faults existed
    old = hashlib.sha1(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:16]
    assert scenario.key == old
    faulty = Scenario(duration=4.0, settle=1.0, faults="imu-dropout@1+1")
    assert faulty.key != old
    assert faulty.key != Scenario(duration=4.0, settle=1.0, faults="imu-dropout@1+2").key
    assert faulty.as_dict()["faults"] == "imu-dropout@1+1"
    assert scenario.as_dict()["faults"] == ""
    assert faulty.faults == (Fault("imu-dropout", 1.0, 1.0),)


def test_scenario_rejects_faults_it_cannot_carry():
    with pytest.raises(InvalidInputError, match="needs an IMU sensing"):
        Scenario(sensing="oracle", faults="imu-frozen@1")
    with pytest.raises(InvalidInputError, match="needs the hydraulic plant"):
        Scenario(plant="kinematic", faults="valve-gain@1")
