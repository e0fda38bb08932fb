"""The stored names of the evaluation's variants, and the report's plots without a global backend."""

import subprocess
import sys

import pytest

from drilldiag.errors import ConfigError
from drilldiag.evaluation.records import DetectionVariant, FullRun


def test_detection_variant_names_are_the_stored_ones():
    assert DetectionVariant("t", "weibull", 150, 1e-6).name == "t/weibull/N150/1e-06"
    assert DetectionVariant("univariate", "weibull", 50, 1e-4).name == "univariate/weibull/N50/1e-04"
    assert DetectionVariant("gaussian", "rate", 300, None).name == "gaussian/rate/N300"


def test_full_run_names_parse_back_and_bad_ones_name_the_choices():
    run = FullRun.parse("gaussian/paper")
    assert run == ("gaussian", "paper") and run.name == "gaussian/paper"
    assert run.events_variant == "gaussian/paper (Diagnoser events)"
    assert FullRun.parse(run.events_variant) == run and run.file_stem == "gaussian_paper"
    for bad in ("t/bayes", "kalman/likelihood", "t"):
        with pytest.raises(ConfigError, match=rf"likelihood, paper.*{bad}"):
            FullRun.parse(bad)


def test_importing_the_evaluation_leaves_pyplot_and_its_backend_alone():
    # a fresh interpreter: the test session may have imported pyplot already
    code = (
        "import sys, drilldiag.commands.evaluate, drilldiag.evaluation.plots\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
