//! What the gallery benchmarks share (`benches/scaling.rs` here and
//! shade-gpu's `benches/gallery.rs`): their settings from the environment
//! and the gallery scenes to run.

use std::path::{Path, PathBuf};

/// `SHADEC_BENCH_SIZE` (`WxH`), `SHADEC_BENCH_SPP` and `SHADEC_BENCH_RUNS`,
/// each with the bench's default where unset or unreadable.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    pub size: (u32, u32),
    pub spp: u32,
    pub runs: usize,
}

impl Settings {
    pub fn from_env(size: (u32, u32), spp: u32, runs: usize) -> Settings {
        let var = |k: &str| std::env::var(k).ok();
        let size = var("SHADEC_BENCH_SIZE")
            .and_then(|s| {
                let (a, b) = s.split_once(['x', 'X'])?;
                Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
            })
            .filter(|&(w, h): &(u32, u32)| w > 0 && h > 0)
            .unwrap_or(size);
        let spp = var("SHADEC_BENCH_SPP").and_then(|s| s.parse().ok()).filter(|n| *n > 0).unwrap_or(spp);
        let runs = var("SHADEC_BENCH_RUNS").and_then(|s| s.parse().ok()).unwrap_or(runs).max(1);
        Settings { size, spp, runs }
    }
}

/// The gallery's scene files (`examples/scenes/*.toml`) in name order,
/// those whose path contains one of the command line's arguments when it
/// has any (flags, as `cargo bench` passes `--bench`, are skipped).
pub fn gallery_scenes() -> Vec<PathBuf> {
    let filter: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&root)
        .map(|d| d.flatten().map(|e| e.path()).collect::<Vec<_>>())
        .unwrap_or_default()
        .into_iter()
        .filter(|p: &PathBuf| p.extension().is_some_and(|x| x == "toml"))
        .filter(|p| filter.is_empty() || filter.iter().any(|f| p.to_string_lossy().contains(f.as_str())))
        .collect();
    paths.sort();
    paths
}

/// The load averages over 1, 5 and 15 minutes (`/proc/loadavg`), or "?".
pub fn load_average() -> String {
    let text = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let fields: Vec<&str> = text.split_whitespace().take(3).collect();
    if fields.is_empty() { "?".into() } else { fields.join(" ") }
}
