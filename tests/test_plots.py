"""The pictures: they exist, are not blank, and draw the scenario where it is.

Most tests use the first 10 poses of paper-circle (a second or two to solve). The pixel tests
map data coordinates [m] to pixels with the axes' own transform and check colours there.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import io
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from redres.cli import main
from redres.errors import MissingExtraError, RedresError
from redres.plots import (
    arm_figure,
    geometry,
    load_geometry,
    style,
    write_compare_plot,
    write_plots,
)
from redres.plots.backend import pixel_mapper, png_bytes, require_matplotlib
from redres.plots.clearance import clearance_figure
from redres.plots.compare_plot import compare_figure
from redres.plots.data import drawn_poses, every_kth_label, runs_of
from redres.plots.joints import box_lines, joints_figure
from redres.plots.motion import MAX_FRAMES, frame_poses, motion_figure, motion_gif_bytes

from .short_run import make_short_run

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("matplotlib") is None, reason="needs the plots extra (matplotlib)"
)
WHITE = (255, 255, 255)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_short_run(tmp_path_factory.mktemp("plots") / "run", steps=10)


def rgb(color: str) -> tuple[int, int, int]:
    value = color.lstrip("#")
    return (int(value[0:2], 16), int(value[2:4], 16), int(value[4:6], 16))


def close(pixel: tuple[int, ...], color: tuple[int, int, int], tol: int = 30) -> bool:
    return all(abs(int(a) - b) <= tol for a, b in zip(pixel[:3], color, strict=True))


def non_background_fraction(image: Image.Image) -> float:
    pixels = np.asarray(image.convert("RGB"), dtype=int)
    return float(np.mean(np.any(pixels < 245, axis=-1)))


def segment_pixel_distance(point: np.ndarray, polylines: list[np.ndarray]) -> float:
    """Smallest distance [px] from ``point`` to any segment of the polylines (pixel coords)."""
    best = math.inf
    for line in polylines:
        if len(line) == 1:
            best = min(best, float(np.linalg.norm(point - line[0])))
            continue
        a, ab = line[:-1], np.diff(line, axis=0)
        length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
        t = np.clip(np.sum((point - a) * ab, axis=1) / length2, 0.0, 1.0)
        best = min(best, float(np.min(np.linalg.norm(point - (a + t[:, None] * ab), axis=1))))
    return best


def test_forward_kinematics_of_the_pictures_is_eq_9(run_dir: Path) -> None:
    """Joints and control points against a plain re-implementation of eq. (9)."""
    geo = load_geometry(run_dir)
    lengths = np.array(geo.scenario.robot.link_lengths)
    for row, q in enumerate(geo.trajectory):
        angles = np.cumsum(q)
        tips = np.cumsum(lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], 1), 0)
        expected = np.vstack([[0.0, 0.0], tips])
        np.testing.assert_allclose(geo.joints[row], expected, atol=1e-12)
        for c, (link, fraction) in enumerate(geo.scenario.clearance.control_points):
            point = expected[link - 1] + fraction * (expected[link] - expected[link - 1])
            np.testing.assert_allclose(geo.control_points[row, c], point, atol=1e-12)
            distance = np.linalg.norm(point - np.array([0.2, 0.0])) - 0.03
            assert geo.point_clearance[row, c] == pytest.approx(distance, abs=1e-12)
    assert geo.n_solved == 10
    assert not geo.unmet().any()


def test_write_plots_writes_four_non_blank_pictures_and_the_replay(run_dir: Path) -> None:
    written = write_plots(run_dir)
    assert [p.name for p in written] == [
        "arm.png",
        "joints.png",
        "clearance.png",
        "motion.gif",
        "viewer.html",
    ]
    sizes = {"arm.png": (800, 840), "joints.png": (960, 650), "clearance.png": (800, 750)}
    for name, size in sizes.items():
        image = Image.open(run_dir / name)
        assert image.size == size
        fraction = non_background_fraction(image)
        assert 0.05 < fraction < 0.9, (name, fraction)
        assert np.asarray(image.convert("L"), dtype=float).std() > 10
    gif = Image.open(run_dir / "motion.gif")
    assert gif.n_frames == len(frame_poses(10)) == 11
    assert gif.size == (320, 320)
    assert (run_dir / "motion.gif").stat().st_size < 2_000_000


def test_arm_picture_draws_the_obstacle_where_the_scenario_puts_it(run_dir: Path) -> None:
    geo = load_geometry(run_dir)
    figure = arm_figure(geo)
    ax = figure.axes[0]
    image = Image.open(io.BytesIO(png_bytes(figure))).convert("RGB")
    assert image.size == (800, 840)
    to_pixel = pixel_mapper(figure, ax)
    (obstacle,) = geo.scenario.obstacles
    center, r = np.array(obstacle.center), obstacle.radius
    assert tuple(center) == (0.2, 0.0)

    # Everything else that is drawn, in pixels: arms, control point traces, the path.
    drawn = [geo.joints[i] for i in range(geo.joints.shape[0])]
    drawn += [geo.control_points[:, c] for c in range(geo.control_points.shape[1])]
    drawn.append(geo.scenario.targets[:, :2])
    drawn_px = [to_pixel(line) for line in drawn]
    legend = ax.get_legend().get_window_extent()

    def pixel_at(point: np.ndarray) -> tuple[int, ...]:
        column, row = np.round(to_pixel(point)).astype(int)
        return tuple(image.getpixel((int(column), int(row))))

    def free(point: np.ndarray, margin: float = 10.0) -> bool:
        p = to_pixel(point)
        in_legend = legend.x0 - 5 <= p[0] <= legend.x1 + 5 and (
            legend.y0 - 5 <= image.size[1] - p[1] <= legend.y1 + 5
        )
        return not in_legend and segment_pixel_distance(p, drawn_px) > margin

    angles = np.radians(np.arange(0, 360, 5))
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    checked = [p for p in center + r * ring if free(p)]
    assert len(checked) >= 20  # most of the outline is clear of the arm on 10 poses
    for point in checked:
        assert close(pixel_at(point), rgb(style.OBSTACLE_EDGE)), (point, pixel_at(point))
    # Well inside the disc and off every line: the fill colour.
    inside = [p for p in center + 0.5 * r * ring if free(p)]
    assert len(inside) >= 20
    for point in inside:
        assert close(pixel_at(point), rgb(style.OBSTACLE_FILL)), (point, pixel_at(point))
    # Outside the disc and the d0 ring, off every line: background (white or grid), no red.
    outside = [p for p in center + 3.0 * r * ring if free(p)]
    assert len(outside) >= 20
    for point in outside:
        pixel = pixel_at(point)
        assert close(pixel, WHITE, tol=12) or close(pixel, rgb(style.GRID), tol=12), pixel
    # The swapped centre (0, 0.2) as printed in the paper holds no obstacle.
    assert not close(pixel_at(np.array([0.0, 0.2 - r])), rgb(style.OBSTACLE_EDGE), tol=60)


def test_arm_picture_draws_the_d0_ring_and_the_initial_configuration(run_dir: Path) -> None:
    geo = load_geometry(run_dir)
    figure = arm_figure(geo)
    ax = figure.axes[0]
    image = Image.open(io.BytesIO(png_bytes(figure))).convert("RGB")
    to_pixel = pixel_mapper(figure, ax)
    center, r, d0 = np.array([0.2, 0.0]), 0.03, geo.d0

    def pixel_at(point: np.ndarray) -> tuple[int, ...]:
        column, row = np.round(to_pixel(point)).astype(int)
        return tuple(image.getpixel((int(column), int(row))))

    def ring_fraction(radius: float) -> float:
        angles = np.radians(np.arange(180, 360, 1.0))  # the half the 10 poses leave free
        points = center + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        hits = [close(pixel_at(p), rgb(style.RING), tol=50) for p in points]
        return sum(hits) / len(hits)

    assert ring_fraction(r + d0) > 0.3  # dashed: about half of it is drawn
    assert ring_fraction(r + 2 * d0) < 0.02
    # The initial configuration in black, on top: midpoints of its first three links.
    for link in range(3):
        middle = (geo.joints[0, link] + geo.joints[0, link + 1]) / 2
        assert close(pixel_at(middle), rgb(style.INITIAL), tol=40), (link, pixel_at(middle))


def test_arm_picture_draws_the_desired_path_on_top_of_the_obstacle_and_the_arms(
    run_dir: Path,
) -> None:
    """paper-circle's path runs along the obstacle's outline: it must not vanish under it."""
    geo = load_geometry(run_dir)
    ax = arm_figure(geo).axes[0]
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    (path,) = [
        h for h, label in zip(legend.legend_handles, labels, strict=True) if label == "desired path"
    ]
    (drawn,) = [line for line in ax.get_lines() if line.get_color() == style.PATH]
    np.testing.assert_allclose(drawn.get_xydata(), geo.scenario.targets[:, :2])
    assert path.get_color() == style.PATH
    assert drawn.get_zorder() > max(patch.get_zorder() for patch in ax.patches)
    arms = [line for line in ax.get_lines() if line.get_marker() == "o" and line is not drawn]
    assert drawn.get_zorder() > min(line.get_zorder() for line in arms)  # the k-th poses
    assert drawn.get_path_effects()  # a halo keeps it readable on the dark red outline
    assert "arm at every pose (colour: pose index)" in labels  # 10 poses: every one is drawn


def test_the_stride_of_the_drawn_arms_reads_as_an_ordinal() -> None:
    assert every_kth_label(1) == "arm at every pose"
    assert every_kth_label(2) == "arm every 2nd pose"
    assert every_kth_label(3) == "arm every 3rd pose"
    assert every_kth_label(5) == "arm every 5th pose"
    assert every_kth_label(11) == "arm every 11th pose"
    assert every_kth_label(12) == "arm every 12th pose"
    assert every_kth_label(21) == "arm every 21st pose"
    assert every_kth_label(42) == "arm every 42nd pose"
    assert every_kth_label(113) == "arm every 113th pose"


def test_joints_picture_labels_coinciding_box_lines_jointly(run_dir: Path) -> None:
    """paper-circle's box is 4, 7, 8, 4 deg: q1 and q4 share one line, and both show."""
    geo = load_geometry(run_dir)
    assert box_lines(geo.scenario.solver.step_bounds) == [([2], 8.0), ([1], 7.0), ([0, 3], 4.0)]
    figure = joints_figure(geo)
    bottom = figure.axes[1]
    legend = bottom.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["q3 box", "q2 box", "q1, q4 box"]
    at_4 = [line for line in bottom.get_lines() if list(line.get_ydata()) == [4.0, 4.0]]
    assert sorted(line.get_color() for line in at_4) == ["C0", "C3"]
    # Dashes taking turns: the later line leaves gaps where the earlier one shows.
    assert all(line.get_linestyle() == "--" for line in at_4)
    # The legend sits right of the panel, over no line.
    figure.canvas.draw()
    assert legend.get_window_extent().x0 > bottom.get_window_extent().x1


