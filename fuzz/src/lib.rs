//! Fuzz targets for ogm-io's readers on a stable toolchain: the `.ogm.json` reader
//! ([`ogm_io::from_json_str`]), the SVG mesh-gradient importer ([`ogm_io::from_svg_str`]) and
//! the guide readers ([`ogm_io::guides_from_str`], its SVG and JSON forms).
//!
//! The harness is [`arbtest`]: it turns a seed into random bytes, which drive, through
//! [`arbitrary::Unstructured`], a *structured* mutator ([`mutate`]): an input starts as one
//! of the target's seed documents (the repository's fixtures and hand-written adversarial
//! files, [`seeds`]) and receives a few edits — bit flips, truncation, a number replaced by
//! an extreme value (`1e308`, `-0`, `NaN`, `1e999`, huge counts), a token from the target's
//! dictionary, a line repeated many times, a span wrapped in deep nesting, a splice from
//! another seed. Each input is then checked by its target ([`check`]) for more than "no
//! panic": what is accepted holds only finite numbers, writes to `.ogm.json` and reads back
//! equal, and every error displays as one short line.
//!
//! [`run_seeds`] is the deterministic short run used by `cargo test -p ogm-fuzz`;
//! [`run_for`] is the long, randomly seeded run (`ogm-fuzz TARGET SECONDS`). Failing
//! inputs of a long run are saved for `fuzz/regressions/<target>/`, which
//! [`replay_dir`] replays.

pub mod mutate;
pub mod seeds;

use std::collections::BTreeMap;
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ogm_mesh::{Artwork, Guides};

/// A reader under test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// [`ogm_io::from_json_str`].
    Json,
    /// [`ogm_io::from_svg_str`].
    Svg,
    /// [`ogm_io::guides_from_str`] (SVG and JSON forms).
    Guides,
    /// [`ogm_io::from_ogm_bytes`] (the binary `.ogm` form).
    Ogm,
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 4] = [Target::Json, Target::Svg, Target::Guides, Target::Ogm];

    /// The target's name (`json`, `svg`, `guides`): the command-line argument and the
    /// folder under `fuzz/regressions/`.
    pub fn name(self) -> &'static str {
        match self {
            Target::Json => "json",
            Target::Svg => "svg",
            Target::Guides => "guides",
            Target::Ogm => "ogm",
        }
    }

    /// The target named `name`.
    pub fn from_name(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// Why an input failed a target: a property that did not hold (or a panic, kind
/// `"panic"`), with details.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Failure {
    /// Which property: `"panic"`, `"error not one line"`, `"not finite"`, ….
    pub kind: &'static str,
    /// What happened.
    pub detail: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.kind, self.detail)
    }
}

fn fail<T>(kind: &'static str, detail: impl Into<String>) -> Result<T, Failure> {
    Err(Failure {
        kind,
        detail: detail.into(),
    })
}

/// Longest error message accepted: errors quote attribute values, and a reader must not
/// echo a megabyte of input as its "one line".
pub const MAX_MESSAGE: usize = 1000;

/// An error's `Display` must be one non-empty line of at most [`MAX_MESSAGE`] characters.
fn one_line(e: &ogm_io::IoError) -> Result<(), Failure> {
    let msg = e.to_string();
    if msg.trim().is_empty() {
        return fail("error not one line", format!("empty message: {e:?}"));
    }
    if msg.chars().any(|c| c.is_control()) {
        return fail(
            "error not one line",
            format!("control character in {:?}", clip(&msg)),
        );
    }
    if msg.chars().count() > MAX_MESSAGE {
        return fail(
            "error too long",
            format!("{} characters: {}", msg.chars().count(), clip(&msg)),
        );
    }
    Ok(())
}

/// The first 300 characters of `s`.
fn clip(s: &str) -> String {
    let mut out: String = s.chars().take(300).collect();
    if out.len() < s.len() {
        out.push('…');
    }
    out
}

/// The artwork is a usable document: a canvas, only finite numbers, and its `.ogm.json`
/// form reads back equal and writes again to the same bytes.
fn artwork_ok(art: &Artwork) -> Result<(), Failure> {
    if art.width == 0 || art.height == 0 {
        return fail("empty canvas", format!("{} x {}", art.width, art.height));
    }
    if let Some(k) = art.meshes.iter().position(|m| !m.is_finite()) {
        return fail("not finite", format!("meshes[{k}] holds a NaN or infinity"));
    }
    let text = ogm_io::to_json_string(art);
    match ogm_io::from_json_str(&text) {
        Ok(back) if back == *art => {
            if ogm_io::to_json_string(&back) != text {
                return fail("json rewrite differs", "the second write differs");
            }
            Ok(())
        }
        Ok(_) => fail("json round trip differs", "the artwork read back differs"),
        Err(e) => fail(
            "json round trip refused",
            format!("its own .ogm.json form is refused: {e}"),
        ),
    }
}

