//! Dense layers over a flat parameter vector, batched forward and backward passes in f32.
//!
//! A network's weights live in one `Vec<f32>` (each layer a kernel `inputs × outputs`,
//! row-major as Keras stores it, then its bias), so Adam and the soft target update are single
//! loops over a slice and a target network is a `copy_from_slice`. Batched activations and
//! their gradients are feature-major — one row per unit, the samples along it — which makes
//! every product of the forward and backward passes one the kernel in `gemm.rs` runs fast.

use super::exp::sigmoid;
use super::gemm::{View, gemm, padded, transpose};

/// Activation of a Dense layer, as Keras defines it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    Linear,
    Relu,
    /// `x · sigmoid(x)` (Keras' `swish`, β = 1).
    Swish,
    Sigmoid,
    Tanh,
}

impl Activation {
    /// The activations a user may choose for the hidden layers.
    pub const HIDDEN: [(&'static str, Activation); 3] = [
        ("relu", Activation::Relu),
        ("swish", Activation::Swish),
        ("sigmoid", Activation::Sigmoid),
    ];

    pub fn hidden(name: &str) -> Option<Activation> {
        Self::HIDDEN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|&(_, a)| a)
    }

    /// Whether the backward pass needs more than the output: swish keeps sigmoid(z).
    fn needs_aux(self) -> bool {
        self == Activation::Swish
    }

    /// f(z), and the auxiliary value the derivative needs (sigmoid(z) for swish, else 0).
    #[inline(always)]
    pub fn apply(self, z: f32) -> (f32, f32) {
        match self {
            Activation::Linear => (z, 0.0),
            Activation::Relu => (z.max(0.0), 0.0),
            Activation::Swish => {
                let s = sigmoid(z);
                (z * s, s)
            }
            Activation::Sigmoid => (sigmoid(z), 0.0),
            Activation::Tanh => (z.tanh(), 0.0),
        }
    }

    /// f'(z) from the output `a` and the auxiliary value.
    #[inline(always)]
    pub fn derivative(self, a: f32, aux: f32) -> f32 {
        match self {
            Activation::Linear => 1.0,
            // Keras' relu gradient at 0 is 0
            Activation::Relu => {
                if a > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            // d/dz z·s(z) = s + z·s·(1 − s) = s + a·(1 − s)
            Activation::Swish => aux + a * (1.0 - aux),
            Activation::Sigmoid => a * (1.0 - a),
            Activation::Tanh => 1.0 - a * a,
        }
    }
}

/// One Dense layer: where its kernel and bias sit in the network's parameter vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    /// Offset of the kernel (`inputs × outputs`, row-major) in the parameter vector.
    pub offset: usize,
    pub act: Activation,
}

/// What a forward pass keeps for the backward pass: the outputs and, for swish, sigmoid(z).
#[derive(Debug, Clone, Default)]
pub struct Cache {
    pub out: Vec<f32>,
    pub aux: Vec<f32>,
}

impl Dense {
    pub fn new(inputs: usize, outputs: usize, offset: usize, act: Activation) -> Dense {
        Dense {
            inputs,
            outputs,
            offset,
            act,
        }
    }

