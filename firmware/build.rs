//! Put `memory.x` where the linker finds it (cortex-m-rt's `link.x` includes it), and with the
//! feature `libgcc-f64` link libgcc's f64 addition and multiplication (docs/firmware.md).
//!
//! The Cortex-M4F has no f64 unit: every f64 operation is a call into a software routine.
//! Rust's compiler-builtins provides them generically (its symbols are weak); GCC's libgcc
//! for ARM has hand-written Thumb-2 assembly for them, which on this chip takes 84 instructions
//! for an addition where compiler-builtins takes 140, and 64 for a multiplication instead of
//! 96. Its division (a bit-serial loop, 588 instructions) and comparisons are slower than
//! compiler-builtins', so only `_arm_addsubdf3.o` (add, subtract, int-to-f64 conversions) and
//! the multiplication of `_arm_muldivdf3.o` are linked, with that object's division symbols
//! made local so that compiler-builtins' division stays in use. All of them are IEEE 754
//! correctly rounded: the results are the same bits, which scripts/firmware.sh checks against
//! the x86-64 simulator on every run.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::{env, fs};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x into OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    if env::var_os("CARGO_FEATURE_LIBGCC_F64").is_some() {
        for object in libgcc_f64(&out) {
            println!("cargo:rustc-link-arg={}", object.display());
        }
    }
}

/// Run a tool, or stop the build with what to install.
fn run(tool: &str, args: &[&str], dir: &Path) -> String {
    let fail = |why: String| -> ! {
        panic!(
            "\n\nthe feature `libgcc-f64` needs the GNU Arm toolchain ({why}): \
             `apt-get install gcc-arm-none-eabi` (or set ARM_NONE_EABI_GCC to its gcc), \
             or build with `--no-default-features` to use Rust's compiler-builtins for f64\n\n"
        )
    };
    let output =
        Command::new(tool).args(args).current_dir(dir).output().unwrap_or_else(|e| fail(format!("{tool}: {e}")));
    if !output.status.success() {
        fail(format!("{tool} {}: {}", args.join(" "), String::from_utf8_lossy(&output.stderr).trim()));
    }
    String::from_utf8_lossy(&output.stdout).trim().to_string()
}

/// Extract libgcc's f64 add/subtract and multiply objects into `out`; returns their paths.
fn libgcc_f64(out: &Path) -> Vec<PathBuf> {
    println!("cargo:rerun-if-env-changed=ARM_NONE_EABI_GCC");
    let gcc = env::var("ARM_NONE_EABI_GCC").unwrap_or_else(|_| "arm-none-eabi-gcc".into());
    // the binutils of the same toolchain, named like its gcc
    let sibling = |tool: &str| match gcc.strip_suffix("gcc") {
        Some(prefix) => format!("{prefix}{tool}"),
        None => format!("arm-none-eabi-{tool}"),
    };
    // the multilib of this target: Armv7E-M, single-precision FPU, hard-float ABI (the
    // __aeabi_d* routines themselves use the base ABI, as Rust calls them)
    let libgcc = run(
        &gcc,
        &["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-print-libgcc-file-name"],
        out,
    );
    let libgcc = libgcc.as_str();
    run(&sibling("ar"), &["x", libgcc, "_arm_addsubdf3.o", "_arm_muldivdf3.o"], out);
    // keep the multiplication, hide the division (compiler-builtins' is four times faster)
    run(&sibling("objcopy"), &["-L", "__aeabi_ddiv", "-L", "__divdf3", "_arm_muldivdf3.o", "libgcc_dmul.o"], out);
    vec![out.join("_arm_addsubdf3.o"), out.join("libgcc_dmul.o")]
}
