import numpy as np
from PIL import Image

from safeland.cli import main
from safeland.sim.scenes import family_names


def test_lists_families_one_per_line_name_first(capsys):
    assert main(["scenes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split("\t")[0] for line in lines] == family_names()
    assert "of the flyable area" in lines[0]


def test_images_written_per_family(tmp_path, capsys):
    assert main(["scenes", "--images", str(tmp_path), "--seeds", "3", "--size", "40"]) == 0
    for name in family_names():
        im = np.asarray(Image.open(tmp_path / f"{name}.png").convert("RGB"))
        assert im.shape == (40, 86, 3)
    capsys.readouterr()
    assert main(["scenes", "--images", str(tmp_path), "--seeds", "x"]) == 2
    out, err = capsys.readouterr()
    assert "--seeds must be comma-separated integers" in err and out == ""  # refused first