    pub fn len(&self) -> usize {
        self.inputs * self.outputs + self.outputs
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Offset just past this layer's parameters.
    pub fn end(&self) -> usize {
        self.offset + self.len()
    }

    pub fn kernel<'a>(&self, params: &'a [f32]) -> &'a [f32] {
        &params[self.offset..self.offset + self.inputs * self.outputs]
    }

    pub fn bias<'a>(&self, params: &'a [f32]) -> &'a [f32] {
        &params[self.offset + self.inputs * self.outputs..self.end()]
    }

    /// Scratch space [`Dense::param_grads`] needs for `rows` samples.
    pub fn scratch_len(&self, rows: usize) -> usize {
        rows * padded(self.outputs)
    }

    /// A cache sized for `rows` samples.
    pub fn cache(&self, rows: usize) -> Cache {
        Cache {
            out: vec![0.0; rows * self.outputs],
            aux: if self.act.needs_aux() {
                vec![0.0; rows * self.outputs]
            } else {
                Vec::new()
            },
        }
    }

    /// `out = f(x·W + b)` for `rows` samples. Inputs and outputs are feature-major (a row per
    /// unit, `rows` wide): then `outᵀ = Wᵀ·xᵀ` reads W by single elements and the batch rows
    /// whole, the form [`gemm`] is fast at. For one sample both layouts coincide and the
    /// product runs as `x·W` instead (a row of W per input).
    pub fn forward(&self, params: &[f32], x: &[f32], rows: usize, cache: &mut Cache) {
        let (i, o, act) = (self.inputs, self.outputs, self.act);
        let out = &mut cache.out[..rows * o];
        let kernel = self.kernel(params);
        if rows == 1 {
            gemm(1, i, o, View::rows(x, i), kernel, o, out, o, false);
        } else {
            gemm(
                o,
                i,
                rows,
                View::transposed(kernel, o),
                x,
                rows,
                out,
                rows,
                false,
            );
        }
        let aux = if act.needs_aux() {
            &mut cache.aux[..rows * o]
        } else {
            &mut []
        };
        elementwise::bias_activation(act, out, aux, self.bias(params), rows);
    }

    /// Turns the gradient w.r.t. the outputs into the gradient w.r.t. the pre-activations, in
    /// place (any layout, as long as it is the cache's).
    pub fn output_to_preactivation(&self, cache: &Cache, rows: usize, d: &mut [f32]) {
        let n = rows * self.outputs;
        let aux = if self.act.needs_aux() {
            &cache.aux[..n]
        } else {
            &[]
        };
        elementwise::derivative(self.act, &mut d[..n], &cache.out[..n], aux);
    }

    /// Kernel and bias gradients from the pre-activation gradient `dz` and the input `x` (both
    /// feature-major), written (not added) into this layer's slots of the gradient vector.
    /// `scratch` (≥ [`Dense::scratch_len`]) holds dz batch-major: `dW = xᵀ·dz` needs dz's
    /// batch rows.
    pub fn param_grads(
        &self,
        x: &[f32],
        dz: &[f32],
        rows: usize,
        grads: &mut [f32],
        scratch: &mut [f32],
    ) {
        let (i, o) = (self.inputs, self.outputs);
        let (kernel, bias) = grads[self.offset..self.end()].split_at_mut(i * o);
        let ld = padded(o);
        transpose(&dz[..o * rows], o, rows, scratch, ld);
        gemm(
            i,
            rows,
            o,
            View::rows(x, rows),
            scratch,
            ld,
            kernel,
            o,
            false,
        );
        for (b, row) in bias.iter_mut().zip(dz.chunks_exact(rows)) {
            *b = row.iter().sum();
        }
    }

    /// Input gradient `dxᵀ = W·dzᵀ` (feature-major) for the input units `cols` only (e.g. the
    /// action half of the critic's concatenation); `dx` has `cols.len()` rows of `rows`.
    pub fn input_grads(
        &self,
        params: &[f32],
        dz: &[f32],
        rows: usize,
        cols: std::ops::Range<usize>,
        dx: &mut [f32],
    ) {
        let o = self.outputs;
        let width = cols.len();
        let kernel = self.kernel(params);
        let w = View::rows(&kernel[cols.start * o..cols.end * o], o);
        gemm(width, o, rows, w, dz, rows, dx, rows, false);
    }
}

/// The element-wise loops of a layer, compiled three times: for AVX-512, for AVX2 + FMA
/// (picked at run time with the matrix kernel) and for the baseline target. The bodies are the same code, so both give
/// the same numbers; only the vector width differs.
mod elementwise {
    use super::super::gemm::{Kernel, kernel};
    use super::Activation;

    /// `out[j][r] = f(out[j][r] + bias[j])` on feature-major rows; `aux` gets sigmoid(z) for
    /// swish.
    pub fn bias_activation(
        act: Activation,
        out: &mut [f32],
        aux: &mut [f32],
        bias: &[f32],
        rows: usize,
    ) {
        match kernel() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `kernel` picks AVX-512 only where the CPU has it.
            Kernel::Avx512 => unsafe { bias_activation_avx512(act, out, aux, bias, rows) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `kernel` picks AVX2 + FMA only where the CPU has them.
            Kernel::Avx2Fma => unsafe { bias_activation_avx2(act, out, aux, bias, rows) },
            _ => bias_activation_body(act, out, aux, bias, rows),
        }
    }

