"""The core's own sin/cos: accurate to the bound stated in trig.h, in both builds."""
import numpy as np

BOUND = {"f32": 1.2e-7, "f64": 4e-16}


def test_sincos_error_within_stated_bound(fw):
    s = fw.ffi.new("real_t *")
    c = fw.ffi.new("real_t *")
    dtype = np.float32 if fw.precision == "f32" else np.float64
    # dense over the joint range, plus the quadrant boundaries where reduction is hardest
    xs = np.concatenate([np.linspace(-64.0, 64.0, 100001), np.arange(-40, 41) * np.pi / 4])
    xs = xs.astype(dtype)
    worst = 0.0
    for x in xs:
        fw.lib.hdc_sincos(float(x), s, c)
        worst = max(worst, abs(s[0] - np.sin(float(x))), abs(c[0] - np.cos(float(x))))
    assert worst <= BOUND[fw.precision]


def test_sincos_identity_and_symmetry(fw):
    s = fw.ffi.new("real_t *")
    c = fw.ffi.new("real_t *")
    s2 = fw.ffi.new("real_t *")
    c2 = fw.ffi.new("real_t *")
    for x in np.linspace(0.01, 7.0, 500):
        fw.lib.hdc_sincos(float(x), s, c)
        fw.lib.hdc_sincos(float(-x), s2, c2)
        assert s2[0] == -s[0] and c2[0] == c[0]
        assert abs(s[0] ** 2 + c[0] ** 2 - 1.0) < 1e-6
