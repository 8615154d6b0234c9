"""Simulator ground truth is for scoring only: no controller or robot-interface package may
read ``sim/`` topics or the SimTruth message (the brief: "no controller may read it")."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTROL_PACKAGES = ('safety_supervisor', 'force_admittance', 'fr5_bridge', 'us_perception')
# Training renders its frames with the simulator: that is its data, not a shortcut at run time.
OFFLINE = ('sim_datasets/sim_datasets/perception',)
FORBIDDEN = re.compile(r"""['"]/?sim/|SimTruth|sim_phantom""")


@pytest.mark.parametrize('package', CONTROL_PACKAGES)
def test_controllers_never_read_simulator_truth(package):
    sources = [p for p in (ROOT / package / package).rglob('*.py')
               if not str(p.relative_to(ROOT)).startswith(OFFLINE)]
    assert sources, package
    hits = [f'{p.relative_to(ROOT)}:{i + 1}: {line.strip()}'
            for p in sources for i, line in enumerate(p.read_text().splitlines())
            if FORBIDDEN.search(line)]
    assert not hits, hits
