//! The raw Embree 4 API, re-exported from `embree4-sys` for the wrappers beside this file, and
//! the few low-level helpers they share. Nothing outside `accel::embree` touches these.

pub use embree4_sys::*;

/// `RTC_INVALID_GEOMETRY_ID` (a `#define` that bindgen does not carry over).
pub const INVALID_ID: u32 = u32::MAX;

/// Sets flush-to-zero and denormals-are-zero in this thread's MXCSR, as Embree asks of every
/// thread that traces (denormals slow its SIMD code down by orders of magnitude).
pub fn set_flush_denormals() {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr stores the 32-bit MXCSR register to the address given, which points
        // to a live, aligned u32 on this stack frame.
        unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack)) };
        csr |= (1 << 15) | (1 << 6); // FTZ | DAZ
                                     // SAFETY: ldmxcsr loads MXCSR from a live u32; setting FTZ/DAZ only changes how
                                     // denormal floats are treated, never memory safety.
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly)) };
    }
}

/// Text of a panic payload, for reporting a panic caught at the FFI boundary.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}
