//! The `rendeq` command line: one module per subcommand in `src/cli/`.
//! Exit codes: 0 success, 1 bad input or a failed check (the message names
//! the file and the problem), 2 a malformed command line (clap's own), 3
//! `validate SCENE` undecided at its spp (no row failed, some inconclusive), 130
//! and 143 a render stopped by SIGINT or SIGTERM after writing its outputs
//! (docs/guide/command-line.md#exit-status).

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "rendeq",
    version = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("RENDEQ_COMMIT"), ")"),
    about = "A reference path tracer that checks the rendering equation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Path-trace a scene to a float EXR and an sRGB PNG.
    Render(cli::render::RenderArgs),
    /// Merge render states of sample ranges (`render --samples A..B`) into one image.
    Merge(cli::merge::MergeArgs),
    /// Rasterize a scene with the lecture's local lighting model to a PNG and a float EXR.
    Raster(cli::raster::RasterArgs),
    /// Error of an EXR image against a reference (RMSE, relative MSE, MAE,
    /// FLIP) and, where their noise is known, a verdict: agree or differ.
    Diff(cli::diff::DiffArgs),
    /// Path tracer vs rasterizer: what the ambient term fakes (HTML report, images, numbers).
    Compare(cli::compare::CompareArgs),
    /// The benchmark suite: speed, noise and efficiency on bundled scenes.
    Bench(cli::bench::BenchArgs),
    /// The physics suite (furnaces, analytic lights, environment conventions,
    /// shadow rays, MIS, estimator agreement, chi-square, convergence,
    /// determinism), or strategy agreement on SCENE.
    Validate(cli::validate::ValidateArgs),
    /// Error against a reference as a function of spp and wall time, with the fitted slope.
    Converge(cli::converge::ConvergeArgs),
    /// A material's properties: albedo by angle, reciprocity, energy, sampler chi-square.
    Material(cli::material::MaterialArgs),
    /// Write the scene for another renderer (Mitsuba 3).
    Export(cli::export::ExportArgs),
    /// What made an EXR: the build, scene files, settings and command in its header.
    Info(cli::info::InfoArgs),
}

fn main() -> ExitCode {
    // A closed stdout (`rendeq render ... | head -1`) ends the process as it
    // ends other Unix tools, instead of a panic in println!: Rust ignores
    // SIGPIPE by default, so every write would fail with EPIPE.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // glibc serves blocks above 128 KiB to 32 MiB with mmap and unmaps them
    // when freed, so every large temporary of a BVH build (per-subtree node
    // arrays, collapse tables) is faulted in and zeroed by the kernel again.
    // Keeping them in the heap makes a million-triangle build faster
    // (docs/performance.md#a-million-triangles).
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; no thread exists yet.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 256 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => cli::render::run(a),
        Command::Merge(a) => cli::merge::run(a),
        Command::Raster(a) => cli::raster::run(a),
        Command::Diff(a) => cli::diff::run(a),
        Command::Compare(a) => cli::compare::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Validate(a) => cli::validate::run(a),
        Command::Converge(a) => cli::converge::run(a),
        Command::Material(a) => cli::material::run(a),
        Command::Export(a) => cli::export::run(a),
        Command::Info(a) => cli::info::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<cli::Interrupted>() => {
            let code = e
                .downcast_ref::<cli::Interrupted>()
                .map_or(1, |i| i.exit_code());
            eprintln!("{e}");
            ExitCode::from(code)
        }
        Err(e) if e.is::<cli::Inconclusive>() => {
            eprintln!("{e}");
            ExitCode::from(3)
        }
        Err(e) if e.is::<cli::CheckFailed>() => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
