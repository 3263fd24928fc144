"""The six data cases of §4.1."""

import numpy as np
import pytest

from fish_sensing.wake import cases as wake_cases


def test_six_cases_of_section_4_1():
    assert wake_cases.CASE_NAMES == ("head", "tail", "head_and_tail", "fixed", "head_alone", "tail_alone")
    assert wake_cases.get("head_and_tail").n_inputs == 2
    assert {c.body_case for c in wake_cases.CASES.values()} == {"pinned", "fixed", "head", "tail"}
    for c in wake_cases.CASES.values():
        assert set(c.channels) <= set(wake_cases.channels_of(c.body_case))


def test_select_picks_channels_in_branch_order():
    series = np.column_stack([np.arange(5.0), 10 + np.arange(5.0)])
    np.testing.assert_array_equal(wake_cases.get("tail").select(("head", "tail"), series)[:, 0], series[:, 1])
    both = wake_cases.get("head_and_tail").select(("tail", "head"), series[:, ::-1])
    np.testing.assert_array_equal(both, series)


def test_bad_names_and_shapes_are_refused():
    with pytest.raises(ValueError, match="unknown data case"):
        wake_cases.get("whiskers")
    with pytest.raises(ValueError, match="needs channels"):
        wake_cases.get("head").select(("body",), np.zeros((3, 1)))
    with pytest.raises(ValueError, match="shape"):
        wake_cases.get("head").select(("head", "tail"), np.zeros((3, 1)))
    with pytest.raises(ValueError, match="body case"):
        wake_cases.channels_of("sideways")
