"""Opt-in: Mitsuba 3's own chi-square test of rendeq's Mitsuba plugin
(src/export/rendeq_plugins.py): its sampler against its pdf, for every
model of the Phong family at exponents 1, 10 and 200 and two incidence
angles, at a family-wise alpha of 0.01. Needs `pip install mitsuba`; exits 1 if a case is rejected.

    python3 tests/peers/mitsuba_plugin_chi2.py [VARIANT]   # default llvm_ad_rgb

Each cell's pdf is integrated on 16 x 16 points (`ires`): at Mitsuba's
default of 4 x 4 the exponent-200 lobe, 0.1 rad wide, is integrated too
coarsely and fails by the quadrature's error, not the sampler's.
"""

import math
import os
import runpy
import sys

import mitsuba as mi

mi.set_variant(sys.argv[1] if len(sys.argv) > 1 else "llvm_ad_rgb")
here = os.path.dirname(os.path.abspath(__file__))
runpy.run_path(os.path.join(here, "..", "..", "src", "export", "rendeq_plugins.py"))
from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain  # noqa: E402

rejected = []
for model in ["phong", "blinn_phong", "phong_classic", "blinn_phong_classic"]:
    for n in [1.0, 10.0, 200.0]:
        extra = (
            f'<string name="model" value="{model}"/>'
            '<rgb name="kd" value="0.3, 0.2, 0.1"/><rgb name="ks" value="0.5, 0.5, 0.5"/>'
            f'<float name="exponent" value="{n}"/>'
        )
        for theta in [0.2, 1.2]:
            wi = [math.sin(theta), 0.0, math.cos(theta)]
            sample, pdf = BSDFAdapter("rendeq_phong", extra, wi=wi)
            test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3,
                                 sample_count=200_000, ires=16)
            # Sidak over the 24 cases: a family-wise false-alarm rate of 0.01
            ok = test.run(0.01, test_count=24, quiet=True)
            print(f"{model:20s} n = {n:5.0f}  theta_o = {theta:.1f}  p = {test.p_value:.3f}  "
                  f"{'pass' if ok else 'REJECTED'}")
            if not ok:
                rejected.append((model, n, theta))
print(f"{24 - len(rejected)} of 24 cases pass")
sys.exit(1 if rejected else 0)
