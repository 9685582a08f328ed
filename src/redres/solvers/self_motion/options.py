"""Options of the self-motion methods ``self_motion`` (sequential) and ``dynamic_programming``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from redres.core.limits import require_option_cap
from redres.errors import OptionError

TieBreak = Literal["redundant_joints", "euclidean", "none"]
"""How equal-cost samples are ordered (defined here, not in :mod:`.samples`, so that the
options load without the compiled kernels; :mod:`.samples` documents the choices)."""

IkBackend = Literal["auto", "eaik", "numeric"]

BOUND_WORK_PER_POSE = 5e6
"""Default work budget per pose of ``dynamic_programming``'s lower bound (box-to-box
distances, :mod:`redres.bounds.branch_and_bound`): paper-circle's tolerance bound reaches a
3 % gap with it (docs/lower-bound.md)."""


def parse_locked_joints(text: str) -> tuple[int, ...] | None:
    """``"auto"`` -> None, ``"3"`` or ``"3, 7"`` -> joint numbers (from 1)."""
    if text.strip() == "auto":
        return None
    try:
        joints = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise OptionError(
            "locked_joints", text, '"auto" or joint numbers like "7" or "3,7"'
        ) from None
    if any(j < 1 for j in joints):
        raise OptionError("locked_joints", text, "joint numbers from 1")
    return joints


def seed_method_names(text: str) -> tuple[str, ...]:
    """``"slsqp, pattern_search"`` -> the names (``""``: none); each must be a method."""
    names = tuple(part.strip() for part in text.split(",") if part.strip())
    from redres.methods.registry import (
        METHODS,
    )  # the registry, loaded by the time options are built

    for name in names:
        if METHODS and name not in METHODS:
            raise OptionError("seed_methods", text, 'method names like "slsqp, pattern_search"')
        if name == "dynamic_programming":
            raise OptionError("seed_methods", text, "per-pose methods (not dynamic_programming)")
    return names


def _require(name: str, value: float, ok: bool, expected: str) -> None:
    if not ok:
        raise OptionError(name, value, expected)


@dataclass(frozen=True)
class SelfMotionOptions:
    """Settings of the exact sequential optimum (``self_motion``).

    At each pose the step cost ‖q − q_prev‖ is minimised over the whole self-motion manifold:
    both elbow branches and the full range of the redundant joints.

    On URDF arms (:mod:`redres.solvers.self_motion.spatial`) ``samples`` (per turn of each redundant
    coordinate), ``candidates``, ``zoom_points``, ``tolerance``, ``use_step_box``,
    ``locked_joints`` and ``ik_backend`` apply; ``window``, ``random_samples``,
    ``max_evaluations`` and ``tie_break`` are planar only.

    Attributes:
        samples: r = 1: grid points over the redundant joint's range (one turn, or its bounds),
            so the spacing is 2π/samples [rad] (720: 0.5°). The grid contains q_prev's own
            value, where the 1-norm cost has a kink.
        window: half-width of the first scan around q_prev's redundant joint [rad]. Since
            ‖Δq‖_p ≥ |Δq_1|, nothing outside ±c of q_prev can beat a cost c, so the scan widens
            (to the best cost found, at least doubling, or to the whole turn) until its best
            cost is within the window: the result is the same as scanning the whole range.
        candidates: number of grid local minima (over both branches) refined; the best refined
            one is returned.
        zoom_points: points per level of the bracket refinement around the best sample (odd,
            :func:`~.zoom.zoom_minimize`); each level shrinks the bracket by
            (zoom_points − 1)/2.
        tolerance: refinement stops once the bracket half-width is below it [rad].
        random_samples: r ≥ 2: number of seeded uniform samples of the r redundant joints in
            the pruned box around the previous configuration (whose own values are added),
            from which the ``candidates`` best are refined with Nelder-Mead.
        max_evaluations: r ≥ 2: most cost evaluations of each Nelder-Mead run.
        tie_break: secondary cost among configurations of equal step cost (the 1-norm cost is
            exactly flat along the self-motion wherever all joints move the same way):
            ``"redundant_joints"`` the least motion of the redundant joints, ``"euclidean"``
            the least ‖Δq‖₂, ``"none"`` whatever the grid finds first (resolution-dependent).
            See :data:`~redres.solvers.self_motion.samples.TieBreak`.
        use_step_box: also impose the per-step box q_prev ± step_bounds (off by default: the
            method looks for the best configuration anywhere on the self-motion manifold).
        locked_joints: URDF arms only: the joints held as redundant coordinates, comma
            separated joint numbers from 1 (``"auto"``: the first set with which EAIK solves
            the arm, the last n − 6 tried first: joint 7 of a Panda, joint 1 of a Fetch, whose
            wrist EAIK cannot decompose with joint 7 held; ``Result.info["locked_joints"]``
            says which); with a free tool axis its angle is a redundant coordinate too.
        ik_backend: URDF arms only: ``"auto"`` (EAIK, the ``ik`` extra, where it decomposes the
            chain, else numeric), ``"eaik"`` or ``"numeric"`` (damped Newton from seeded starts).
    """

    samples: int = 720
    window: float = 0.3
    candidates: int = 4
    zoom_points: int = 65
    tolerance: float = 1e-9
    random_samples: int = 4096
    max_evaluations: int = 1000
    tie_break: TieBreak = "redundant_joints"
    use_step_box: bool = False
    locked_joints: str = "auto"
    ik_backend: IkBackend = "auto"

    def __post_init__(self) -> None:
        _require("samples", self.samples, self.samples >= 3, "an integer >= 3")
        parse_locked_joints(self.locked_joints)
        _require("window", self.window, self.window > 0.0, "a number > 0")
        _require("candidates", self.candidates, self.candidates >= 1, "an integer >= 1")
        # A level narrows the bracket by (P - 1)/2 with P = zoom_points rounded up to odd: 3
        # points would keep it as wide as it was, and the refinement would never end.
        _require(
            "zoom_points",
            self.zoom_points,
            self.zoom_points >= 4,
            "an integer >= 4 (3 points never narrow the bracket)",
        )
        _require("tolerance", self.tolerance, self.tolerance > 0.0, "a number > 0")
        _require("random_samples", self.random_samples, self.random_samples >= 1, ">= 1")
        require_option_cap("samples", self.samples, "samples")
        require_option_cap("random_samples", self.random_samples, "samples")
        require_option_cap("zoom_points", self.zoom_points, "zoom points")
        require_option_cap("candidates", self.candidates, "candidates")


@dataclass(frozen=True)
class DynamicProgrammingOptions:
    """Settings of the global optimum over the whole path (``dynamic_programming``).

    On URDF arms (:mod:`redres.solvers.global_path.spatial`) ``samples``, ``band_deg``,
    ``refine_levels`` (exact-tracking tube levels), ``refine_width`` (tube half-width in
    spacings), ``tolerance``, ``use_step_box``, ``refine``, ``refine_iterations``,
    ``locked_joints``, ``ik_backend``, ``workers``, ``scheduler``, ``sequential_seed`` and
    ``seed_methods`` apply; ``lp_iterations``, ``refine_factor`` and ``check_halved`` are
    planar only (``seed_methods`` applies to both).

    Attributes:
        samples: grid points per turn of each sampled joint (spacing 2π/samples [rad]). With
            r = 1 every joint gets its own chart (:mod:`~redres.solvers.self_motion.charts`),
            so a pose has up to 2·n·samples states; with r ≥ 2 the first r joints share a
            product grid of ⌊samples^(1/r)⌉ values each (2·that^r states). Grids are anchored
            at the initial joints and shared by every pose.
        band_deg: largest change of joint 1 (r = 1) or of each redundant joint (r ≥ 2) between
            consecutive poses that the graph search considers [deg]; the first step, from the
            initial joints, is free.
        lp_iterations: most linear programmes of the whole-path refinement of 1- and ∞-norm
            costs (:mod:`~redres.solvers.self_motion.slp`; 0: no refinement).
        refine_levels: most levels of the tube refinement used for the 2-norm cost.
        refine_factor: refinement ratio of the grid spacing per tube level.
        refine_width: tube half-width in spacings of the previous level.
        tolerance: the refinements stop once the trust radius or the spacing is below it [rad].
        check_halved: also solve with half the samples (same band) and report that total in
            ``Result.info`` as convergence evidence.
        sequential_seed: also solve sequentially (``self_motion``) and refine that path instead
            of the graph search's when it is cheaper, so the result is never worse than the
            sequential optimum (it matters with r ≥ 2, where the grid is coarse, and for the
            ∞-norm; on ``paper-circle`` with the 1-norm the graph search's path is cheaper).
            URDF arms too, where it also finds a path the grid cannot follow (a step limit
            finer than the grid's spacing).
        seed_methods: other per-pose methods (comma separated, default options) whose
            complete paths are candidate starts of the refinement too, e.g. ``"slsqp"``: the
            result is then never worse than theirs (each costs its own run; needs ``refine``).
        use_step_box: impose the per-step box |q_i − q_(i−1)| ≤ step_bounds on every transition.
        refine: refine the exact-tracking optimum inside the pose tolerance (every pose at once,
            :mod:`~redres.solvers.refine`) and return that path; ``Result.info`` keeps the
            exact-tracking total and the gain.
        refine_iterations: most linear programmes of that refinement.
        locked_joints: URDF arms: as for ``self_motion``.
        ik_backend: URDF arms: as for ``self_motion``.
        workers: URDF arms: local processes sampling the poses' layers (1: in this process).
        scheduler: URDF arms: a dask scheduler address for the layers (``redres sweep``'s
            ``--scheduler``); empty: local.
        gap: the target of the lower bound's refinement, (total − bound) / total
            (:mod:`redres.bounds`).
        bound_work_per_pose: work budget of the lower bound's branch-and-bound (planar arms)
            per pose of the path, in box-to-box distances: it stops at the same round on every
            machine (about 3e7 a CPU second on a 2-core EPYC), and scales with the path as the
            global method's own time does (paper-circle: 6e8, about 4 × its solve's CPU time);
            0: only the tool-displacement bound, which takes milliseconds.
        bound_time_s: time budget of the lower bound's branch-and-bound [s] on top of the
            work budget (inf: none; 0: only the tool-displacement bound).
        bound_stride: poses per edge of the bound's graph (1: every pose; 0: 7 layers with
            the tolerance, 10 with exact tracking, on up to 120 poses; beyond, a layer every
            18 poses, 12 with exact tracking).
        bound_cells: initial cells per turn of the redundant coordinates, per branch.
    """

    samples: int = 180
    band_deg: float = 5.0
    lp_iterations: int = 100
    refine_levels: int = 12
    refine_factor: int = 8
    refine_width: int = 2
    tolerance: float = 1e-10
    check_halved: bool = True
    sequential_seed: bool = True
    use_step_box: bool = False
    refine: bool = True
    refine_iterations: int = 60
    locked_joints: str = "auto"
    ik_backend: IkBackend = "auto"
    workers: int = 1
    scheduler: str = ""
    gap: float = 0.01
    bound_work_per_pose: float = BOUND_WORK_PER_POSE
    bound_time_s: float = float("inf")
    bound_stride: int = 0
    bound_cells: int = 2048
    seed_methods: str = ""

    def __post_init__(self) -> None:
        parse_locked_joints(self.locked_joints)
        seed_method_names(self.seed_methods)
        _require("gap", self.gap, 0.0 <= self.gap < 1.0, "a number in [0, 1)")
        _require(
            "bound_work_per_pose",
            self.bound_work_per_pose,
            self.bound_work_per_pose >= 0.0,
            "a number >= 0",
        )
        _require("bound_time_s", self.bound_time_s, self.bound_time_s >= 0.0, "a number >= 0")
        _require("bound_stride", self.bound_stride, self.bound_stride >= 0, "an integer >= 0")
        _require("bound_cells", self.bound_cells, self.bound_cells >= 2, "an integer >= 2")
        _require("workers", self.workers, self.workers >= 1, "an integer >= 1")
        _require("samples", self.samples, self.samples >= 4, "an integer >= 4")
        require_option_cap("samples", self.samples, "samples")
        if self.scheduler:
            from redres.core.parallel import check_scheduler_address
            from redres.errors import RedresError

            try:
                check_scheduler_address(self.scheduler, "option 'scheduler'")
            except RedresError:
                expected = "a tcp://host:port address (tls:// and ucx:// are not supported)"
                raise OptionError("scheduler", self.scheduler, expected) from None
        _require("band_deg", self.band_deg, self.band_deg > 0.0, "a number > 0")
        _require("refine_factor", self.refine_factor, self.refine_factor >= 2, "an integer >= 2")
        _require("refine_width", self.refine_width, self.refine_width >= 1, "an integer >= 1")
        _require("tolerance", self.tolerance, self.tolerance > 0.0, "a number > 0")
