"""The subscription QoS of echo and hz matches every publisher."""

from __future__ import annotations

import pytest

from rus_cli.qos_choice import choose, compatible


@pytest.mark.parametrize(('offered', 'expected'), [
    ([('reliable', 'transient_local')], ('reliable', 'transient_local')),   # safety/state
    ([('reliable', 'volatile')], ('reliable', 'volatile')),                 # force/state
    ([('best_effort', 'volatile')], ('best_effort', 'volatile')),           # ft/wrench
    ([('reliable', 'transient_local'), ('best_effort', 'transient_local')],
     ('best_effort', 'transient_local')),
    ([('reliable', 'transient_local'), ('reliable', 'volatile')], ('reliable', 'volatile')),
    ([], ('best_effort', 'volatile')),
])
def test_reliable_and_latched_only_when_every_publisher_offers_it(offered, expected) -> None:
    assert compatible(offered) == expected


def test_the_users_choice_comes_first() -> None:
    offered = [('reliable', 'transient_local')]
    assert choose(offered, reliability='best_effort') == ('best_effort', 'transient_local')
    assert choose(offered, durability='volatile') == ('reliable', 'volatile')
    assert choose(offered) == ('reliable', 'transient_local')