    /// `d ← d · f′` from the outputs (and sigmoid(z) for swish).
    pub fn derivative(act: Activation, d: &mut [f32], out: &[f32], aux: &[f32]) {
        match kernel() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `kernel` picks AVX-512 only where the CPU has it.
            Kernel::Avx512 => unsafe { derivative_avx512(act, d, out, aux) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `kernel` picks AVX2 + FMA only where the CPU has them.
            Kernel::Avx2Fma => unsafe { derivative_avx2(act, d, out, aux) },
            _ => derivative_body(act, d, out, aux),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn bias_activation_avx512(
        act: Activation,
        out: &mut [f32],
        aux: &mut [f32],
        bias: &[f32],
        rows: usize,
    ) {
        bias_activation_body(act, out, aux, bias, rows);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn derivative_avx512(act: Activation, d: &mut [f32], out: &[f32], aux: &[f32]) {
        derivative_body(act, d, out, aux);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn bias_activation_avx2(
        act: Activation,
        out: &mut [f32],
        aux: &mut [f32],
        bias: &[f32],
        rows: usize,
    ) {
        bias_activation_body(act, out, aux, bias, rows);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn derivative_avx2(act: Activation, d: &mut [f32], out: &[f32], aux: &[f32]) {
        derivative_body(act, d, out, aux);
    }

    #[inline(always)]
    fn bias_activation_body(
        act: Activation,
        out: &mut [f32],
        aux: &mut [f32],
        bias: &[f32],
        rows: usize,
    ) {
        debug_assert_eq!(out.len(), rows * bias.len());
        match act {
            Activation::Swish => {
                for ((row, s_row), b) in out
                    .chunks_exact_mut(rows)
                    .zip(aux.chunks_exact_mut(rows))
                    .zip(bias)
                {
                    for (v, s) in row.iter_mut().zip(s_row.iter_mut()) {
                        (*v, *s) = Activation::Swish.apply(*v + b);
                    }
                }
            }
            Activation::Relu => {
                for (row, b) in out.chunks_exact_mut(rows).zip(bias) {
                    for v in row.iter_mut() {
                        *v = Activation::Relu.apply(*v + b).0;
                    }
                }
            }
            Activation::Sigmoid => {
                for (row, b) in out.chunks_exact_mut(rows).zip(bias) {
                    for v in row.iter_mut() {
                        *v = Activation::Sigmoid.apply(*v + b).0;
                    }
                }
            }
            other => {
                for (row, b) in out.chunks_exact_mut(rows).zip(bias) {
                    for v in row.iter_mut() {
                        *v = other.apply(*v + b).0;
                    }
                }
            }
        }
    }

    #[inline(always)]
    fn derivative_body(act: Activation, d: &mut [f32], out: &[f32], aux: &[f32]) {
        match act {
            Activation::Linear => {}
            Activation::Swish => {
                for ((g, a), s) in d.iter_mut().zip(out).zip(aux) {
                    *g *= Activation::Swish.derivative(*a, *s);
                }
            }
            Activation::Relu => {
                for (g, a) in d.iter_mut().zip(out) {
                    *g *= Activation::Relu.derivative(*a, 0.0);
                }
            }
            Activation::Sigmoid => {
                for (g, a) in d.iter_mut().zip(out) {
                    *g *= Activation::Sigmoid.derivative(*a, 0.0);
                }
            }
            Activation::Tanh => {
                for (g, a) in d.iter_mut().zip(out) {
                    *g *= Activation::Tanh.derivative(*a, 0.0);
                }
            }
        }
    }
}

/// Glorot-uniform limit √(6 / (fan_in + fan_out)), Keras' default kernel initializer.
pub fn glorot_limit(inputs: usize, outputs: usize) -> f32 {
    (6.0 / (inputs + outputs) as f64).sqrt() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glorot_limits_match_the_reference_note() {
        for (i, o, want) in [
            (3, 256, 0.1522),
            (256, 256, 0.10825),
            (256, 1, 0.15279),
            (3, 16, 0.56195),
            (16, 32, 0.35355),
            (1, 32, 0.4264),
            (64, 256, 0.13693),
        ] {
            assert!((glorot_limit(i, o) - want).abs() < 6e-5, "{i}->{o}");
        }
    }

    #[test]
    fn batched_forward_matches_the_scalar_definition() {
        for act in [
            Activation::Linear,
            Activation::Relu,
            Activation::Swish,
            Activation::Sigmoid,
            Activation::Tanh,
        ] {
            let (rows, layer) = (70, Dense::new(2, 5, 0, act));
            let p: Vec<f32> = (0..layer.len())
                .map(|i| (i as f32 * 0.77).sin() * 2.0)
                .collect();
            let x: Vec<f32> = (0..2 * rows)
                .map(|i| (i as f32 * 0.31).cos() * 3.0)
                .collect();
            let mut c = layer.cache(rows);
            layer.forward(&p, &x, rows, &mut c);
            let (w, b) = (layer.kernel(&p), layer.bias(&p));
            for j in 0..5 {
                for r in 0..rows {
                    let z = x[r] * w[j] + x[rows + r] * w[5 + j] + b[j];
                    let want = act.apply(z).0;
                    let got = c.out[j * rows + r];
                    assert!((got - want).abs() < 1e-5, "{act:?} unit {j} sample {r}");
                }
            }
        }
    }

    #[test]
    fn activations_match_their_definitions() {
        assert_eq!(Activation::Relu.apply(-1.5).0, 0.0);
        assert_eq!(Activation::Relu.apply(2.5).0, 2.5);
        let (a, s) = Activation::Swish.apply(1.0);
        assert!((s - 0.731_058_6).abs() < 1e-6 && (a - 0.731_058_6).abs() < 1e-6);
        assert!((Activation::Sigmoid.apply(-2.0).0 - 0.119_202_92).abs() < 1e-7);
        assert!((Activation::Tanh.apply(0.5).0 - 0.462_117_16).abs() < 1e-7);
        assert_eq!(Activation::hidden("swish"), Some(Activation::Swish));
        assert_eq!(Activation::hidden("tanh"), None);
    }
}