@pytest.mark.parametrize("where", [1, 5, 10])
def test_clearance_annotation_stays_inside_the_axes(run_dir: Path, where: int) -> None:
    """The "min ... mm at pose i" text stays inside, also at the first and the last pose."""
    from matplotlib.text import Text

    geo = load_geometry(run_dir)
    clearance = geo.clearance.copy()
    clearance[where] = clearance[1:].min() - 1e-3  # the smallest clearance at pose `where`
    geo = dataclasses.replace(geo, clearance=clearance)
    assert geo.tightest_pose() == where and geo.scenario.n_poses == 10
    figure = clearance_figure(geo)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    axis = figure.axes[0]
    (note,) = axis.texts
    assert note.get_text().endswith(f"at pose {where}")
    # The text alone (the arrow may touch the border: it points at the last pose there).
    box = Text.get_window_extent(note, renderer)
    inside = axis.get_window_extent(renderer)
    assert inside.x0 <= box.x0 and box.x1 <= inside.x1, (box, inside)
    assert inside.y0 <= box.y0 and box.y1 <= inside.y1, (box, inside)


def test_pictures_are_deterministic(run_dir: Path) -> None:
    geo = load_geometry(run_dir)
    assert png_bytes(arm_figure(geo)) == png_bytes(arm_figure(geo))
    assert motion_gif_bytes(geo) == motion_gif_bytes(geo)


