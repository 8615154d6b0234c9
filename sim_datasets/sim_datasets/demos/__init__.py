"""Simulated freehand demonstrations on phantom A (no robot): an operator model, the frames it
sees, the probe-clamped IMU, written as a corpus of rus_bag sessions with their ground truth.

    from sim_datasets.demos import load_scenario, simulate_session, generate_corpus

See demos/README.md for the corpus format and every definition the analysis relies on.
"""

from sim_datasets.demos.corpus import generate_corpus, write_session_bag
from sim_datasets.demos.params import DemoConfig, DemoConfigError, load_scenario
from sim_datasets.demos.session import (
    CHUNK_NS,
    CHUNK_STRIDE_NS,
    SessionData,
    n_chunks,
    simulate_session,
)

__all__ = ['CHUNK_NS', 'CHUNK_STRIDE_NS', 'DemoConfig', 'DemoConfigError', 'SessionData',
           'generate_corpus', 'load_scenario', 'n_chunks', 'simulate_session', 'write_session_bag']
