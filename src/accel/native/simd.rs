//! The instruction set the native queries run with, chosen once at run time. The traversal and
//! the leaf tests are compiled three times: for the baseline target (SSE2 on x86-64) and, on
//! x86-64, for AVX2 with FMA and for AVX-512 (F, VL, BW, DQ). The box test of `node.rs` then
//! fills one 256-bit register per plane instead of two halves, and AVX-512's 32 registers hold
//! the ray's constants without spilling them. Packets of coherent rays run the AVX2 compilation
//! on an AVX-512 CPU too (see [`intersect_coherent`]). The arithmetic is the same operation for operation
//! (no fused multiply-adds are formed: Rust never contracts), so every compilation answers bit
//! for bit alike, which `tests.rs` checks. This module is the one exception to the crate's
//! `unsafe_code` lint outside `accel/embree/` (see docs/ARCHITECTURE.md): calling a function
//! compiled for AVX2 or AVX-512 is sound only on a CPU that has it.
#![allow(unsafe_code)]

use super::layout::WIDTH;
use super::NativeAccel;
use crate::geometry::{Hit, Ray};
use glam::Vec4;

/// The instruction set a [`NativeAccel`] queries with. Only [`Isa::best`], [`Isa::named`] and
/// [`Isa::available`] choose an extension, and only one this CPU has: that is the invariant the
/// dispatch's `unsafe` calls rely on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Isa(Kind);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The best set this CPU runs.
    pub fn best() -> Isa {
        let available = Isa::available();
        available[available.len() - 1]
    }

    /// The set of this name (`baseline`, `avx2`, `avx512`) if this CPU runs it.
    pub fn named(name: &str) -> Option<Isa> {
        Isa::available().into_iter().find(|isa| isa.name() == name)
    }

    /// The set every CPU of the target runs.
    pub fn baseline() -> Isa {
        Isa(Kind::Baseline)
    }

    /// Every set this CPU runs, the baseline first and the best last.
    pub fn available() -> Vec<Isa> {
        let mut sets = vec![Isa::baseline()];
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("fma") {
                sets.push(Isa(Kind::Avx2));
                if has!("avx512f") && has!("avx512vl") && has!("avx512bw") && has!("avx512dq") {
                    sets.push(Isa(Kind::Avx512));
                }
            }
        }
        sets
    }

    /// Its name, for reports and `--native-isa`.
    pub fn name(self) -> &'static str {
        match self.0 {
            Kind::Baseline => "baseline",
            #[cfg(target_arch = "x86_64")]
            Kind::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Kind::Avx512 => "avx512",
        }
    }

    /// What the queries run with, for reports: the name, and for AVX-512 that the packets run
    /// with AVX2 (see `simd::intersect_coherent`).
    pub fn description(self) -> &'static str {
        match self.0 {
            #[cfg(target_arch = "x86_64")]
            Kind::Avx512 => "avx512, packets in avx2",
            _ => self.name(),
        }
    }
}

/// Names the compilation a query belongs to. The queries are generic over it only so that each
/// compilation gets its own copy of every function and closure they call: shared, the copy
/// would be compiled once, for the baseline, and called out of line from the others.
/// It also carries the few operations the compiler does not find on its own.
pub(crate) trait Compilation: 'static {
    /// The mask of lanes with `near <= far` (not where either is NaN).
    fn enters(near: &[f32; WIDTH], far: &[f32; WIDTH]) -> u32;
    /// The mask of lanes whose sign bit is set (`-0.0` and NaNs with it included).
    fn signs(v: &[f32; WIDTH]) -> u32;
    /// The `f32` lanes of the vector registers the compiler fills from the arrays of `node.rs`
    /// and `packet.rs`.
    const LANES: usize;
}

/// The baseline compilation.
pub(crate) struct Baseline;
impl Compilation for Baseline {
    const LANES: usize = 4;

    #[inline(always)]
    fn enters(near: &[f32; WIDTH], far: &[f32; WIDTH]) -> u32 {
        let half = |h: usize| {
            let lanes = |v: &[f32; WIDTH]| Vec4::from_slice(&v[4 * h..4 * h + 4]);
            lanes(near).cmple(lanes(far)).bitmask()
        };
        half(0) | half(1) << 4
    }

    #[inline(always)]
    fn signs(v: &[f32; WIDTH]) -> u32 {
        let half = |h: usize| Vec4::from_slice(&v[4 * h..4 * h + 4]).is_negative_bitmask();
        half(0) | half(1) << 4
    }
}

/// Dispatches a query to the compilation `$acc.isa` names: `$query::<C>` with its arguments.
macro_rules! dispatch {
    ($acc:expr, $query:ident($($arg:expr),*)) => {
        match $acc.isa.0 {
            Kind::Baseline => baseline::$query($acc, $($arg),*),
            // SAFETY: `Kind::Avx2` comes only from `Isa::available`, on a CPU with AVX2 and FMA.
            #[cfg(target_arch = "x86_64")]
            Kind::Avx2 => unsafe { avx2::$query($acc, $($arg),*) },
            // SAFETY: `Kind::Avx512` comes only from `Isa::available`, on a CPU with AVX2, FMA
            // and AVX-512 F, VL, BW and DQ.
            #[cfg(target_arch = "x86_64")]
            Kind::Avx512 => unsafe { avx512::$query($acc, $($arg),*) },
        }
    };
}