def test_motion_frames_are_distinct_and_few() -> None:
    assert frame_poses(120)[0] == 0 and frame_poses(120)[-1] == 120
    assert len(frame_poses(120)) <= MAX_FRAMES
    assert len(frame_poses(1000)) == MAX_FRAMES
    assert frame_poses(0) == [0]


def test_gif_frames_show_the_arm_moving(run_dir: Path) -> None:
    gif = Image.open(io.BytesIO(motion_gif_bytes(load_geometry(run_dir))))
    gif.seek(0)
    first = np.asarray(gif.convert("RGB"), dtype=int)
    gif.seek(gif.n_frames - 1)
    last = np.asarray(gif.convert("RGB"), dtype=int)
    assert np.mean(np.any(first != last, axis=-1)) > 0.005


def test_gif_layout_keeps_every_label_inside_the_frame(run_dir: Path) -> None:
    geo = load_geometry(run_dir)
    figure, show_pose = motion_figure(geo)
    show_pose(geo.n_solved)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    (ax,) = figure.axes
    width, height = figure.canvas.get_width_height()
    boxes = [t.get_window_extent(renderer) for t in (ax.yaxis.label, ax.xaxis.label, ax.title)]
    boxes.append(ax.get_tightbbox(renderer))  # the axes with every tick label
    for box in boxes:
        assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height, box
    # In the frames themselves: nothing is drawn on the border, so nothing runs off it.
    gif = Image.open(io.BytesIO(motion_gif_bytes(geo)))
    for k in range(gif.n_frames):
        gif.seek(k)
        frame = np.asarray(gif.convert("RGB"), dtype=int)
        border = np.concatenate([frame[0], frame[-1], frame[:, 0], frame[:, -1]])
        assert np.all(border >= 245), k


