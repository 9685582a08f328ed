"""The one rule for compiled kernels (:mod:`redres.core.compiled`)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from redres.core import compiled


def _double(x):  # type: ignore[no-untyped-def]
    return 2.0 * x


def test_without_numba_a_kernel_is_the_function_itself(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled, "COMPILED", False)
    assert compiled.jit(_double) is _double
    assert compiled.interpreted(_double) is _double


@pytest.mark.skipif(not compiled.COMPILED, reason="numba (the 'fast' extra) is not installed")
def test_kernels_compile_on_their_first_call_and_give_the_interpreted_numbers() -> None:
    # A fresh interpreter: importing the pattern-search kernel (which calls the planar geometry
    # kernel's functions) imports no numba; its first call compiles both modules' kernels.
    code = (
        "import json, sys, numpy as np, redres\n"
        "from redres.core.compiled import interpreted\n"
        "from redres.planar import geometry_kernel as g\n"
        "from redres.solvers.pattern_search import kernel as k\n"
        "from redres.solvers.pattern_search.kernel_driver import pack_step\n"
        "before = 'numba' in sys.modules\n"
        "p = redres.build_problem(redres.load_scenario('paper-circle'))\n"
        "data_f, data_i = pack_step(p.step(1, p.initial_joints))\n"
        "x = p.initial_joints + 0.01\n"
        "c = k.constraint_buffer(data_i)\n"
        "f = k.evaluate(x, data_f, data_i, c)\n"
        "print(json.dumps({'before': before, 'after': 'numba' in sys.modules,\n"
        "    'dispatcher': type(k.evaluate).__name__,\n"
        "    'geometry': type(g.link_clearance).__name__,\n"
        "    'f': f, 'c': c.tolist(), 'x': x.tolist()}))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    found = json.loads(out.splitlines()[-1])
    assert not found["before"] and found["after"]
    assert found["dispatcher"] == found["geometry"] == "CPUDispatcher"
    # The same evaluation with its own loops interpreted here.
    import redres
    from redres.solvers.pattern_search import kernel as k
    from redres.solvers.pattern_search.kernel_driver import pack_step

    problem = redres.build_problem(redres.load_scenario("paper-circle"))
    data_f, data_i = pack_step(problem.step(1, problem.initial_joints))
    c = k.constraint_buffer(data_i)
    f = compiled.interpreted(k.evaluate)(np.array(found["x"]), data_f, data_i, c)
    assert f == found["f"] and c.tolist() == found["c"]
