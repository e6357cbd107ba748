"""The grid bench's step accounts (``slipmj bench --only grid``) on hand-made results:
what was stepped against what the physics needs, counted by hand."""

from types import SimpleNamespace

import numpy as np

from slipmj.gripper.bench import step_accounts


def test_steps_needed_stop_at_the_stop_and_at_the_continuation():
    result = SimpleNamespace(
        duration=10.0,
        # stopped at 0.1234 s and ended settled at 0.15 s; continued at 0.2 s; stepped
        # to the end without a stop; stuck only at the very end (stepped to it)
        stop_time=np.array([0.1234, np.nan, np.nan, 9.5]),
        extras={"ended_at": np.array([0.15, 0.2, 10.0, 10.0])},
    )
    got = step_accounts(result, 1e-3, settle_steps=20)
    np.testing.assert_array_equal(got["stepped"], [170, 220, 10020, 10020])
    np.testing.assert_array_equal(got["needed"], [144, 220, 10020, 10020])