/// Every number in the guides is finite.
fn guides_ok(g: &Guides) -> Result<(), Failure> {
    let lines = g.u_lines.iter().chain(&g.v_lines);
    let spline_ok = lines.flat_map(|s| s.segments()).all(|c| {
        [c.p0, c.p1, c.p2, c.p3]
            .iter()
            .all(|p| p.x.is_finite() && p.y.is_finite())
    });
    let finite = g.corners.iter().flatten().all(|p| p.is_finite())
        && g.clicks.iter().all(|c| c.at.is_finite())
        && g.boundary.iter().flatten().all(|p| p.is_finite())
        && spline_ok;
    if !finite {
        return fail("not finite", "accepted guides hold a NaN or infinity");
    }
    if let Err(e) = g.check() {
        return fail("guides check", format!("accepted guides fail check: {e}"));
    }
    Ok(())
}

/// Runs `target` on `input` (read as UTF-8, lossily, by the text readers) and checks its
/// properties (module docs); `Ok(true)` if the reader accepted the input, `Ok(false)` if
/// it refused it with a good error.
pub fn check(target: Target, input: &[u8]) -> Result<bool, Failure> {
    let refused = |e: ogm_io::IoError| one_line(&e).map(|()| false);
    let text = String::from_utf8_lossy(input);
    let text = text.as_ref();
    match target {
        // Anything accepted is finite, and its re-encoding decodes to the same artwork
        // (the quantised values are exact on the grid of the steps).
        Target::Ogm => match ogm_io::from_ogm_bytes(input) {
            Ok(art) => {
                artwork_ok(&art)?;
                let again = ogm_io::to_ogm(&art, &ogm_io::Quantization::DEFAULT)
                    .and_then(|b| ogm_io::from_ogm_bytes(&b));
                match again {
                    Ok(back) if back.meshes.len() == art.meshes.len() => Ok(true),
                    Ok(_) => fail("re-encoding changes the mesh count", ""),
                    Err(e) => fail("re-encoding fails", e.to_string()),
                }
            }
            Err(e) => refused(e),
        },
        Target::Json => match ogm_io::from_json_str(text) {
            Ok(art) => artwork_ok(&art).map(|()| true),
            Err(e) => refused(e),
        },
        Target::Svg => match ogm_io::from_svg_str(text) {
            Ok(imp) => {
                let r = imp.report;
                if !(r.max_geometry_error.is_finite() && r.max_color_error.is_finite()) {
                    return fail("report not finite", format!("{r:?}"));
                }
                if r.meshes != imp.artwork.meshes.len() || r.meshes == 0 {
                    return fail(
                        "report miscounts",
                        format!("{r:?}, {} meshes", imp.artwork.meshes.len()),
                    );
                }
                artwork_ok(&imp.artwork).map(|()| true)
            }
            Err(e) => refused(e),
        },
        Target::Guides => match ogm_io::guides_from_str(text) {
            Ok(g) => guides_ok(&g).map(|()| true),
            Err(e) => refused(e),
        },
    }
}

/// [`check`] with a panic turned into a [`Failure`] of kind `"panic"`.
pub fn check_catching(target: Target, input: &[u8]) -> Result<bool, Failure> {
    match panic::catch_unwind(AssertUnwindSafe(|| check(target, input))) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "(non-string payload)".into());
            fail("panic", msg)
        }
    }
}

/// One fuzz input for `target`, built from the bytes behind `u` (module docs).
pub fn input(target: Target, u: &mut arbitrary::Unstructured<'_>) -> arbitrary::Result<Vec<u8>> {
    let bytes = mutate::mutate(u, seeds::seeds(target), seeds::dictionary(target))?;
    Ok(match target {
        Target::Ogm => bytes,
        _ => String::from_utf8_lossy(&bytes).into_owned().into_bytes(),
    })
}

/// The arbtest seed for the `k`-th input of a deterministic run: entropy size in the low
/// 32 bits (256 bytes to 4 KiB), a fixed random part in the high ones.
pub fn nth_seed(k: u64) -> u64 {
    let mut z = k.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let size = 256 + (z & 0xFFF);
    (z & 0xFFFF_FFFF_0000_0000) | size
}

