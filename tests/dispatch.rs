//! The kernel choice (`GEARSCAN_KERNEL`, src/dispatch.rs): the same tables
//! whichever kernel runs, the kernel in the metadata and `--version`, and
//! one-line refusals with exit code 2.

use std::process::Output;

use crate::common::{assert_same_tables, fresh, gearscan};

/// gearscan with `GEARSCAN_KERNEL` set to `kernel` (unset for `None`),
/// whatever the environment of the test run holds.
fn with_kernel(kernel: Option<&str>, args: &[&str]) -> Output {
    let mut cmd = gearscan();
    cmd.env_remove("GEARSCAN_KERNEL")
        .env_remove("GEARSCAN_KERNEL_CHOSEN");
    if let Some(k) = kernel {
        cmd.env("GEARSCAN_KERNEL", k);
    }
    cmd.args(args).output().expect("runs")
}

fn cpu_has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512bw")
            && is_x86_feature_detected!("avx512cd")
            && is_x86_feature_detected!("avx512dq")
            && is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The value of `gearscan.kernel` in the `cases` table of `dir`.
fn kernel_of(dir: &std::path::Path) -> String {
    let meta = gearscan::io::parquet::read_metadata(dir, "cases").expect("metadata");
    meta.into_iter()
        .find(|(k, _)| k == "gearscan.kernel")
        .map(|(_, v)| v)
        .expect("a gearscan.kernel key")
}

fn succeeded(out: &Output) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
}

/// The tables of the same scan under `GEARSCAN_KERNEL=avx2` and under the
/// default choice are identical, and say which kernel ran.
#[test]
fn avx2_and_default_kernels_write_the_same_tables() {
    let build = gearscan::lanes::KERNEL;
    let scan = |kernel: Option<&str>, dir: &std::path::Path| {
        let d = dir.to_str().unwrap();
        let args = ["scan", "--omega", "0.7:0.9:9", "--quiet", "--out", d];
        with_kernel(kernel, &args)
    };
    let (a, b) = (fresh("kernel-avx2"), fresh("kernel-default"));
    let out = scan(Some("avx2"), &a);
    if build == "x86-64-v4" {
        // A build for AVX-512 only has no AVX2 kernel to force.
        assert_eq!(out.status.code(), Some(2));
        return;
    }
    succeeded(&out);
    succeeded(&scan(None, &b));
    assert_same_tables(&a, &b, &["cases", "strobe"]);
    assert_eq!(kernel_of(&a), build);
    // A binary with an embedded image runs it on an AVX-512 CPU.
    let default = kernel_of(&b);
    assert!(
        default == build || (default == "x86-64-v4" && cpu_has_avx512()),
        "default kernel {default}, build {build}"
    );
    let version = String::from_utf8(with_kernel(Some("avx2"), &["--version"]).stdout).unwrap();
    assert!(
        version.trim_end().ends_with(&format!("({build})")),
        "{version}"
    );
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// `GEARSCAN_KERNEL=avx512` on a CPU without AVX-512, and unknown values,
/// exit 2 with one line on stderr and nothing on stdout, never SIGILL.
#[test]
fn kernels_that_cannot_run_are_refused_with_one_line() {
    let refused = |kernel: &str, why: &str| {
        let out = with_kernel(Some(kernel), &["presets"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{kernel:?}: {err}");
        assert!(out.stdout.is_empty(), "{kernel:?}");
        assert_eq!(err.lines().count(), 1, "{kernel:?}: {err}");
        assert!(
            err.starts_with("error: GEARSCAN_KERNEL=") && err.contains(why),
            "{kernel:?}: {err}"
        );
    };
    if cpu_has_avx512() {
        // Runs the image or the v4 build, or says there is no image.
        let out = with_kernel(Some("avx512"), &["presets"]);
        assert!(matches!(out.status.code(), Some(0 | 2)), "{out:?}");
    } else {
        refused("avx512", "this CPU lacks avx512f");
    }
    for bad in ["avx1024", "AVX2", "sse", "avx2\nx"] {
        refused(bad, "expected avx2, avx512 or auto");
    }
}
