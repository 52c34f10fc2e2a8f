"""Property-based checks (hypothesis): for random combined loads and rack travels within
the mechanism's travel, every converged equilibrium balances the applied load, and a
converged point is a stationary point of the residual the solver claims (re-solving from it
does not move it)."""

import numpy as np
from hypothesis import given, settings, strategies as st

import kcsusp
from kcsusp.solve import solve

from balance import assert_balanced
from conftest import FIVE_LINK_TOML

W = kcsusp.WheelLoad.from_engineering
SUSP = {m: kcsusp.load_model(FIVE_LINK_TOML, mode=m) for m in ("kinematic", "compliant")}

loads = st.fixed_dictionaries({
    "fx": st.floats(-3000, 3000), "fy": st.floats(-3000, 3000), "fz": st.floats(2500, 5500),
    "mx": st.floats(-150, 150), "my": st.floats(-150, 150), "mz": st.floats(-200, 200),
    "traction": st.floats(-1500, 1500),
})


@settings(max_examples=25, deadline=None)
@given(load=loads, rack_mm=st.floats(-20, 20), mode=st.sampled_from(["kinematic", "compliant"]),
       load_point=st.sampled_from(["moving", "fixed"]))
def test_random_loads_balance(load, rack_mm, mode, load_point):
    susp = SUSP[mode]
    res = solve(susp, load=W(**load, load_point=load_point), rack_travel=rack_mm * 1e-3)
    if not res.converged:  # allowed, but then it must say why and keep the last equilibrium
        assert res.status in ("fold", "no-convergence", "unstable", "lock-up") and res.message
        return
    assert_balanced(res)
    again = solve(susp, load=res.inputs.load, rack_travel=res.inputs.rack_travel, warm_start=res)
    assert again.converged and again.iterations <= 1
    assert np.max(np.abs(again.wheel_centre - res.wheel_centre)) < 1e-12
