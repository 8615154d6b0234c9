"""rus_common.clock: inputs' stamps on the judging clock, whatever the wall clock does."""

from __future__ import annotations

from types import SimpleNamespace

from rus_common.clock import InputClock

S = 1_000_000_000


class FakeClock:
    def __init__(self, t_ns: int) -> None:
        self.t_ns = t_ns

    def now(self):
        return SimpleNamespace(nanoseconds=self.t_ns)


def test_with_agreeing_clocks_a_stamp_keeps_its_age_and_its_spacing() -> None:
    steady, ros = FakeClock(50 * S), FakeClock(1000 * S)
    c = InputClock(steady, ros)
    a = c.arrived_ns(ros.t_ns - 30_000_000)            # 30 ms old at its arrival
    b = c.arrived_ns(ros.t_ns - 10_000_000)
    assert c.now_ns() - a == 30_000_000 and b - a == 20_000_000
    steady.t_ns += S                                    # both clocks run on
    ros.t_ns += S
    assert c.now_ns() - a == S + 30_000_000


def test_a_wall_clock_step_back_never_makes_an_old_input_look_fresh() -> None:
    steady, ros = FakeClock(50 * S), FakeClock(1000 * S)
    c = InputClock(steady, ros)
    ros.t_ns -= 5 * S                                   # this process's clock steps back 5 s
    # A frame stamped by a host whose clock did not step: 5 s ahead of ours, counts as just made.
    a = c.arrived_ns(ros.t_ns + 5 * S - 20_000_000)
    assert a == c.now_ns()
    steady.t_ns += S // 2                               # nothing new for 0.5 s: 0.5 s old
    ros.t_ns += S // 2
    assert c.now_ns() - a == S // 2


def test_a_wall_clock_step_forward_makes_inputs_look_that_much_older() -> None:
    steady, ros = FakeClock(50 * S), FakeClock(1000 * S)
    c = InputClock(steady, ros)
    ros.t_ns += 5 * S
    a = c.arrived_ns(ros.t_ns - 5 * S - 20_000_000)
    assert c.now_ns() - a == 5 * S + 20_000_000


def test_under_sim_time_the_stamp_itself() -> None:
    sim = FakeClock(7 * S)
    c = InputClock(sim, sim)
    assert c.arrived_ns(3 * S) == 3 * S and c.now_ns() == 7 * S
