"""The files a planar scenario copies into a result folder: its TOML and its poses CSV."""

from __future__ import annotations

from pathlib import Path

from redres.io.atomic import write_text_atomic
from redres.planar.scenario import PlanarScenario


def write_planar_scenario_copy(out_dir: Path, scenario: PlanarScenario, header: str = "") -> None:
    """``scenario.toml`` (``header`` + the text) plus the poses CSV it names relatively."""
    write_text_atomic(out_dir / "scenario.toml", header + scenario.text)
    if scenario.poses_file is not None:
        for line in scenario.text.splitlines():
            key, _, value = line.partition("=")
            if key.strip() == "file":
                relative = value.split("#")[0].strip().strip("\"'")
                if not Path(relative).is_absolute():
                    source = Path(scenario.poses_file).read_text(encoding="utf-8")
                    write_text_atomic(out_dir / relative, source)
