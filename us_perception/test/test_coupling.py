"""Raw-image coupling gate on simulator frames: calibration, response to force and contact."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from us_perception.coupling import CouplingGate, CouplingParams, calibrate_reference


@pytest.fixture(scope='module')
def gate() -> CouplingGate:
    return CouplingGate(CouplingParams(), depth_m=0.18, samples=512)


def test_the_default_reference_is_the_simulators_well_coupled_level(render, centred_spec):
    # Plain tissue: the lumen out of the image plane.
    frames = [render(replace(centred_spec, force_n=4.0, elevation_m=0.08), k)[0]
              for k in range(4)]
    ref = calibrate_reference(frames, CouplingParams(), 0.18, 512)
    assert ref == pytest.approx(CouplingParams().reference_gray, abs=3.0)


FORCES = [0.3, 0.6, 1.0, 1.5, 2.0, 3.0, 4.0]


def test_quality_of_plain_tissue_follows_the_true_coupling(gate, render, centred_spec):
    q, truth = [], []
    for k, f in enumerate(FORCES):
        polar, _, c = render(replace(centred_spec, force_n=f, elevation_m=0.08), k)
        q.append(gate.quality(polar))
        truth.append(c)
    assert np.all(np.diff(q) > 0.0)
    # Within 0.08 of the simulator's own coupling level, and saturating: 3 -> 4 N adds < 3 %.
    assert np.max(np.abs(np.array(q) - truth)) < 0.08
    assert q[-1] - q[-2] < 0.03


def test_quality_over_a_lumen_still_rises_and_saturates(gate, render, centred_spec):
    # Posterior enhancement brightens the beams behind the lumen, so Q saturates at a lower force
    # than the truth (a known bias of a brightness measure; README); the shape survives.
    q = [gate.quality(render(replace(centred_spec, force_n=f), k)[0])
         for k, f in enumerate(FORCES)]
    assert np.all(np.diff(q) >= -0.005) and q[0] < 0.7 and q[-1] > 0.97


def test_no_contact_reads_as_zero_and_a_rocked_probe_as_partial(gate, render, centred_spec):
    lifted, _, _ = render(replace(centred_spec, contact=False, force_n=0.0, lift_m=0.002))
    assert gate.quality(lifted) < 0.05 and not gate.passes(gate.quality(lifted))
    rocked, _, c = render(replace(centred_spec, inplane_deg=25.0))
    assert 0.5 < c < 0.95
    assert gate.quality(rocked) == pytest.approx(c, abs=0.08)


@pytest.mark.parametrize('change, match', [
    ({'window_start_m': 0.1, 'window_end_m': 0.05}, 'window_start_m'),
    ({'percentile': 100.0}, 'percentile'), ({'reference_gray': 0.0}, 'reference_gray'),
    ({'min_quality': 1.5}, 'min_quality'), ({'dynamic_range_db': float('nan')}, 'dynamic_range')])
def test_bad_parameters_are_named(change, match):
    with pytest.raises(ValueError, match=match):
        CouplingParams(**change)
