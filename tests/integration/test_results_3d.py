"""`formation suite --scenarios FILE...` flies 3-D scenario files, judges them by the 3-D acceptance and rewrites a
results page below its marker, keeping its text above (docs/three-d-results.md, regenerated this way)."""

from __future__ import annotations

from pathlib import Path

import pytest

from testbed.cli.main import EXIT_BAD_INPUT, main
from testbed.studies.suite import follower_figures

ROOT = Path(__file__).resolve().parents[2]
CLIMB = ROOT / "scenarios" / "3d" / "climbing_turn.yaml"


def test_the_results_page_is_regenerated_below_its_marker(tmp_path: Path, capsys) -> None:
    page = tmp_path / "results.md"
    page.write_text("# Head kept\n\nprose\n\n<!-- 3-D table -->\nan old table\n")
    code = main(["suite", "--scenarios", str(CLIMB), "--plant", "simplified", "--workers", "1", "--out", str(page)])
    text = page.read_text()
    assert code == 0, capsys.readouterr().out  # the climbing turn passes on the simplified plant
    assert text.startswith("# Head kept\n\nprose\n\n<!-- 3-D table -->\n| formation |")
    assert "an old table" not in text
    row = next(line for line in text.splitlines() if line.startswith("| climbing_turn |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:3] == ["climbing_turn", "4", "simplified"] and cells[-1] == "passed"
    assert len(cells) == 11  # ... max |e_cross| and the turn RMS of the worst follower before the verdict
    assert float(cells[-2]) <= 0.5 and float(cells[-3]) > 0.0
    assert "simplified: 1 of 1 flights pass (0 refused before flight)." in text


def test_follower_figures_take_the_worst_follower_and_skip_the_unknown() -> None:
    three_d = {
        "convergence_m": 1.0,
        "per_follower": [
            {"uav": 1, "max_abs_e_cross_m": 0.3, "segments": {"turn": {"rms_m": None}}},
            {"uav": 2, "max_abs_e_cross_m": 1.5, "segments": {"turn": {"rms_m": 0.2}}},
            {"uav": 3, "max_abs_e_cross_m": None, "segments": {"turn": {"rms_m": 0.4}}},
        ],
    }
    assert follower_figures(three_d) == {"e_cross_max_m": 1.5, "turn_rms_m": 0.4}
    assert follower_figures(None) == {"e_cross_max_m": None, "turn_rms_m": None}


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (("--scenarios", str(ROOT / "scenarios" / "paper_diamond.yaml")), "a 2-D scenario"),
        (("--scenarios", str(CLIMB), "--3d", "2"), "not with --3d or --random"),
    ],
)
def test_scenarios_refuses_a_2d_file_and_a_second_source_before_flying(capsys, argv, says) -> None:
    assert main(["suite", *argv]) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert says in captured.err and len(captured.err.strip().splitlines()) == 1 and not captured.out
