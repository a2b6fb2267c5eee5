"""`inchworm.Model` takes voltages as any array-like of numbers (issue 14, item 11): lists,
tuples, integer and float32 arrays give what the float64 array gives; other inputs are
refused with an error that says what was expected."""

from fractions import Fraction

import numpy as np
import pytest

import inchworm

ARCHES = [[300, 258, -1292, 258, 300], [0, 0, -1500, 0, 0]]


@pytest.fixture(scope="module")
def model():
    return inchworm.Model()


@pytest.mark.parametrize(
    "given",
    [
        ARCHES,
        tuple(tuple(row) for row in ARCHES),
        np.array(ARCHES, dtype=np.int32),
        np.array(ARCHES, dtype=np.float32),
        np.asfortranarray(np.array(ARCHES, dtype=np.float64)),
        [[Fraction(v) for v in row] for row in ARCHES],
    ],
    ids=["list", "tuple", "int32", "float32", "fortran-order", "fractions"],
)
def test_any_array_like_of_numbers_gives_the_float64_answer(model, given):
    expected = model.peak_heights(np.array(ARCHES, dtype=np.float64))
    # The reference peaks (docs/model.md): 1.413 and 1.424 cm.
    assert expected == pytest.approx([0.01413, 0.01424], abs=1e-5)
    assert np.array_equal(model.peak_heights(given), expected)
    assert np.array_equal(model.profiles(given, 11), model.profiles(np.array(ARCHES, dtype=np.float64), 11))


def test_one_voltage_set_is_one_row(model):
    one = model.peak_heights(ARCHES[0])
    assert one.shape == (1,) and one[0] == model.peak_heights(ARCHES)[0]
    assert model.profiles(ARCHES[0], 5).shape == (1, 5)


@pytest.mark.parametrize(
    "given, error, needle",
    [
        ([[1, 2, 3]], ValueError, r"shape \(1, 3\)"),
        ([[1, 2, 3, 4, 5, 6]], ValueError, "shape"),
        ([["a", "b", "c", "d", "e"]], TypeError, "array-like of numbers"),
        ([[1, 2], [3, 4, 5]], TypeError, "array-like of numbers"),
        (np.zeros((1, 5), dtype=complex), TypeError, "complex"),
    ],
    ids=["too-few", "too-many", "strings", "ragged", "complex"],
)
def test_other_inputs_say_what_was_expected(model, given, error, needle):
    with pytest.raises(error, match=needle):
        model.peak_heights(given)
