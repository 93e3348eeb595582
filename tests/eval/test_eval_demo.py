"""The scripted oracle demo (percept.eval.demo) still seats the round peg from the table."""
import json

from percept.eval.demo import main


def test_demo_seats_the_peg_without_video(tmp_path, capsys):
    r = main(["--no-video", "--out", str(tmp_path)])
    assert r["success"] and abs(r["depth_remaining_mm"]) < 0.2
    assert json.loads((tmp_path / "result.json").read_text())["success"] is True
    assert list(r["phases"]) == ["above_object", "at_grasp", "grasped", "lifted", "above_hole", "aligned", "inserted"]
