//! An owned Embree device with its error and memory-monitor callbacks.

use super::sys::{self, RTCDevice, RTCDeviceProperty, RTCError};
use crate::error::{Error, Result};
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::Mutex;

/// What the device's callbacks record. Boxed so its address is stable for Embree's user pointer.
#[derive(Default)]
struct DeviceState {
    last_error: Mutex<Option<String>>,
    /// Bytes Embree has allocated through this device (its memory-monitor callback).
    bytes: AtomicI64,
}

/// An Embree device with its error and memory callbacks; scenes keep a reference to it.
pub struct Device {
    raw: RTCDevice,
    // Dropped after `raw` is released (fields drop in order, `Drop::drop` first).
    state: Box<DeviceState>,
}

// SAFETY: Embree devices are thread-safe handles; the callback state is Mutex/atomic.
unsafe impl Send for Device {}
// SAFETY: as above; all shared access goes through Embree's thread-safe API or the Mutex.
unsafe impl Sync for Device {}

fn error_name(code: RTCError) -> &'static str {
    match code {
        RTCError::NONE => "no error",
        RTCError::UNKNOWN => "unknown error",
        RTCError::INVALID_ARGUMENT => "invalid argument",
        RTCError::INVALID_OPERATION => "invalid operation",
        RTCError::OUT_OF_MEMORY => "out of memory",
        RTCError::UNSUPPORTED_CPU => "unsupported CPU",
        RTCError::CANCELLED => "cancelled",
    }
}

unsafe extern "C" fn on_error(user: *mut c_void, code: RTCError, msg: *const c_char) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `user` is the `DeviceState` boxed in `Device`, alive while the device is.
        let state = unsafe { &*(user as *const DeviceState) };
        let text = if msg.is_null() {
            String::new()
        } else {
            // SAFETY: Embree passes a NUL-terminated string valid for this call.
            unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned()
        };
        let full = format!("{} ({})", text.trim(), error_name(code));
        if let Ok(mut last) = state.last_error.lock() {
            last.get_or_insert(full);
        }
    }));
}

unsafe extern "C" fn on_memory(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: `user` is the `DeviceState` boxed in `Device`, alive while the device is.
    let state = unsafe { &*(user as *const DeviceState) };
    state.bytes.fetch_add(bytes as i64, Ordering::Relaxed);
    true // never refuse an allocation
}

impl Device {
    /// A new device; `config` is Embree's configuration string (e.g. `"threads=2"`).
    pub fn new(config: &str) -> Result<Device> {
        let cfg = CString::new(config).map_err(|_| Error::Embree("device config contains a NUL byte".into()))?;
        // SAFETY: `cfg` is a valid C string for the duration of the call.
        let raw = unsafe { sys::rtcNewDevice(cfg.as_ptr()) };
        if raw.is_null() {
            // SAFETY: rtcGetDeviceError accepts a null device and returns the thread's last error.
            let code = unsafe { sys::rtcGetDeviceError(std::ptr::null_mut()) };
            return Err(Error::Embree(format!(
                "cannot create a device with config '{config}': {}",
                error_name(code)
            )));
        }
        let state = Box::<DeviceState>::default();
        let user = &*state as *const DeviceState as *mut c_void;
        // SAFETY: `raw` is a live device; `user` points to the boxed state, which outlives it.
        unsafe {
            sys::rtcSetDeviceErrorFunction(raw, Some(on_error), user);
            sys::rtcSetDeviceMemoryMonitorFunction(raw, Some(on_memory), user);
        }
        Ok(Device { raw, state })
    }

    /// The raw handle, for the calls this folder makes.
    pub fn raw(&self) -> RTCDevice {
        self.raw
    }

    /// Turns the first error Embree reported since the last check into an `Err`.
    pub fn check(&self, what: &str) -> Result<()> {
        let taken = self.state.last_error.lock().ok().and_then(|mut e| e.take());
        match taken {
            Some(msg) => Err(Error::Embree(format!("{what}: {msg}"))),
            None => Ok(()),
        }
    }

    /// Embree's version as a number, e.g. 40400 for 4.4.0.
    pub fn version(&self) -> i64 {
        // SAFETY: `raw` is a live device.
        unsafe { sys::rtcGetDeviceProperty(self.raw, RTCDeviceProperty::VERSION) as i64 }
    }

    /// Asks Embree to change its read-only version property, which it refuses with an error
    /// through the error callback: lets tests see an Embree error become a Rust error.
    #[cfg(test)]
    pub fn provoke_error_for_test(&self) -> Result<()> {
        // SAFETY: `raw` is a live device; an unsupported property is reported as an error.
        unsafe { sys::rtcSetDeviceProperty(self.raw, RTCDeviceProperty::VERSION, 1) };
        self.check("rtcSetDeviceProperty(VERSION)")
    }

    /// Bytes currently allocated by Embree for this device.
    pub fn allocated_bytes(&self) -> usize {
        self.state.bytes.load(Ordering::Relaxed).max(0) as usize
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: we own one reference to `raw`; scenes hold their own.
        unsafe { sys::rtcReleaseDevice(self.raw) };
    }
}
