"""``python -m redres.solvers.self_motion.aot_build``: compile ``self_motion``'s kernels ahead
of time into the module :mod:`redres.solvers.self_motion.aot` loads (about 30 s, once).

Apart from :mod:`.aot` because building needs the kernels (and numba) that loading must not.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from redres.core.cache import user_cache_dir
from redres.solvers.self_motion.aot import SIGNATURES, module_name


def build(folder: Path | None = None) -> Path:
    """Compile the kernels into ``folder`` (default the user cache folder); the module's path."""
    with warnings.catch_warnings():  # pycc is "pending deprecation" since numba 0.57
        warnings.simplefilter("ignore")
        from numba.pycc import CC

    from redres.core.compiled import compile_all
    from redres.solvers.self_motion import kernel

    compile_all()  # kernels calling kernels need numba dispatchers
    target = folder or user_cache_dir()
    if target is None:
        raise SystemExit("error: REDRES_CACHE_DIR turns the cache off: no folder to build into")
    target.mkdir(parents=True, exist_ok=True)
    name = module_name()
    cc = CC(name)
    cc.output_dir = str(target)
    cc.verbose = False
    cc.target_cpu = "host"  # as the JIT does: the module is built where it runs
    kernels = kernel.JIT_KERNELS
    for function, signature in SIGNATURES.items():
        jitted = kernels[function]
        cc.export(function, signature)(getattr(jitted, "py_func", jitted))
    cc.compile()
    found = [p for p in target.iterdir() if p.name.startswith(name + ".")]
    if not found:
        raise RuntimeError(f"numba.pycc wrote no module {name} into {target}")
    return found[0]


def main() -> int:
    """``python -m redres.solvers.self_motion.aot``: build the module, print where it is."""
    try:
        path = build()
    except ImportError:
        print(
            "error: compiling ahead of time needs numba: pip install 'redres[fast]'",
            file=sys.stderr,
        )
        return 2
    print(f"compiled self_motion's kernels into {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
