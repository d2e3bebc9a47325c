//! The `ogm vectorize` command line: its flags, their parsers and their help.

use super::*;

/// Arguments of `ogm vectorize`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  ogm vectorize photo.jpg --grid 12x12 --report photo.html
      fit a 12x12 mesh; write photo.ogm.json, photo.ogm.png and a visual report
  ogm vectorize photos/ --out-dir meshes/ --threads 2
      vectorize every image of photos/ into meshes/, a summary table at the end")]
pub(crate) struct Args {
    /// Images (PNG, JPEG, WebP, TIFF, BMP or GIF) or directories of them; the bundled sample photo when omitted.
    /// More than one image, or a directory, is a batch (outputs in --out-dir).
    pub(super) images: Vec<PathBuf>,
    /// Object mask (PNG, >= 128 = object: white on black, or opaque on transparent), same
    /// size as the image. Repeat for several objects: later masks paint over earlier ones;
    /// each separate part of a mask gets its own mesh.
    #[arg(long)]
    pub(super) mask: Vec<PathBuf>,
    /// Label image (PNG, or another lossless format; not JPEG): one mesh per non-zero label,
    /// in increasing label order; an anti-aliased image's blended edges go to the labels
    /// they blend.
    #[arg(long, conflicts_with = "mask")]
    pub(super) labels: Option<PathBuf>,
    /// Guide file (SVG or JSON): corners, mesh-line clicks, vector lines, boundary
    /// (see docs/init.md).
    #[arg(long)]
    pub(super) guides: Option<PathBuf>,
    /// The four boundary corners, `x,y,x,y,x,y,x,y` in pixels (overrides the guides').
    #[arg(long, value_parser = parse_corners, allow_hyphen_values = true)]
    pub(super) corners: Option<[DVec2; 4]>,
    /// Refuse masks with holes instead of filling them (with a warning).
    #[arg(long)]
    pub(super) no_fill_holes: bool,
    /// Keep one mesh per object even where its Coons patch folds (by default such an
    /// object is split into parts, one mesh each; see docs/init.md).
    #[arg(long)]
    pub(super) no_split: bool,
    /// Without a mask, labels or a cut-out alpha channel: how finely the photo is cut into
    /// regions, one mesh each over a background mesh (low, medium, high; see
    /// docs/regions.md).
    #[arg(long, value_parser = parse_detail, default_value = "medium", conflicts_with_all = ["mask", "labels", "frame"])]
    pub(super) detail: Detail,
    /// Without a mask: the most spots, small meshes laid last over what the region meshes
    /// still draw wrong (stars, glints, small marks; each kept only where it pays; 0: none;
    /// default by --detail: 128, 512, 1024; see docs/regions.md, Spots).
    #[arg(long, conflicts_with_all = ["mask", "labels", "frame"])]
    pub(super) spots: Option<usize>,
    /// A photo cut into regions with more pixels than this is cut and fitted resampled to
    /// about this many, and its meshes are scaled back to its size (docs/regions.md, Large
    /// photos; 307200 = 640x480).
    #[arg(long, default_value_t = RegionOptions::DEFAULT_WORK_PIXELS, conflicts_with_all = ["mask", "labels", "frame"])]
    pub(super) work_pixels: usize,
    /// Without a mask: fit the background mesh again to what the region meshes leave of
    /// it (better on flat graphics and objects on a plain ground, up to +0.7 dB; 20-40 %
    /// more time; docs/regions.md, Background refit).
    #[arg(long, conflicts_with_all = ["mask", "labels", "frame"])]
    pub(super) refit_background: bool,
    /// Fit one mesh to the whole frame (or the alpha channel's object) instead of cutting
    /// the photo into regions.
    #[arg(long, conflicts_with_all = ["mask", "labels"])]
    pub(super) frame: bool,
    /// Patches, columns x rows [default: 10x10 at most, fewer for an object too small for
    /// it; with --target-psnr or --max-points, a coarse grid from each object's size,
    /// refined; for a photo cut into regions, the background mesh's grid]. The parts of an
    /// object split by its shape share its points, with more where a part's outline needs
    /// them (but not under --max-points or --max-bytes)
    #[arg(long, value_parser = parse_grid, allow_hyphen_values = true)]
    pub(super) grid: Option<Grid>,
    /// The mesh file to write (default: <image stem>.ogm.json in the current directory);
    /// a name ending in .ogm writes the compact binary form.
    #[arg(short, long)]
    pub(super) output: Option<PathBuf>,
    /// Quantisation of a .ogm output: auto (the coarsest steps whose render stays within a
    /// mean of 0.25 levels of the unquantised one and within 0.1 dB of its PSNR on the
    /// photo), or a level 1 … 12, each level down doubling every step (about one bit a
    /// number less, twice the error); see docs/format.md.
    #[arg(long, default_value_t = crate::export::Quality::Auto, allow_negative_numbers = true)]
    pub(super) quality: crate::export::Quality,
    /// The rendered PNG to write (default: <image stem>.ogm.png in the current directory).
    #[arg(long)]
    pub(super) png: Option<PathBuf>,
    /// Also write the mesh as PDF (type-7 mesh shading).
    #[arg(long)]
    pub(super) pdf: Option<PathBuf>,
    /// Also write the mesh as EPS (LanguageLevel 3 shfill).
    #[arg(long)]
    pub(super) eps: Option<PathBuf>,
    /// Also write the mesh as SVG 2 mesh gradients (Inkscape), its own grid; a .svgz name
    /// writes it gzip-compressed.
    #[arg(long)]
    pub(super) svg: Option<PathBuf>,
    /// Most Levenberg–Marquardt iterations per pyramid level (0: the initial mesh, unfitted;
    /// with free colours every level takes 60 % of it, see docs/fit.md).
    #[arg(long, default_value_t = FitOptions::DEFAULT.iterations, allow_negative_numbers = true)]
    pub(super) iterations: usize,
    /// Gaussian-pyramid levels of the coarse-to-fine fit, 1 to 8 (default: as many as keep
    /// the mesh's median patch at least 8 pixels across, see docs/fit.md).
    #[arg(long)]
    pub(super) levels: Option<usize>,
    /// Smoothness weight λ (paper Eq. 5).
    #[arg(long, default_value_t = FitOptions::DEFAULT.lambda, allow_negative_numbers = true)]
    pub(super) lambda: f64,
    /// Weight β of the vector lines drawn in --guides (paper Eq. 6).
    #[arg(long, default_value_t = FitOptions::DEFAULT.beta, allow_negative_numbers = true)]
    pub(super) beta: f64,
    /// Weight μ of the outline term: a masked object's mesh border held on its outline, so
    /// that its edges do not cut the outline's corners off (see docs/fit.md, The outline
    /// term; 0 turns it off; a photo cut into regions does not use it).
    #[arg(long, default_value_t = FitOptions::DEFAULT.outline, allow_negative_numbers = true)]
    pub(super) outline: f64,
    /// Refine adaptively after the fit: insert mesh lines where the error is largest until
    /// the PSNR on the objects reaches this many dB (see docs/fit.md, Adaptive meshes); a
    /// photo cut into regions is refined as one artwork until the PSNR on the whole photo
    /// does (docs/regions.md, Targets and budgets).
    #[arg(long, allow_negative_numbers = true)]
    pub(super) target_psnr: Option<f64>,
    /// Refine adaptively, up to this many control points per object; a photo cut into
    /// regions: in the whole artwork, shared among its meshes by where the error is.
    #[arg(long)]
    pub(super) max_points: Option<usize>,
    /// Keep the .ogm file within this many bytes (at --quality): point budgets are tried in
    /// 1-4 whole runs, the best artwork within it kept (with --target-psnr: the fewest
    /// points reaching it). The mesh file is then <stem>.ogm.
    #[arg(long)]
    pub(super) max_bytes: Option<usize>,
    /// Print the fit's progress (one line per LM iteration) on stderr.
    #[arg(short, long)]
    pub(super) verbose: bool,
    /// Print only errors: no progress, warnings or summary.
    #[arg(short, long, conflicts_with = "verbose")]
    pub(super) quiet: bool,
    /// Worker threads (default: one per core); the outputs are the same for any count.
    #[arg(long)]
    pub(super) threads: Option<usize>,
    /// Directory of the outputs named after each image (default: the current directory).
    #[arg(long)]
    pub(super) out_dir: Option<PathBuf>,
    /// Also write a self-contained HTML report: input, reconstruction, mesh overlay, error
    /// heat map, metrics, energy per LM iteration, warnings and the settings.
    #[arg(long)]
    pub(super) report: Option<PathBuf>,
    /// Point colours: free (fitted as unknowns) or sampled (taken from the image where the
    /// point lies, the paper's) [default: free for the region and spot meshes of a photo
    /// cut into regions, whose background stays the sampled frame mesh; sampled for an
    /// object or the frame; see docs/fit.md and docs/regions.md]
    #[arg(long, value_parser = parse_colors, conflicts_with = "free_colors")]
    pub(super) colors: Option<Colors>,
    /// The same as --colors free.
    #[arg(long)]
    pub(super) free_colors: bool,
    /// Refuse images (and masks, label images) of more pixels than this, checked from the
    /// file's header before decoding.
    #[arg(long, default_value_t = LoadOptions::DEFAULT_MAX_PIXELS)]
    pub(super) max_pixels: u64,
    /// Colour tolerance of the PDF/EPS/SVG sub-patches, in 8-bit levels.
    #[arg(long, default_value_t = crate::export::default_tolerance(), allow_negative_numbers = true)]
    pub(super) tolerance: f64,
}

