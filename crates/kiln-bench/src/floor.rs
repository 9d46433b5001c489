//! The error floor of a bake, split into its parts on the calibration floor: what the float
//! texels miss of the converged unfiltered bake, what the file's RGBM bytes add to that
//! (the same texels encoded as the writer encodes them and decoded as a reader does), the
//! encoding's own error on converged texels, and the denoiser's bias (a converged bake
//! filtered, against the same unfiltered).

/// The floor's texels of layer 0 (the first lightmapped instance, node 0, the calibration
/// floor) of `b`: as baked (floats), and as the file holds them (RGBM at the layer's own
/// range, [`kiln_bake::output::rgbm_range_of`], decoded with [`kiln_scene::rgbm::decode`]).
pub(crate) struct FloorTexels {
    /// Red channel of each texel of the floor's page, as baked.
    pub float: Vec<f32>,
    /// The same, through the file's encoding.
    pub encoded: Vec<f32>,
    /// The same through the encoder before the multiplier search (the smallest multiplier).
    pub encoded_smallest: Vec<f32>,
}

impl FloorTexels {
    /// The floor's texels of `b`.
    pub fn of(b: &kiln_bake::Baked) -> Self {
        let inst = b.output.instances.iter().find(|i| i.node == 0).expect("the calibration floor is lightmapped");
        let pages = &b.output.layers[0].1;
        Self::of_page(&pages[inst.page], kiln_bake::output::rgbm_range_of(pages.iter().flatten()))
    }

    /// `texels` (one page) as baked and as encoded at `range`.
    pub fn of_page(texels: &[[f32; 3]], range: f32) -> Self {
        use kiln_scene::rgbm::{decode, encode, encode_searching};
        FloorTexels {
            float: texels.iter().map(|t| t[0]).collect(),
            encoded: texels.iter().map(|&t| decode(encode(t, range), range)[0]).collect(),
            encoded_smallest: texels.iter().map(|&t| decode(encode_searching(t, range, 0), range)[0]).collect(),
        }
    }
}