/// The baseline compilation's queries, out of line: inlined into the dispatch, their stack
/// frame of several kilobytes (and its stack probe) was set up on every query, whichever
/// compilation then answered it.
mod baseline {
    use super::Baseline;
    use crate::accel::native::NativeAccel;
    use crate::geometry::{Hit, Ray};

    #[inline(never)]
    pub(super) fn closest_hit(acc: &NativeAccel, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        acc.closest_hit::<Baseline>(ray, t_min, t_max)
    }

    #[inline(never)]
    pub(super) fn any_hit(acc: &NativeAccel, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        acc.any_hit::<Baseline>(ray, t_min, t_max)
    }

    #[inline(never)]
    pub(super) fn closest_hits_coherent(acc: &NativeAccel, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
        acc.closest_hits_coherent::<Baseline>(rays, out)
    }

    #[inline(never)]
    pub(super) fn any_hits_coherent(acc: &NativeAccel, rays: &[Ray], t_max: &[f32], out: &mut Vec<bool>) {
        acc.any_hits_coherent::<Baseline>(rays, t_max, out)
    }
}

/// [`NativeAccel::closest_hit`] compiled for `acc.isa`.
#[inline]
pub(super) fn intersect(acc: &NativeAccel, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
    dispatch!(acc, closest_hit(ray, t_min, t_max))
}

/// [`NativeAccel::any_hit`] compiled for `acc.isa`.
#[inline]
pub(super) fn occluded(acc: &NativeAccel, ray: &Ray, t_min: f32, t_max: f32) -> bool {
    dispatch!(acc, any_hit(ray, t_min, t_max))
}

/// [`NativeAccel::closest_hits_coherent`] compiled for `acc.isa`, except that an AVX-512 CPU
/// runs the AVX2 compilation. The packets' lanes are arrays of eight floats, three to a field,
/// and with AVX-512 enabled the compiler fills 512-bit registers from two neighbouring rows and
/// copies the packet structures (`Packet`, a leaf's `RayHits`) in 64-byte moves, each of which
/// loads what two 32-byte stores have just written: a store-forwarding stall every time (the
/// hottest instructions of the forest's packets, in `perf`). Rust cannot keep AVX-512's
/// instructions while forbidding its 512-bit registers (LLVM's `evex512` is not a Rust target
/// feature), and the AVX2 compilation traced every input's packets in 0.67-0.90x the time of the
/// AVX-512 one on a Zen 5 (docs/ARCHITECTURE.md, "Instruction sets").
#[inline]
pub(super) fn intersect_coherent(acc: &NativeAccel, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
    match acc.isa.0 {
        Kind::Baseline => baseline::closest_hits_coherent(acc, rays, out),
        // SAFETY: `Kind::Avx2` and `Kind::Avx512` come only from `Isa::available`, which offers
        // AVX-512 only on a CPU with AVX2 and FMA too.
        #[cfg(target_arch = "x86_64")]
        Kind::Avx2 | Kind::Avx512 => unsafe { avx2::closest_hits_coherent(acc, rays, out) },
    }
}

/// [`NativeAccel::any_hits_coherent`] compiled as [`intersect_coherent`] is (AVX2 on an
/// AVX-512 CPU, for the same reason).
#[inline]
pub(super) fn occluded_coherent(acc: &NativeAccel, rays: &[Ray], t_max: &[f32], out: &mut Vec<bool>) {
    match acc.isa.0 {
        Kind::Baseline => baseline::any_hits_coherent(acc, rays, t_max, out),
        // SAFETY: as in `intersect_coherent`.
        #[cfg(target_arch = "x86_64")]
        Kind::Avx2 | Kind::Avx512 => unsafe { avx2::any_hits_coherent(acc, rays, t_max, out) },
    }
}