def test_drawn_poses_keep_the_picture_readable() -> None:
    assert drawn_poses(120) == list(range(0, 121, 5))
    assert drawn_poses(10) == list(range(11))
    assert drawn_poses(121)[-1] == 121 and len(drawn_poses(121)) <= 26


def test_partial_and_unmet_trajectories_are_drawn(run_dir: Path, tmp_path: Path) -> None:
    geo = load_geometry(run_dir)
    bad = geo.trajectory[:5].copy()
    bad[3, 0] += 0.2  # pose 3 now misses its target
    partial = geometry(geo.scenario, bad, geo.summary)
    assert partial.n_solved == 4
    assert list(np.flatnonzero(partial.unmet()) + 1) == [3]
    figure = arm_figure(partial)
    labels = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
    assert "pose not met (1)" in labels
    assert "4/10 poses" in figure.axes[0].get_title()


def test_tight_poses_are_the_poses_near_d0(run_dir: Path) -> None:
    geo = load_geometry(run_dir)
    assert geo.tight_poses().size == 0  # the first 10 poses stay > 29 mm from the surface
    assert geo.clearance[1:].min() > 0.029
    margin = float(geo.clearance[1:].max() - geo.d0) + 1e-9  # a margin that takes them all
    assert list(geo.tight_poses(margin)) == list(range(1, 11))
    assert runs_of(np.array([1, 2, 3, 7, 9, 10])) == [(1, 3), (7, 7), (9, 10)]
    assert runs_of(np.array([], dtype=int)) == []