/// A grid of patches, `COLSxROWS`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid(pub(super) (usize, usize));

impl fmt::Display for Grid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.0 .0, self.0 .1)
    }
}

pub(super) fn parse_grid(s: &str) -> Result<Grid, String> {
    crate::render::parse_size(s).map(Grid)
}

/// A `--colors` value: how point colours are fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Colors {
    /// Unknowns of the fit.
    Free,
    /// `c = I(x, y)`, sampled from the image.
    Sampled,
}

/// A `--colors` value.
pub(super) fn parse_colors(s: &str) -> Result<Colors, String> {
    match s {
        "free" => Ok(Colors::Free),
        "sampled" => Ok(Colors::Sampled),
        _ => Err(format!("expected free or sampled, got '{s}'")),
    }
}

/// A `--detail` value.
pub(super) fn parse_detail(s: &str) -> Result<Detail, String> {
    Detail::from_name(s).ok_or_else(|| format!("expected low, medium or high, got '{s}'"))
}

/// Parses `x,y,x,y,x,y,x,y` (four corners, pixels).
pub(super) fn parse_corners(s: &str) -> Result<[DVec2; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("'{s}' is not a list of numbers x,y,x,y,x,y,x,y"))?;
    if v.len() != 8 {
        return Err(format!(
            "'{s}' has {} numbers, need 8 (four corners x,y)",
            v.len()
        ));
    }
    Ok([0, 1, 2, 3].map(|k| DVec2::new(v[2 * k], v[2 * k + 1])))
}
