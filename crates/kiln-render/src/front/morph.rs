//! Which of a morphed draw's weights the GPU applies this frame: the largest (by magnitude)
//! as many as its program reads, the rest summed into its base streams on the CPU. Chosen
//! once per draw from its weights alone, so every pass of the frame draws the same sum (the
//! light passes' depth EQUAL test needs the same positions).

/// A draw's weights split between the GPU and the CPU.
#[derive(Clone, Debug, PartialEq)]
pub struct MorphSplit {
    /// The targets the GPU applies, largest weight first (ties: lower target first), with
    /// their weights.
    pub gpu: Vec<(usize, f32)>,
    /// Every target's weight with the GPU's set to 0: what the CPU sums into the base.
    pub cpu: Vec<f32>,
}

impl MorphSplit {
    /// The largest `gpu_targets` weights to the GPU, the rest to the CPU.
    pub fn new(weights: &[f32], gpu_targets: usize) -> Self {
        let mut order: Vec<usize> = (0..weights.len()).collect();
        order.sort_by(|&a, &b| weights[b].abs().total_cmp(&weights[a].abs()).then(a.cmp(&b)));
        order.truncate(gpu_targets);
        let mut cpu = weights.to_vec();
        let gpu = order
            .into_iter()
            .map(|i| {
                cpu[i] = 0.0;
                (i, weights[i])
            })
            .collect();
        Self { gpu, cpu }
    }

    /// Whether the CPU has anything to add to the base streams.
    pub fn cpu_moves(&self) -> bool {
        self.cpu.iter().any(|&w| w != 0.0)
    }

    /// The GPU's weights as its `vec4` uniform (0 past the targets it applies).
    pub fn uniform(&self) -> [f32; 4] {
        let mut u = [0.0; 4];
        for (k, (_, w)) in self.gpu.iter().take(4).enumerate() {
            u[k] = *w;
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_weights_go_to_the_gpu_and_the_rest_to_the_cpu() {
        let s = MorphSplit::new(&[0.1, -0.9, 0.0, 0.5, 0.5, 0.2], 3);
        assert_eq!(s.gpu, vec![(1, -0.9), (3, 0.5), (4, 0.5)]);
        assert_eq!(s.cpu, vec![0.1, 0.0, 0.0, 0.0, 0.0, 0.2]);
        assert!(s.cpu_moves());
        assert_eq!(s.uniform(), [-0.9, 0.5, 0.5, 0.0]);
        // Every weight is applied exactly once.
        let total: f32 = s.gpu.iter().map(|g| g.1).sum::<f32>() + s.cpu.iter().sum::<f32>();
        assert!((total - 0.4).abs() < 1e-6);
        // No GPU targets: all on the CPU. Fewer weights than targets: none left for the CPU.
        assert_eq!(MorphSplit::new(&[0.3, 0.4], 0).cpu, vec![0.3, 0.4]);
        assert!(!MorphSplit::new(&[0.3, 0.4], 4).cpu_moves());
    }
}
