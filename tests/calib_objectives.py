"""Objectives for the calibration tool's tests (``objective: calib_objectives:NAME`` in a
calibration file; tests/unit/test_calibrate.py): known minima, no scenario runs.

``logged_quadratic`` appends each parameter set it starts to evaluate to the file named by
the environment variable ``IESP_CALIB_TEST_LOG`` (one JSON line) and takes 0.3 s, so a test can
stop the tool mid-evaluation and count the evaluations. Used only by the tests."""
import json
import os
import time

#: the minimum of :func:`quadratic`
OPTIMUM = {"activation.beta_err": 0.013, "activation.psi_dot_err": 0.071}


def quadratic(params: dict) -> float:
    """A bowl with its minimum 0 at OPTIMUM (each axis scaled to its bounds' width in the tests)."""
    return ((params["activation.beta_err"] - OPTIMUM["activation.beta_err"]) / 0.04) ** 2 + \
        ((params["activation.psi_dot_err"] - OPTIMUM["activation.psi_dot_err"]) / 0.09) ** 2


def logged_quadratic(params: dict) -> float:
    with open(os.environ["IESP_CALIB_TEST_LOG"], "a") as f:
        f.write(json.dumps(params, sort_keys=True) + "\n")
    time.sleep(0.3)
    return quadratic(params)