def test_geometry_rejects_a_trajectory_of_the_wrong_width(run_dir: Path) -> None:
    geo = load_geometry(run_dir)
    with pytest.raises(RedresError, match="does not fit"):
        geometry(geo.scenario, np.zeros((3, 3)))


def test_compare_plot_reads_method_folders(run_dir: Path, tmp_path: Path) -> None:
    import shutil

    compare = tmp_path / "cmp"
    shutil.copytree(run_dir, compare / "pattern_search")
    make_short_run(compare / "shorter", steps=6)
    path = write_compare_plot(compare)
    assert path == compare / "compare.png"
    image = Image.open(path)
    assert image.size == (800, 650)
    assert non_background_fraction(image) > 0.03
    assert write_compare_plot(compare, ["shorter"]).is_file()
    with pytest.raises(RedresError, match="no result folder for nope"):
        write_compare_plot(compare, ["nope"])
    with pytest.raises(RedresError, match="not a compare folder"):
        write_compare_plot(tmp_path / "empty")


def test_compare_plot_keeps_identical_curves_visible(run_dir: Path, tmp_path: Path) -> None:
    """Two methods on the same curve: the later one lies thinner and dashed on the earlier."""
    import shutil

    compare = tmp_path / "cmp"
    for name in ("a", "b", "c"):
        shutil.copytree(run_dir, compare / name)
    runs = [dataclasses.replace(load_geometry(compare / n), method=n) for n in ("a", "b", "c")]
    figure = compare_figure(runs)
    for ax in figure.axes:
        lines = [line for line in ax.get_lines() if line.get_label() != "d0 = 15 mm"]
        assert len(lines) == 3
        np.testing.assert_array_equal(lines[0].get_ydata(), lines[1].get_ydata())
        assert len({line.get_linestyle() for line in lines}) == 3
        widths = [line.get_linewidth() for line in lines]
        assert widths == sorted(widths, reverse=True) and len(set(widths)) == 3
        zorders = [line.get_zorder() for line in lines]
        assert zorders == sorted(zorders) and len(set(zorders)) == 3


def test_missing_matplotlib_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(MissingExtraError, match=r"redres\[plots\]"):
        require_matplotlib()


def test_run_plot_without_matplotlib_fails_before_solving(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    out = tmp_path / "out"
    assert main(["run", "--plot", "--out", str(out)]) == 2
    assert "redres[plots]" in capsys.readouterr().err
    assert not out.exists()


def test_cli_run_plot_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from .short_run import short_scenario_text

    scenario = tmp_path / "short.toml"
    scenario.write_text(short_scenario_text(4))
    out = tmp_path / "run"
    assert main(["run", str(scenario), "--out", str(out), "--plot"]) == 0
    captured = capsys.readouterr()
    assert "pictures         arm.png, joints.png, clearance.png, motion.gif, viewer.html" in (
        captured.out
    )
    # No progress bar when stderr is not a terminal: at most the log's lines (one each 10 s,
    # which a loaded machine can reach), never a redrawn line.
    assert "\r" not in captured.err
    assert all(line.startswith("redres: ") for line in captured.err.splitlines())
    for name in ("arm.png", "joints.png", "clearance.png", "motion.gif"):
        (out / name).unlink()
    assert main(["plot", str(out), "--no-gif"]) == 0
    assert (out / "arm.png").is_file() and not (out / "motion.gif").exists()
    assert main(["plot", str(tmp_path / "missing")]) == 2
    assert "not a result folder" in capsys.readouterr().err
