//! Which kernel runs: this process's x86-64-v3 (AVX2) code, or the
//! x86-64-v4 (AVX-512) image that a binary from `scripts/build_release.sh`
//! carries, run in place of this process.
//!
//! `wide` picks its AVX-512 or AVX2 implementation with
//! `cfg(target_feature)` when it is compiled, so one build of the library
//! holds one kernel, and a `#[target_feature]` wrapper cannot change that.
//! The choice is made per process instead: first thing in `main`, a binary
//! with an embedded image writes it into a memfd and `fexecve`s it, with
//! the same arguments and environment, when the CPU has what x86-64-v4
//! needs. If that fails, the AVX2 code runs here.
//!
//! `GEARSCAN_KERNEL` overrides the choice: `avx2` runs the AVX2 code,
//! `avx512` insists on the image (an error on CPUs without AVX-512, never
//! SIGILL), `auto` (or unset) chooses as above.

/// The environment variable that overrides the choice.
const KERNEL_VAR: &str = "GEARSCAN_KERNEL";

/// Set in the image's environment (to `avx512`), so that it never
/// dispatches again.
const CHOSEN_VAR: &str = "GEARSCAN_KERNEL_CHOSEN";

/// A `GEARSCAN_KERNEL` this binary or this CPU cannot honour.
#[derive(Debug, thiserror::Error)]
pub enum KernelError {
    #[error("{KERNEL_VAR}={0:?}: expected avx2, avx512 or auto")]
    Unknown(String),
    #[error("{KERNEL_VAR}=avx512: this CPU lacks {0}")]
    NoAvx512(String),
    #[error(
        "{KERNEL_VAR}=avx512: this binary has no AVX-512 image (scripts/build_release.sh builds one)"
    )]
    NoImage,
    #[error("{KERNEL_VAR}=avx2: this binary holds only the x86-64-v4 (AVX-512) kernel")]
    OnlyAvx512,
    #[error("{KERNEL_VAR}=avx512: cannot run the AVX-512 image: {0}")]
    Exec(std::io::Error),
}

impl KernelError {
    /// 2 for a setting the user must change, 1 when the image would not run.
    pub fn exit_code(&self) -> u8 {
        match self {
            KernelError::Exec(_) => 1,
            _ => 2,
        }
    }
}

/// What `GEARSCAN_KERNEL` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Request {
    Auto,
    Avx2,
    Avx512,
}

fn request() -> Result<Request, KernelError> {
    let Some(value) = std::env::var_os(KERNEL_VAR) else {
        return Ok(Request::Auto);
    };
    match value.to_str() {
        Some("" | "auto") => Ok(Request::Auto),
        Some("avx2") => Ok(Request::Avx2),
        Some("avx512") => Ok(Request::Avx512),
        _ => Err(KernelError::Unknown(value.to_string_lossy().into_owned())),
    }
}

/// Choose the kernel; returns only if this process's code is to run, or
/// with the error `main` reports. Call it before any thread exists.
pub fn choose() -> Result<(), KernelError> {
    let request = request()?;
    if cfg!(target_feature = "avx512f") {
        // The image itself (or a build for x86-64-v4 only).
        return match request {
            Request::Avx2 => Err(KernelError::OnlyAvx512),
            _ => Ok(()),
        };
    }
    match request {
        Request::Avx2 => Ok(()),
        Request::Avx512 => {
            let missing = missing_v4();
            if !missing.is_empty() {
                return Err(KernelError::NoAvx512(missing.join(", ")));
            }
            let image = image().ok_or(KernelError::NoImage)?;
            if std::env::var_os(CHOSEN_VAR).is_some() {
                // Only an image that is not an x86-64-v4 build gets here:
                // running it again would loop.
                let why = "the embedded image is not an x86-64-v4 build";
                return Err(KernelError::Exec(std::io::Error::other(why)));
            }
            Err(KernelError::Exec(exec(image)))
        }
        Request::Auto => {
            let chosen = std::env::var_os(CHOSEN_VAR).is_some();
            if let Some(image) = image().filter(|_| !chosen && missing_v4().is_empty()) {
                // Returns only on failure: then the AVX2 code runs, as
                // on a CPU without AVX-512.
                let _ = exec(image);
            }
            Ok(())
        }
    }
}

/// The CPU features x86-64-v4 needs that this CPU lacks.
fn missing_v4() -> Vec<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        [
            ("avx512f", is_x86_feature_detected!("avx512f")),
            ("avx512bw", is_x86_feature_detected!("avx512bw")),
            ("avx512cd", is_x86_feature_detected!("avx512cd")),
            ("avx512dq", is_x86_feature_detected!("avx512dq")),
            ("avx512vl", is_x86_feature_detected!("avx512vl")),
        ]
        .into_iter()
        .filter(|&(_, has)| !has)
        .map(|(name, _)| name)
        .collect()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        vec!["x86-64"]
    }
}

/// The embedded x86-64-v4 executable, if this binary has one.
fn image() -> Option<&'static [u8]> {
    #[cfg(gearscan_embedded_v4)]
    {
        Some(include_bytes!(env!("GEARSCAN_EMBED_V4_PATH")))
    }
    #[cfg(not(gearscan_embedded_v4))]
    {
        None
    }
}

/// Run `image` in place of this process, with this process's arguments
/// and environment plus `GEARSCAN_KERNEL_CHOSEN=avx512`; returns only the
/// reason it could not.
#[cfg(target_os = "linux")]
fn exec(image: &[u8]) -> std::io::Error {
    use std::ffi::CString;
    use std::io::Write;
    use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
    use std::os::unix::ffi::OsStrExt;

    // SAFETY: the name is a NUL-terminated string; the flags are valid.
    let fd = unsafe { libc::memfd_create(c"gearscan-x86-64-v4".as_ptr(), libc::MFD_CLOEXEC) };
    if fd < 0 {
        return std::io::Error::last_os_error();
    }
    // SAFETY: `fd` was just opened and nothing else owns it.
    let file = std::fs::File::from(unsafe { OwnedFd::from_raw_fd(fd) });
    if let Err(e) = (&file).write_all(image) {
        return e;
    }
    // Arguments and variables hold no NUL byte (they come from C strings).
    let c = |bytes: Vec<u8>| CString::new(bytes).unwrap_or_default();
    let argv: Vec<CString> = std::env::args_os()
        .map(|a| c(a.as_bytes().to_vec()))
        .collect();
    let envp: Vec<CString> = std::env::vars_os()
        .filter(|(k, _)| k != CHOSEN_VAR)
        .map(|(k, v)| c([k.as_bytes(), b"=", v.as_bytes()].concat()))
        .chain([c(format!("{CHOSEN_VAR}=avx512").into_bytes())])
        .collect();
    let ptrs = |v: &[CString]| {
        v.iter()
            .map(|s| s.as_ptr())
            .chain([std::ptr::null()])
            .collect::<Vec<_>>()
    };
    let (argv_p, envp_p) = (ptrs(&argv), ptrs(&envp));
    // SAFETY: both arrays are NULL-terminated and point into `argv` and
    // `envp`, which outlive the call; the memfd is close-on-exec, so the
    // image does not inherit it. On success this does not return.
    unsafe { libc::fexecve(file.as_raw_fd(), argv_p.as_ptr(), envp_p.as_ptr()) };
    std::io::Error::last_os_error()
}

/// Without memfd and `fexecve`, the image cannot run.
#[cfg(not(target_os = "linux"))]
fn exec(_image: &[u8]) -> std::io::Error {
    std::io::Error::from(std::io::ErrorKind::Unsupported)
}
