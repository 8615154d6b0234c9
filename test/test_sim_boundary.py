"""Simulator ground truth is for scoring only: no product package (controllers, the robot
interface, perception, the Sonologger driver, bags, the dataset tools, the shared helpers) may
read ``sim/`` topics or the SimTruth message (the brief: "no controller may read it"). That they
never import the simulator at all is test_package_layout.py's check."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PRODUCT_PACKAGES = ('rus_common', 'safety_supervisor', 'force_admittance', 'fr5_bridge',
                    'us_perception', 'sonologger_driver', 'rus_bag', 'dataset_tools',
                    'dimc_controller', 'rus_cli', 'operator_console', 'ft_driver')
FORBIDDEN = re.compile(r"""['"]/?sim/|SimTruth""")


def test_every_python_package_is_product_or_simulator():
    path = ROOT / 'test' / 'test_package_layout.py'
    spec = importlib.util.spec_from_file_location('layout', path)
    layout = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(layout)
    assert set(layout.python_packages()) == set(PRODUCT_PACKAGES) | layout.SIMULATOR


@pytest.mark.parametrize('package', PRODUCT_PACKAGES)
def test_product_code_never_reads_simulator_truth(package):
    sources = sorted((ROOT / package / package).rglob('*.py'))
    assert sources, package
    hits = [f'{p.relative_to(ROOT)}:{i + 1}: {line.strip()}'
            for p in sources for i, line in enumerate(p.read_text().splitlines())
            if FORBIDDEN.search(line)]
    assert not hits, hits