/// RMS relative difference of `values` from `reference` over the texels where `lit` is
/// positive (the floor's directly lit texels, as the Cycles figures count them).
pub(crate) fn rms_over_lit(values: &[f32], reference: &[f32], lit: &[f32]) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for ((v, r), d) in values.iter().zip(reference).zip(lit) {
        if *d > 0.0 && *r > 0.0 {
            sum += (((v - r) / r) as f64).powi(2);
            n += 1;
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

/// The parts of the default preset's error floor, each an RMS relative error over the lit
/// floor texels. The reference is the mean of two converged unfiltered bakes of different
/// seeds; its own noise (a quarter of their mean squared difference) is in every error
/// against it, in quadrature, and the "less the reference's noise" figures take it out.
pub(crate) struct FloorSplit {
    /// The reference's own noise.
    pub reference_noise: f64,
    /// (a) The default bake's float texels against the reference.
    pub float: f64,
    /// (b) The same bake as the file holds it: (a) plus the encoding.
    pub encoded: f64,
    /// The default bake's own noise: two seeds' RMS difference over the square root of 2.
    pub noise: f64,
    /// The encoding alone: a converged bake encoded, against itself.
    pub encoding_alone: f64,
    /// (b) with the smallest multiplier (the encoder before its search).
    pub encoded_smallest: f64,
    /// The encoding alone with the smallest multiplier.
    pub encoding_alone_smallest: f64,
    /// (c) The denoiser alone, at convergence: a converged bake filtered at the default
    /// levels against the other seed's unfiltered, less that one's noise.
    pub filter_bias: f64,
}

/// The floor of the bench's target (issue 30): under this RMS relative error.
pub(crate) const FLOOR_TARGET: f64 = 0.0015;

/// `e` with `noise` taken out in quadrature (0 where the noise explains all of it).
pub(crate) fn less(e: f64, noise: f64) -> f64 {
    (e * e - noise * noise).max(0.0).sqrt()
}

/// The bakes [`FloorSplit::measure`] splits the floor with.
pub(crate) struct FloorBakes<'a> {
    /// Two converged unfiltered bakes, seeds apart.
    pub converged: [&'a FloorTexels; 2],
    /// The first of them filtered at the default levels.
    pub filtered: &'a FloorTexels,
    /// The default preset, two seeds.
    pub default: [&'a FloorTexels; 2],
    /// The floor's directly lit texels (positive where lit).
    pub lit: &'a [f32],
}

impl FloorSplit {
    /// The split of the default bake's error.
    pub fn measure(b: &FloorBakes) -> Self {
        let [a, c] = b.converged;
        let reference: Vec<f32> = a.float.iter().zip(&c.float).map(|(x, y)| 0.5 * (x + y)).collect();
        // Each converged bake differs from their mean by half their difference, which is the
        // mean's own noise (each bake's over the square root of 2).
        let reference_noise = rms_over_lit(&a.float, &reference, b.lit);
        let one_converged = reference_noise * 2f64.sqrt();
        FloorSplit {
            reference_noise,
            float: rms_over_lit(&b.default[0].float, &reference, b.lit),
            encoded: rms_over_lit(&b.default[0].encoded, &reference, b.lit),
            noise: rms_over_lit(&b.default[1].float, &b.default[0].float, b.lit) / 2f64.sqrt(),
            encoding_alone: rms_over_lit(&a.encoded, &a.float, b.lit),
            encoded_smallest: rms_over_lit(&b.default[0].encoded_smallest, &reference, b.lit),
            encoding_alone_smallest: rms_over_lit(&a.encoded_smallest, &a.float, b.lit),
            filter_bias: less(rms_over_lit(&b.filtered.float, &c.float, b.lit), one_converged),
        }
    }

    /// What is left of the float error once the reference's noise and the bake's own are
    /// taken out: the bias (the filter's at the default's noise, the sampler's).
    pub fn bias(&self) -> f64 {
        less(less(self.float, self.reference_noise), self.noise)
    }

    /// Prints the split as a table.
    pub fn print(&self) {
        println!(
            "\nerror floor of the default preset, RMS over the lit floor texels (target under {:.2}%); reference: the \
             mean of two converged unfiltered bakes, its own noise {:.3}%",
            FLOOR_TARGET * 100.0,
            self.reference_noise * 100.0
        );
        println!("{:<44} {:>10} {:>10}", "", "RMS", "less ref.");
        let rows = [
            ("(a) float texels vs the reference", self.float, true),
            ("(b) as the file holds them (RGBM)", self.encoded, true),
            ("    with the smallest multiplier (before)", self.encoded_smallest, true),
            ("    its own noise (two seeds)", self.noise, false),
            ("    bias: (a) less both noises", self.bias(), false),
            ("    encoding alone (converged)", self.encoding_alone, false),
            ("    with the smallest multiplier (before)", self.encoding_alone_smallest, false),
            ("(c) filter bias at convergence", self.filter_bias, false),
        ];
        for (label, e, against_reference) in rows {
            let less_ref = if against_reference { format!("{:.3}%", less(e, self.reference_noise) * 100.0) } else { String::new() };
            println!("{label:<44} {:>9.3}% {less_ref:>10}", e * 100.0);
        }
    }

    /// The split as JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "reference_noise": self.reference_noise,
            "float_vs_converged": self.float, "float_less_reference_noise": less(self.float, self.reference_noise),
            "encoded_vs_converged": self.encoded, "encoded_less_reference_noise": less(self.encoded, self.reference_noise),
            "noise": self.noise, "bias": self.bias(),
            "encoding_alone": self.encoding_alone, "filter_bias_converged": self.filter_bias,
            "encoded_smallest_multiplier": self.encoded_smallest, "encoding_alone_smallest_multiplier": self.encoding_alone_smallest,
            "target": FLOOR_TARGET
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kiln_bake::{bake, BakeOptions, Silent};

    #[test]
    fn a_small_bakes_floor_splits_under_its_bounds() {
        // The calibration scene at 16 texels/m (64x64 floor texels), 2 bounces: the split as
        // the bench measures it, each part under the bound it holds now.
        let scene = kiln_scene::procedural::calibration_scene(0);
        let base = BakeOptions { texels_per_unit: Some(16.0), bounces: 2, world_map: None, ..Default::default() };
        let floor_of = |o: &BakeOptions| FloorTexels::of(&bake(&scene, o, &Silent).unwrap());
        let converged = BakeOptions { indirect_samples: 512, indirect_filter: 0, target_error: 0.0, ..base.clone() };
        let (a, b) = (floor_of(&converged), floor_of(&BakeOptions { seed: 2, ..converged.clone() }));
        let filtered = floor_of(&BakeOptions { indirect_filter: base.indirect_filter, ..converged.clone() });
        let (d1, d2) = (floor_of(&base), floor_of(&BakeOptions { seed: 2, ..base.clone() }));
        let lit = floor_of(&BakeOptions { bounces: 0, ..base.clone() }).float;
        let s = FloorSplit::measure(&FloorBakes { converged: [&a, &b], filtered: &filtered, default: [&d1, &d2], lit: &lit });
        s.print();
        // The encoding alone, independently: every lit texel decodes within half a step of
        // its smallest multiplier, and the search halves the RMS of that encoder.
        assert!(s.encoding_alone < 0.0007, "encoding alone {}", s.encoding_alone);
        assert!(s.encoding_alone < 0.6 * s.encoding_alone_smallest, "{} against {}", s.encoding_alone, s.encoding_alone_smallest);
        // What the file holds is the float error and the encoding's in quadrature, no more.
        let quadrature = (s.float.powi(2) + s.encoding_alone.powi(2)).sqrt();
        assert!(s.encoded <= 1.05 * quadrature, "encoded {} against {quadrature}", s.encoded);
        assert!(s.encoded < s.encoded_smallest, "encoded {} against {}", s.encoded, s.encoded_smallest);
        // The filter at convergence and the default bake's bias, at what they are now (0.29%
        // and 0.15% measured: at 16 texels/m the filter's 3 texels reach 19 cm, where the box's
        // bounce light curves; at the bench's 64 texels/m they are 0.06% and nothing the noise
        // does not explain).
        assert!(s.filter_bias < 0.004, "filter bias {}", s.filter_bias);
        assert!(s.bias() < 0.0025, "bias {}", s.bias());
    }
}
