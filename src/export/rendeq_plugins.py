"""rendeq's Phong family as a Mitsuba 3 BSDF plugin, written by `rendeq export
mitsuba` beside a scene that uses it (as NAME_plugins.py).

Import this file after mi.set_variant() and before loading the scene; it
registers the plugin `rendeq_phong` for the variant set (llvm_ad_rgb or
scalar_rgb, or any other RGB variant):

    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import runpy; runpy.run_path("NAME_plugins.py")
    scene = mi.load_file("NAME.xml")

Properties:
    model      "phong" | "phong_classic" | "blinn_phong" | "blinn_phong_classic"
    kd, ks     the diffuse and glossy colours (rgb or a texture)
    kd_texture an optional texture multiplied into kd (a bitmap)
    exponent   the exponent n >= 0

The BRDF, in the shading frame (z the normal), with v the direction to the
viewer and l the light direction, both above the surface, is
kd/pi + ks C(n) cos^n(a) [/ cos(theta_l) for the classic models], where a is
the angle between l and v mirrored about the normal (Phong) or between the
half vector and the normal (Blinn-Phong), and C(n) is (n + 2)/(2 pi) for
Phong, Giesen's (n + 2)(n + 4)/(8 pi (2^(-n/2) + n)) for Blinn-Phong and 1 for
the classic models: rendeq's src/bsdf/phong.rs, derived in
docs/theory/phong.md. The sampling is rendeq's too: the glossy lobe with
probability lum(ks)/(lum(kd) + lum(ks)), drawn about the mirror direction
(Phong) or the normal (the half vector of Blinn-Phong) with density
(n + 1)/(2 pi) cos^n; else the cosine-weighted hemisphere. Directions below
the surface are rejected, and the pdf is the mixture density.
One-sided: wrap it in `twosided` for a surface that scatters on both sides.
"""

import math

import drjit as dr
import mitsuba as mi

MODELS = ("phong", "phong_classic", "blinn_phong", "blinn_phong_classic")


def _luminance(c):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


class RendeqPhong(mi.BSDF):
    def __init__(self, props):
        mi.BSDF.__init__(self, props)
        self.model = props.get("model", "phong")
        if self.model not in MODELS:
            raise ValueError(f"rendeq_phong: model must be one of {MODELS}, got {self.model!r}")
        self.kd = props.get_texture("kd", 0.0)
        self.ks = props.get_texture("ks", 0.0)
        self.kd_texture = props.get_texture("kd_texture") if props.has_property("kd_texture") else None
        self.n = float(props.get("exponent", 1.0))
        self.half_vector = self.model.startswith("blinn")
        self.physical = not self.model.endswith("classic")
        n = self.n
        if self.model == "phong":
            self.norm = (n + 2.0) / (2.0 * math.pi)
        elif self.model == "blinn_phong":
            self.norm = (n + 2.0) * (n + 4.0) / (8.0 * math.pi * (2.0 ** (-n / 2.0) + n))
        else:
            self.norm = 1.0
        flags = mi.BSDFFlags.FrontSide
        if self.kd_texture is not None:
            flags = flags | mi.BSDFFlags.SpatiallyVarying
        diffuse = mi.BSDFFlags.DiffuseReflection | flags
        glossy = mi.BSDFFlags.GlossyReflection | flags
        self.m_components = [diffuse, glossy]
        self.m_flags = diffuse | glossy

    def _colours(self, si, active):
        kd = self.kd.eval(si, active)
        if self.kd_texture is not None:
            kd = kd * self.kd_texture.eval(si, active)
        ks = self.ks.eval(si, active)
        ld, ls = _luminance(kd), _luminance(ks)
        glossy_prob = dr.select(ld + ls > 0, ls / (ld + ls), 0.0)
        return kd, ks, glossy_prob

    def _lobe(self, v, l):
        """cos^n of the lobe's angle, and the glossy sampling density at l."""
        n = self.n
        if self.half_vector:
            h = dr.normalize(v + l)
            c = mi.Frame3f.cos_theta(h)
            lobe = dr.select(c > 0, dr.power(dr.maximum(c, 0.0), n), 0.0)
            v_h = dr.dot(v, h)
            pdf = dr.select(v_h > 0, (n + 1.0) / (2.0 * math.pi) * lobe / (4.0 * v_h), 0.0)
        else:
            r = mi.Vector3f(-v.x, -v.y, v.z)
            c = dr.dot(l, r)
            lobe = dr.select(c > 0, dr.power(dr.maximum(c, 0.0), n), 0.0)
            pdf = (n + 1.0) / (2.0 * math.pi) * lobe
        return lobe, pdf

    def eval_pdf(self, ctx, si, wo, active=True):
        v, l = si.wi, wo
        cos_v, cos_l = mi.Frame3f.cos_theta(v), mi.Frame3f.cos_theta(l)
        valid = active & (cos_v > 0) & (cos_l > 0)
        kd, ks, glossy_prob = self._colours(si, valid)
        lobe, glossy_pdf = self._lobe(v, l)
        if not self.physical:
            lobe = lobe / dr.maximum(cos_l, 1e-30)
        f = kd * dr.inv_pi + ks * (self.norm * lobe)
        pdf = glossy_prob * glossy_pdf + (1.0 - glossy_prob) * cos_l * dr.inv_pi
        value = dr.select(valid, f * cos_l, 0.0)
        return value, dr.select(valid, pdf, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def sample(self, ctx, si, sample1, sample2, active=True):
        v = si.wi
        active = active & (mi.Frame3f.cos_theta(v) > 0)
        _, _, glossy_prob = self._colours(si, active)
        glossy = sample1 < glossy_prob
        # the power-cosine direction about +z: cos = u^(1/(n+1))
        cos_t = dr.power(dr.maximum(sample2.x, 1e-38), 1.0 / (self.n + 1.0))
        sin_t = dr.safe_sqrt(1.0 - cos_t * cos_t)
        s, c = dr.sincos(2.0 * math.pi * sample2.y)
        local = mi.Vector3f(sin_t * c, sin_t * s, cos_t)
        if self.half_vector:
            h = local
            lobe_dir = 2.0 * dr.dot(v, h) * h - v
            lobe_ok = dr.dot(v, h) > 0
        else:
            r = mi.Vector3f(-v.x, -v.y, v.z)
            lobe_dir = mi.Frame3f(r).to_world(local)
            lobe_ok = mi.Bool(True)
        diffuse_dir = mi.warp.square_to_cosine_hemisphere(sample2)
        wo = dr.select(glossy, lobe_dir, diffuse_dir)
        active = active & dr.select(glossy, lobe_ok, True) & (mi.Frame3f.cos_theta(wo) > 0)
        value, pdf = self.eval_pdf(ctx, si, wo, active)
        active = active & (pdf > 0)
        bs = mi.BSDFSample3f()
        bs.wo = wo
        bs.pdf = dr.select(active, pdf, 0.0)
        bs.eta = 1.0
        bs.sampled_component = dr.select(glossy, mi.UInt32(1), mi.UInt32(0))
        bs.sampled_type = dr.select(
            glossy, mi.UInt32(int(mi.BSDFFlags.GlossyReflection)), mi.UInt32(int(mi.BSDFFlags.DiffuseReflection))
        )
        weight = dr.select(active, value / dr.maximum(pdf, 1e-30), 0.0)
        return bs, weight

    def traverse(self, callback):
        pass

    def parameters_changed(self, keys):
        pass

    def to_string(self):
        return f"RendeqPhong[model={self.model}, exponent={self.n}]"


mi.register_bsdf("rendeq_phong", lambda props: RendeqPhong(props))