/// A module of the queries compiled with `$features` enabled, under the marker `$marker`: the
/// bodies are the baseline's, inlined. The marker is private to this module, so only the
/// functions below, which run only where `Isa::available` found the features, run its code.
macro_rules! compiled {
    ($module:ident, $marker:ident, $features:literal, $doc:literal, $enters:path $(, $coherent:ident, $any_coherent:ident)?) => {
        #[doc = $doc]
        #[cfg(target_arch = "x86_64")]
        struct $marker;
        #[cfg(target_arch = "x86_64")]
        impl Compilation for $marker {
            // 256-bit registers, AVX-512's too: the arrays are eight lanes wide.
            const LANES: usize = 8;

            #[inline(always)]
            fn enters(near: &[f32; WIDTH], far: &[f32; WIDTH]) -> u32 {
                // SAFETY: the marker's code runs only inside its module's functions (above), and
                // those only on a CPU with `$features`.
                unsafe { $enters(near, far) }
            }

            #[inline(always)]
            fn signs(v: &[f32; WIDTH]) -> u32 {
                // SAFETY: as for `enters`; every compilation but the baseline has AVX.
                unsafe { x86::signs_avx(v) }
            }
        }

        #[cfg(target_arch = "x86_64")]
        mod $module {
            use super::$marker;
            use crate::accel::native::NativeAccel;
            use crate::geometry::{Hit, Ray};

            #[target_feature(enable = $features)]
            pub(super) fn closest_hit(acc: &NativeAccel, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
                acc.closest_hit::<$marker>(ray, t_min, t_max)
            }

            #[target_feature(enable = $features)]
            pub(super) fn any_hit(acc: &NativeAccel, ray: &Ray, t_min: f32, t_max: f32) -> bool {
                acc.any_hit::<$marker>(ray, t_min, t_max)
            }

            $(
            #[target_feature(enable = $features)]
            pub(super) fn $coherent(acc: &NativeAccel, rays: &[Ray], out: &mut Vec<Option<Hit>>) {
                acc.closest_hits_coherent::<$marker>(rays, out)
            }

            #[target_feature(enable = $features)]
            pub(super) fn $any_coherent(acc: &NativeAccel, rays: &[Ray], t_max: &[f32], out: &mut Vec<bool>) {
                acc.any_hits_coherent::<$marker>(rays, t_max, out)
            }
            )?
        }
    };
}

compiled!(
    avx2,
    Avx2,
    "avx2,fma",
    "The AVX2 and FMA compilation (every CPU with AVX2 runs its packets: see `intersect_coherent`).",
    x86::enters_avx2,
    closest_hits_coherent,
    any_hits_coherent
);
compiled!(
    avx512,
    Avx512,
    "avx2,fma,avx512f,avx512vl,avx512bw,avx512dq",
    "The AVX-512 compilation, of the single-ray queries.",
    x86::enters_avx512
);

/// The operations written with intrinsics, one per compilation.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::WIDTH;
    use std::arch::x86_64::{__m256, _mm256_cmp_ps, _mm256_cmp_ps_mask, _mm256_movemask_ps, _CMP_LE_OQ};

    /// One compare and `vmovmskps` (the halves' `bitmask`s compile to five instructions).
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) fn enters_avx2(near: &[f32; WIDTH], far: &[f32; WIDTH]) -> u32 {
        let (n, f): (__m256, __m256) = (bytemuck::cast(*near), bytemuck::cast(*far));
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(n, f)) as u32
    }

    /// The sign bits by one `vmovmskps`.
    #[target_feature(enable = "avx")]
    #[inline]
    pub(super) fn signs_avx(v: &[f32; WIDTH]) -> u32 {
        _mm256_movemask_ps(bytemuck::cast(*v)) as u32
    }

    /// One compare into a mask register.
    #[target_feature(enable = "avx512f,avx512vl")]
    #[inline]
    pub(super) fn enters_avx512(near: &[f32; WIDTH], far: &[f32; WIDTH]) -> u32 {
        let (n, f): (__m256, __m256) = (bytemuck::cast(*near), bytemuck::cast(*far));
        _mm256_cmp_ps_mask::<_CMP_LE_OQ>(n, f) as u32
    }
}

/// Asks the CPU to start bringing the cache lines holding `*p` into its caches: a hint, which
/// changes no result, and never faults, so `p` may point anywhere. A fixed number of lines, so
/// the prefetches are straight-line code: one per 64 bytes from the start and one at the last
/// byte, which between them reach every line the value spans, however it is aligned (counting
/// the lines from the address took a chain of compares and branches per child).
#[inline(always)]
pub(crate) fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    {
        let start = p.cast::<i8>();
        let size = std::mem::size_of::<T>();
        let hint = |a: *const i8| {
            // SAFETY: a prefetch never faults, whatever the address, and changes nothing the
            // program can observe; SSE (which has it) is part of x86-64's baseline.
            unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(a) }
        };
        for k in 0..size.div_ceil(64) {
            hint(start.wrapping_add(64 * k));
        }
        if !size.is_multiple_of(64) {
            hint(start.wrapping_add(size - 1));
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sign masks of every compilation this CPU runs agree, on signed zeros and NaNs too:
    /// a packet's near planes depend on them.
    #[test]
    fn sign_masks_agree() {
        let v = [
            -0.0,
            0.0,
            -1.0,
            2.0,
            f32::NAN,
            -f32::NAN,
            f32::NEG_INFINITY,
            f32::MIN_POSITIVE,
        ];
        let want = 0b0110_0101;
        assert_eq!(Baseline::signs(&v), want);
        #[cfg(target_arch = "x86_64")]
        if Isa::available().contains(&Isa(Kind::Avx2)) {
            assert_eq!(Avx2::signs(&v), want);
        }
    }
}