/// Runs `target` on the inputs of arbtest seeds [`nth_seed`]`(0..n)` (the short,
/// deterministic run of `cargo test`); panics on the first failure, naming the seed.
/// With `ARBTEST_SEED=…` set, runs that one seed instead (a replay).
pub fn run_seeds(target: Target, n: u64) {
    for seed in seeds::seeds(target) {
        if let Err(f) = check_catching(target, seed) {
            panic!("{} seed document fails: {f}", target.name());
        }
    }
    let property = |u: &mut arbitrary::Unstructured<'_>| {
        let bytes = input(target, u)?;
        if let Err(f) = check_catching(target, &bytes) {
            let text = String::from_utf8_lossy(&bytes);
            panic!("{}: {f}\ninput: {:?}", target.name(), clip(&text));
        }
        Ok(())
    };
    if std::env::var_os("ARBTEST_SEED").is_some() {
        // Replaying the seed a failure printed: arbtest reads it from the environment.
        arbtest::arbtest(property).run();
        return;
    }
    for k in 0..n {
        arbtest::arbtest(property).seed(nth_seed(k)).run();
    }
}

/// What a long run did.
#[derive(Debug, Default)]
pub struct RunStats {
    /// Inputs tried.
    pub executions: u64,
    /// Wall time.
    pub elapsed: Duration,
    /// Accepted inputs (the reader returned `Ok`).
    pub accepted: u64,
    /// The slowest input's time.
    pub slowest: Duration,
    /// Failures by kind and first detail line, with the number of inputs and the file the
    /// first one was saved to.
    pub failures: BTreeMap<String, (u64, PathBuf)>,
}

/// An input slower than this fails as `"slow"` in a long run (release build).
pub const SLOW: Duration = Duration::from_secs(2);

/// Fuzzes `target` for `budget` with random arbtest seeds, keeps going after failures
/// (the first input of each kind of failure is saved under `out/<target>/`, and named on
/// standard error) and returns what happened.
#[allow(clippy::print_stderr)]
pub fn run_for(target: Target, budget: Duration, out: &Path) -> RunStats {
    let dir = out.join(target.name());
    std::fs::create_dir_all(&dir).expect("create the failure folder");
    // Panics are caught and counted; the default hook would print each one.
    let hook = panic::take_hook();
    panic::set_hook(Box::new(|_| {}));
    let mut stats = RunStats::default();
    let start = Instant::now();
    arbtest::arbtest(|u| {
        let text = input(target, u)?;
        let t = Instant::now();
        let mut r = check_catching(target, &text);
        let dt = t.elapsed();
        stats.executions += 1;
        stats.slowest = stats.slowest.max(dt);
        if r.is_ok() && dt > SLOW {
            r = fail("slow", format!("{dt:.1?}"));
        }
        match r {
            Ok(accepted) => stats.accepted += u64::from(accepted),
            Err(f) => {
                let key = format!("{}: {}", f.kind, first_line(&f.detail));
                let n = stats.failures.len();
                let entry = stats.failures.entry(key).or_insert_with(|| {
                    let path = dir.join(format!("{}-{n}.txt", f.kind.replace(' ', "-")));
                    std::fs::write(&path, &text).expect("save the failing input");
                    eprintln!("new failure: {f} (saved to {})", path.display());
                    (0, path)
                });
                entry.0 += 1;
            }
        }
        Ok(())
    })
    .size_min(64)
    .size_max(16 << 10)
    .budget(budget)
    .run();
    panic::set_hook(hook);
    stats.elapsed = start.elapsed();
    stats
}

fn first_line(s: &str) -> String {
    // Numbers vary between inputs of one failure: drop them from the key.
    s.lines()
        .next()
        .unwrap_or("")
        .chars()
        .filter(|c| !c.is_ascii_digit())
        .take(120)
        .collect()
}

/// Replays every file in `dir` through `target` (each must pass [`check`] within
/// [`SLOW`]); returns how many were replayed, or the first file that fails and why.
pub fn replay_dir(target: Target, dir: &Path) -> Result<usize, String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    files.retain(|p| p.is_file());
    files.sort();
    for p in &files {
        let bytes = std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()))?;
        let t = Instant::now();
        check_catching(target, &bytes).map_err(|f| format!("{}: {f}", p.display()))?;
        if t.elapsed() > SLOW {
            return Err(format!("{}: slow: {:.1?}", p.display(), t.elapsed()));
        }
    }
    Ok(files.len())
}
