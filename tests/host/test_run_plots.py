"""host.run_plots writes valid PNGs of the requested size that actually show the run."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from hil.plant.surface import LineSurface
from host.bus_log import decode_messages, read_bus_log
from host.run_plots import plot_compare, plot_run

from .conftest import synthetic_frames


def _image(path):
    with Image.open(path) as im:
        im.verify()                      # a complete, uncorrupted PNG
    with Image.open(path) as im:
        assert im.format == "PNG"
        return im.size, np.asarray(im.convert("L"), dtype=float)


def test_plot_run_png(tmp_path, synthetic):
    log = decode_messages(synthetic.messages)
    out = plot_run(log, tmp_path / "sub" / "run.png", size_px=(900, 700),
                   surface=LineSurface((0.0, 0.6), (0.0, -1.0)))
    assert out == tmp_path / "sub" / "run.png" and out.is_file()
    size, pixels = _image(out)
    assert size == (900, 700)
    assert pixels.std() > 10             # not a blank canvas


def test_plot_of_another_run_differs(tmp_path, synthetic):
    a = plot_run(decode_messages(synthetic.messages), tmp_path / "a.png")
    short = decode_messages(synthetic_frames(300).messages)
    b = plot_run(short, tmp_path / "b.png")
    (sa, pa), (sb, pb) = _image(a), _image(b)
    assert sa == sb == (1200, 1000)
    assert np.abs(pa - pb).mean() > 0.5   # the data is drawn, not only the axes


def test_plot_compare_png(tmp_path, synthetic, bench_run):
    out = plot_compare(decode_messages(synthetic.messages), read_bus_log(bench_run.log_path),
                       tmp_path / "cmp.png", labels=("synthetic", "bench"), size_px=(800, 1000))
    size, pixels = _image(out)
    assert size == (800, 1000) and pixels.std() > 10


def test_a_too_small_figure_is_refused(tmp_path, synthetic):
    with pytest.raises(ValueError, match="100 x 100"):
        plot_run(decode_messages(synthetic.messages), tmp_path / "x.png", size_px=(50, 400))
