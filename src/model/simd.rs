//! Four f32 lanes, one source for every target: WebAssembly's `v128` where the build has
//! `simd128` (the package: `.cargo/config.toml`), SSE2's `__m128` on x86-64 (as an array the
//! accumulators were spilled to the stack: 3.5 ms a window against 0.5 ms in wasm), a plain
//! `[f32; 4]` elsewhere. The fused forward pass ([`super::kernel`]) is written against it, and its
//! matrix products against [`Lanes`], which [`V8`] (AVX, x86-64 at run time) also implements.

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod imp {
    use super::MAGIC_BITS;
    use core::arch::wasm32::*;

    /// Four f32 lanes.
    #[derive(Clone, Copy)]
    pub struct V4(v128);

    impl V4 {
        /// Every lane `x`.
        #[inline(always)]
        pub fn splat(x: f32) -> Self {
            V4(f32x4_splat(x))
        }
        /// Lanes `s[0..4]`.
        #[inline(always)]
        pub fn load(s: &[f32]) -> Self {
            let s = &s[..4];
            // SAFETY: `s` holds at least 16 bytes; `v128_load` has no alignment requirement.
            V4(unsafe { v128_load(s.as_ptr() as *const v128) })
        }
        /// Writes the lanes to `s[0..4]`.
        #[inline(always)]
        pub fn store(self, s: &mut [f32]) {
            let s = &mut s[..4];
            // SAFETY: as in `load`.
            unsafe { v128_store(s.as_mut_ptr() as *mut v128, self.0) }
        }
        /// `self + a · b`, rounded twice (wasm has no fused multiply-add in `simd128`).
        #[inline(always)]
        pub fn mul_add(self, a: V4, b: V4) -> Self {
            V4(f32x4_add(self.0, f32x4_mul(a.0, b.0)))
        }
        #[inline(always)]
        pub fn add(self, o: V4) -> Self {
            V4(f32x4_add(self.0, o.0))
        }
        #[inline(always)]
        pub fn sub(self, o: V4) -> Self {
            V4(f32x4_sub(self.0, o.0))
        }
        #[inline(always)]
        pub fn mul(self, o: V4) -> Self {
            V4(f32x4_mul(self.0, o.0))
        }
        #[inline(always)]
        pub fn div(self, o: V4) -> Self {
            V4(f32x4_div(self.0, o.0))
        }
        #[inline(always)]
        pub fn min(self, o: V4) -> Self {
            V4(f32x4_pmin(self.0, o.0))
        }
        #[inline(always)]
        pub fn max(self, o: V4) -> Self {
            V4(f32x4_pmax(self.0, o.0))
        }
        /// `2^n` from lanes `t = v + MAGIC`, `n = round(v)` in [-126, 127] (see [`super::exp`]).
        #[inline(always)]
        pub fn pow2_of_magic(self) -> Self {
            V4(i32x4_shl(i32x4_sub(self.0, i32x4_splat(MAGIC_BITS - 127)), 23))
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod imp {
    use super::MAGIC_BITS;
    use core::arch::x86_64::*;

    /// Four f32 lanes (SSE2, which every x86-64 has).
    #[derive(Clone, Copy)]
    pub struct V4(__m128);

    // SAFETY (every `unsafe` below): SSE2 is part of the x86-64 baseline, so the intrinsics are
    // always available; loads and stores go through slices of at least four values.
    impl V4 {
        /// Every lane `x`.
        #[inline(always)]
        pub fn splat(x: f32) -> Self {
            V4(unsafe { _mm_set1_ps(x) })
        }
        /// Lanes `s[0..4]`.
        #[inline(always)]
        pub fn load(s: &[f32]) -> Self {
            let s = &s[..4];
            V4(unsafe { _mm_loadu_ps(s.as_ptr()) })
        }
        /// Writes the lanes to `s[0..4]`.
        #[inline(always)]
        pub fn store(self, s: &mut [f32]) {
            let s = &mut s[..4];
            unsafe { _mm_storeu_ps(s.as_mut_ptr(), self.0) }
        }
        /// `self + a · b`, rounded twice (as on wasm, so that both targets compute alike).
        #[inline(always)]
        pub fn mul_add(self, a: V4, b: V4) -> Self {
            V4(unsafe { _mm_add_ps(self.0, _mm_mul_ps(a.0, b.0)) })
        }
        #[inline(always)]
        pub fn add(self, o: V4) -> Self {
            V4(unsafe { _mm_add_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub fn sub(self, o: V4) -> Self {
            V4(unsafe { _mm_sub_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub fn mul(self, o: V4) -> Self {
            V4(unsafe { _mm_mul_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub fn div(self, o: V4) -> Self {
            V4(unsafe { _mm_div_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub fn min(self, o: V4) -> Self {
            // `minps(o, self)` = `o < self ? o : self`, wasm's `pmin(self, o)`.
            V4(unsafe { _mm_min_ps(o.0, self.0) })
        }
        #[inline(always)]
        pub fn max(self, o: V4) -> Self {
            V4(unsafe { _mm_max_ps(o.0, self.0) })
        }
        /// `2^n` from lanes `t = v + MAGIC`, `n = round(v)` in [-126, 127] (see [`super::exp`]).
        #[inline(always)]
        pub fn pow2_of_magic(self) -> Self {
            V4(unsafe { _mm_castsi128_ps(_mm_slli_epi32(_mm_sub_epi32(_mm_castps_si128(self.0), _mm_set1_epi32(MAGIC_BITS - 127)), 23)) })
        }
    }

    /// Eight f32 lanes (AVX), for the matrix products of [`super::super::kernel`]'s AVX path
    /// only: every method uses AVX instructions, so a `V8` may only be made and used inside a
    /// function compiled with `#[target_feature(enable = "avx")]` that runs where the CPU has it
    /// (`Kernel::run` checks). Each lane computes as a [`V4`] lane does (a multiply, then an add:
    /// no fused multiply-add), so both paths give the same bits.
    #[derive(Clone, Copy)]
    pub struct V8(__m256);

    // SAFETY (every `unsafe` below): only reached from the AVX path, where the CPU has AVX (as
    // above); loads and stores go through slices of at least eight values.
    impl super::Lanes for V8 {
        const N: usize = 8;
        #[inline(always)]
        fn splat(x: f32) -> Self {
            V8(unsafe { _mm256_set1_ps(x) })
        }
        #[inline(always)]
        fn load(s: &[f32]) -> Self {
            let s = &s[..8];
            V8(unsafe { _mm256_loadu_ps(s.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, s: &mut [f32]) {
            let s = &mut s[..8];
            unsafe { _mm256_storeu_ps(s.as_mut_ptr(), self.0) }
        }
        /// Rounded twice, as [`V4::mul_add`].
        #[inline(always)]
        fn mul_add(self, a: V8, b: V8) -> Self {
            V8(unsafe { _mm256_add_ps(self.0, _mm256_mul_ps(a.0, b.0)) })
        }
        #[inline(always)]
        fn add(self, o: V8) -> Self {
            V8(unsafe { _mm256_add_ps(self.0, o.0) })
        }
        /// On each half: the activations stay four lanes wide (their integer steps would need
        /// AVX2).
        #[inline(always)]
        fn elu(self) -> Self {
            unsafe {
                let lo = super::elu(V4(_mm256_castps256_ps128(self.0)));
                let hi = super::elu(V4(_mm256_extractf128_ps::<1>(self.0)));
                V8(_mm256_set_m128(hi.0, lo.0))
            }
        }
    }
}

#[cfg(not(any(all(target_arch = "wasm32", target_feature = "simd128"), target_arch = "x86_64")))]
mod imp {
    use super::MAGIC_BITS;
    /// Four f32 lanes.
    #[derive(Clone, Copy)]
    pub struct V4([f32; 4]);

    #[inline(always)]
    fn map2(a: [f32; 4], b: [f32; 4], f: impl Fn(f32, f32) -> f32) -> [f32; 4] {
        [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])]
    }

    impl V4 {
        /// Every lane `x`.
        #[inline(always)]
        pub fn splat(x: f32) -> Self {
            V4([x; 4])
        }
        /// Lanes `s[0..4]`.
        #[inline(always)]
        pub fn load(s: &[f32]) -> Self {
            V4([s[0], s[1], s[2], s[3]])
        }
        /// Writes the lanes to `s[0..4]`.
        #[inline(always)]
        pub fn store(self, s: &mut [f32]) {
            s[..4].copy_from_slice(&self.0);
        }
        /// `self + a · b`, rounded twice (as on wasm, so that both targets compute alike).
        #[inline(always)]
        pub fn mul_add(self, a: V4, b: V4) -> Self {
            V4(map2(self.0, map2(a.0, b.0, |x, y| x * y), |x, y| x + y))
        }
        #[inline(always)]
        pub fn add(self, o: V4) -> Self {
            V4(map2(self.0, o.0, |x, y| x + y))
        }
        #[inline(always)]
        pub fn sub(self, o: V4) -> Self {
            V4(map2(self.0, o.0, |x, y| x - y))
        }
        #[inline(always)]
        pub fn mul(self, o: V4) -> Self {
            V4(map2(self.0, o.0, |x, y| x * y))
        }
        #[inline(always)]
        pub fn div(self, o: V4) -> Self {
            V4(map2(self.0, o.0, |x, y| x / y))
        }
        #[inline(always)]
        pub fn min(self, o: V4) -> Self {
            V4(map2(self.0, o.0, |x, y| if y < x { y } else { x }))
        }
        #[inline(always)]
        pub fn max(self, o: V4) -> Self {
            V4(map2(self.0, o.0, |x, y| if x < y { y } else { x }))
        }
        /// `2^n` from lanes `t = v + MAGIC`, `n = round(v)` in [-126, 127] (see [`super::exp`]).
        #[inline(always)]
        pub fn pow2_of_magic(self) -> Self {
            V4(self.0.map(|t| f32::from_bits(t.to_bits().wrapping_sub(MAGIC_BITS as u32 - 127) << 23)))
        }
    }
}

pub use imp::V4;
#[cfg(target_arch = "x86_64")]
pub use imp::V8;

/// What the kernel's matrix products need of a vector of `N` f32 lanes: [`V4`] everywhere, [`V8`]
/// on the x86-64 AVX path.
pub trait Lanes: Copy {
    /// Lanes.
    const N: usize;
    /// Every lane `x`.
    fn splat(x: f32) -> Self;
    /// Lanes `s[0..N]`.
    fn load(s: &[f32]) -> Self;
    /// Writes the lanes to `s[0..N]`.
    fn store(self, s: &mut [f32]);
    /// `self + a · b`, rounded twice.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `self + o`.
    fn add(self, o: Self) -> Self;
    /// [`elu`] per lane.
    fn elu(self) -> Self;
}

impl Lanes for V4 {
    const N: usize = 4;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        V4::splat(x)
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        V4::load(s)
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        V4::store(self, s)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        V4::mul_add(self, a, b)
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V4::add(self, o)
    }
    #[inline(always)]
    fn elu(self) -> Self {
        elu(self)
    }
}


/// `1.5 · 2^23`: adding it to a float of magnitude under `2^22` rounds it to the nearest integer
/// (the sum's spacing is 1) and leaves that integer in the sum's low mantissa bits, so rounding
/// and `2^n` need no `floor` (one instruction on wasm, a library call per lane on baseline x86-64).
const MAGIC: f32 = 12_582_912.0;
/// The bits of [`MAGIC`].
const MAGIC_BITS: i32 = 0x4B40_0000;

/// `e^x` per lane, Cephes' `expf`: `x = n ln 2 + r`, |r| ≤ ln 2 / 2 (`n` rounded to nearest
/// through [`MAGIC`]), a degree-5 minimax polynomial
/// in `r`, scaled by `2^n` (about 1 ulp). `x` is clamped to [-87.3, 88.3], where `2^n` is a normal
/// float.
#[inline(always)]
pub fn exp(x: V4) -> V4 {
    let x = x.max(V4::splat(-87.3)).min(V4::splat(88.3));
    let t = x.mul(V4::splat(std::f32::consts::LOG2_E)).add(V4::splat(MAGIC));
    let n = t.sub(V4::splat(MAGIC));
    let r = x.sub(n.mul(V4::splat(0.693_359_4))).sub(n.mul(V4::splat(-2.121_944_4e-4)));
    let mut p = V4::splat(1.987_569_1e-4);
    for c in [1.398_199_9e-3, 8.333_452e-3, 4.166_579_6e-2, 0.166_666_65, 0.5] {
        p = V4::splat(c).mul_add(p, r);
    }
    let r2 = r.mul(r);
    let y = V4::splat(1.0).add(r).mul_add(p, r2);
    y.mul(t.pow2_of_magic())
}

/// `1 / (1 + e^-x)` per lane.
#[inline(always)]
pub fn sigmoid(x: V4) -> V4 {
    let one = V4::splat(1.0);
    one.div(one.add(exp(V4::splat(0.0).sub(x))))
}

/// `tanh x = 1 - 2 / (1 + e^2x)` per lane (absolute error about 1e-7 near 0).
#[inline(always)]
pub fn tanh(x: V4) -> V4 {
    let one = V4::splat(1.0);
    one.sub(V4::splat(2.0).div(one.add(exp(x.add(x)))))
}

/// `ELU(x) = max(x, 0) + e^min(x, 0) - 1` per lane.
#[inline(always)]
pub fn elu(x: V4) -> V4 {
    let zero = V4::splat(0.0);
    x.max(zero).add(exp(x.min(zero)).sub(V4::splat(1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lanes(v: V4) -> [f32; 4] {
        let mut s = [0.0; 4];
        v.store(&mut s);
        s
    }

    #[test]
    fn the_activations_match_the_standard_library() {
        let mut worst = [0.0f64; 4];
        for i in 0..=20_000 {
            let x = -30.0 + i as f32 * 0.003;
            let got = [lanes(exp(V4::splat(x.min(20.0))))[0], lanes(sigmoid(V4::splat(x)))[0], lanes(tanh(V4::splat(x)))[0], lanes(elu(V4::splat(x)))[0]];
            let xe = x.min(20.0) as f64;
            let want = [xe.exp(), 1.0 / (1.0 + (-x as f64).exp()), (x as f64).tanh(), if x > 0.0 { x as f64 } else { (x as f64).exp_m1() }];
            // exp relative, the others absolute.
            let err = [(got[0] as f64 - want[0]).abs() / want[0], (got[1] as f64 - want[1]).abs(), (got[2] as f64 - want[2]).abs(), (got[3] as f64 - want[3]).abs()];
            for k in 0..4 {
                worst[k] = worst[k].max(err[k]);
            }
        }
        // A few float32 ulps: well inside the 1e-4 parity with onnxruntime.
        assert!(worst[0] < 5e-7, "exp {worst:?}");
        assert!(worst[1] < 3e-7 && worst[2] < 5e-7 && worst[3] < 3e-7, "{worst:?}");
        // Saturation, no NaN or infinity at the extremes.
        for x in [-1e30f32, -200.0, 200.0, 1e30] {
            for v in [exp(V4::splat(x)), sigmoid(V4::splat(x)), tanh(V4::splat(x)), elu(V4::splat(x))] {
                assert!(lanes(v)[0].is_finite(), "{x}");
            }
        }
    }
}
