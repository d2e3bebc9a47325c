//! One image's work: decode, objects, the pipeline, outputs, summary.

use super::*;

/// What one image's work made: its summary, the lines for stdout (exports written), its
/// warnings and the other lines for stderr (the adaptive refinement's).
pub(super) type Made = (Done, Vec<String>, Vec<String>, Vec<String>);

/// The LM energy of every iteration, per object: `(level, iteration, energy, accepted)`.
pub(crate) type Trace = Vec<Vec<(usize, usize, f64, bool)>>;

#[allow(clippy::print_stderr)]
pub(super) fn vectorize_image(
    job: &Job,
    s: &Settings,
    bar: &JobProgress<'_>,
    start: Instant,
) -> Result<Made, CliError> {
    let limits = LoadOptions {
        max_pixels: s.max_pixels,
    };
    let image = match &job.source {
        Source::File(p) => Image::load_with(p, &limits)?,
        Source::Sample => Image::decode(SAMPLE)?,
    };
    let mut masks = Vec::new();
    for p in &s.masks {
        masks.push(Mask::load_for(p, &image).map_err(|e| named(p, e))?);
    }
    let labels = match &s.labels {
        Some(p) => {
            refuse_lossy_labels(p)?;
            Some(Image::load_with(p, &limits).map_err(|e| named(p, e))?)
        }
        None => None,
    };
    let mut guides = match &s.guides {
        Some(p) => ogm_io::read_guides_over(p, image.width(), image.height())?,
        None => Guides::default(),
    };
    if s.corners.is_some() {
        guides.corners = s.corners;
    }
    let objects = match (&labels, masks.is_empty()) {
        (Some(l), _) => Objects::Labels(l),
        (None, false) => Objects::Masks(&masks),
        (None, true) => match &s.regions {
            Some(r) if !places_objects(&guides) && !has_cutout(&image) => Objects::Regions(r),
            _ => Objects::Auto,
        },
    };
    // A photo cut into regions takes its meshes' colours from `RegionOptions::free_colors`
    // (`--colors`), its background staying the frame mesh; the fit options' choice is an
    // object's (`--colors free` on regions would free the background too).
    let regions = match objects {
        Objects::Regions(r) => Some(r),
        _ => None,
    };
    let mut options = s.options.clone();
    if regions.is_some() {
        options.fit.free_colors = false;
    }
    bar.stage("building the initial meshes");
    let verbose = s.verbose;
    // Per run (each starts with `Initialised`: a size budget's whole pipelines, a photo's
    // refinement runs).
    let traces: Mutex<Vec<Trace>> = Mutex::new(Vec::new());
    let observer = |event: Event<'_>| {
        bar.event(&event);
        if let Ok(mut all) = traces.lock() {
            match event {
                Event::Initialised { objects } => {
                    all.push(Vec::new());
                    // A refinement's or size budget's next artwork.
                    if verbose && all.len() > 1 {
                        eprintln!("run {}: {objects} mesh(es)", all.len());
                    }
                }
                Event::Iteration { object, progress } => {
                    if all.is_empty() {
                        all.push(Vec::new());
                    }
                    let t = all.last_mut().expect("a run's trace");
                    if t.len() <= object {
                        t.resize(object + 1, Vec::new());
                    }
                    let it = progress.iteration;
                    t[object].push((progress.level, it.iteration, it.cost, it.accepted));
                }
                _ => {}
            }
        }
        if let (
            true,
            Event::Refined {
                object,
                step,
                points,
                psnr,
            },
        ) = (verbose, event)
        {
            eprintln!(
                "object {} refinement step {step}: {points} points, PSNR {psnr:.2} dB",
                object + 1
            );
        }
        if let (true, Event::Iteration { object, progress }) = (verbose, event) {
            let it = progress.iteration;
            let step = match (it.accepted, it.trial_cost) {
                (true, _) => "accepted".to_string(),
                (false, Some(t)) => format!("rejected (trial energy {t:.6e})"),
                (false, None) => "rejected (trial mesh folds)".to_string(),
            };
            eprintln!(
                "object {} level {} iteration {}: energy {:.6e}, step {step}, damping {:.1e}",
                object + 1,
                progress.level,
                it.iteration,
                it.cost,
                it.damping
            );
        }
        ControlFlow::Continue(())
    };
    // With --max-bytes, point budgets are tried until the .ogm file is within it; an
    // artwork the encoder refuses is a failure of the work, not a size.
    let unmeasured: Mutex<Option<String>> = Mutex::new(None);
    let (result, sized) = match s.max_bytes {
        None => (
            vectorize(&image, objects, &guides, &options, observer),
            None,
        ),
        Some(limit) => {
            // Each budget is measured on the file that would be written: at the steps
            // --quality gives (for auto, chosen within the render bound on the photo,
            // the object being the render's opaque pixels, as no coverage is known yet).
            let size = |art: &Artwork| match crate::export::ogm_bytes(
                art,
                s.quality,
                Some((&image, None)),
            ) {
                Ok((b, _)) => b.len(),
                Err(e) => {
                    if let Ok(mut f) = unmeasured.lock() {
                        f.get_or_insert(e.msg);
                    }
                    usize::MAX
                }
            };
            match vectorize_within_size(&image, objects, &guides, &options, limit, size, observer) {
                Ok((v, r)) => (Ok(v), Some(r)),
                Err(e) => (Err(e), None),
            }
        }
    };
    if let Some(e) = unmeasured.into_inner().ok().flatten() {
        return Err(CliError::work(format!("the .ogm encoding: {e}")));
    }
    let result = result.map_err(|e| match e {
        MeshError::OverSize { smallest, limit } => CliError(format!(
            "--max-bytes {limit}: the smallest artwork made is a {smallest}-byte .ogm file; \
             allow more bytes, or a lower --quality"
        )),
        e => mask_error(e, &s.masks),
    })?;
    bar.stage("rendering and writing");
    let several = result.objects.len() > 1;
    let mut warnings = Vec::new();
    // A photo cut into regions: the regions' own warnings (a slight fold, a border
    // followed) are the method's business, not the user's; the background's are kept.
    let warned = match result.regions {
        Some(_) => 1,
        None => result.objects.len(),
    };
    // The meshes' names: "object N", and the parts of a split object "object N, part i of
    // p" ("part i of p" when it is the only object; its parts were called objects 11, 12).
    let mut names = Vec::with_capacity(result.objects.len());
    let mut object = 0;
    for o in &result.objects {
        if o.part.as_ref().is_none_or(|p| p.index == 0) {
            object += 1;
        }
        names.push((object, o.part.as_ref().map(|p| (p.index + 1, p.parts))));
    }
    let shown: Vec<(warnings::Name, &InitWarning)> = (result.objects.iter().enumerate())
        .take(warned)
        .flat_map(|(k, o)| {
            let name = names[k];
            o.warnings.iter().map(move |w| (name, w))
        })
        // A minor warning (a side just past its tolerance, a sliver of fold) only with -v.
        .filter(|(_, w)| s.verbose || !w.is_minor())
        .collect();
    warnings.extend(warnings::warning_lines(&shown, several, object));
    for (p, m) in s.masks.iter().zip(&masks) {
        if let Some(share) = inverted_share(m) {
            warnings.push(format!(
                "{}: the object is all but a hole (it covers {:.0} % of the image and its whole \
                 border): is the mask inverted? An object mask is white on black, or opaque \
                 on transparent",
                p.display(),
                100.0 * share
            ));
        }
    }
    let art = &result.artwork;
    // The fit made these numbers: a failure from here on is one of the work.
    let work = |e: &dyn fmt::Display| CliError::work(e.to_string());
    ogm_io::validate(art).map_err(|e| work(&e))?;
    let coverage = result.coverage.as_ref().map(Mask::data);
    let (rgba, m) = render_and_compare(art, &image, coverage).map_err(CliError::into_work)?;
    let (w, h) = (art.width as usize, art.height as usize);
    // The preview is compressed fast: the balanced DEFLATE took 82 ms of a 2.2 s run on the
    // bundled photo, for a file 17 % smaller.
    let rendered = ogm_raster::encode_png_u8_with(w, h, 4, &rgba, ogm_raster::PngCompression::Fast)
        .map_err(|e| work(&e))?;
    // All bytes are made before the first file is written.
    let mesh_bytes = if ogm_io::is_ogm_path(&job.mesh) {
        // Under --max-bytes, the bytes the budget measured (the same call, deterministic).
        let object = if s.max_bytes.is_some() {
            None
        } else {
            coverage
        };
        crate::export::ogm_bytes(art, s.quality, Some((&image, object)))?.0
    } else {
        ogm_io::to_json_string(art).into_bytes()
    };
    let mesh_size = mesh_bytes.len();
    let mut notes = Vec::new();
    // A fixed --quality can lose much more than auto's bound: the file's own figures, since
    // the summary's (and the PNG) are the unquantised mesh's.
    if let (crate::export::Quality::Level(q), true) = (s.quality, ogm_io::is_ogm_path(&job.mesh)) {
        let written = ogm_io::from_ogm_bytes(&mesh_bytes).map_err(|e| work(&e))?;
        let mq = compare_render(&written.meshes, &image, coverage, |_| {}).map_err(|e| work(&e))?;
        notes.push(format!(
            "{} at --quality {q} renders at PSNR {:.2} dB, E_px {:.2} (the summary and {} are the \
             unquantised mesh's)",
            job.mesh.display(),
            mq.psnr,
            mq.e_px,
            job.png.display()
        ));
    }
    let mut files: Vec<(PathBuf, Vec<u8>)> =
        vec![(job.mesh.clone(), mesh_bytes), (job.png.clone(), rendered)];
    for (path, format) in &job.exports {
        let (bytes, rep) = crate::export::encode(art, *format, &s.split, s.quality)
            .map_err(CliError::into_work)?;
        // Every export is said, as `ogm export` says it: its subdivision, or (the editable
        // SVG) its patches.
        let what = match rep {
            Some(rep) => Some(crate::export::describe(&rep)),
            None if *format == crate::export::Format::Svg => Some(format!(
                "{} patches, one SVG mesh patch each (editable)",
                art.patch_count()
            )),
            None => None,
        };
        if let Some(what) = what {
            notes.push(format!("wrote {}: {what}", path.display()));
        }
        files.push((path.clone(), crate::export::for_file(path, bytes)));
    }
    // The trace of the run kept: a size budget's runs are whole pipelines; a photo cut into
    // regions refines its artwork in one, whose runs are the last traces (with a target and
    // a size budget both, the pipelines' runs follow each other: exact when the kept
    // pipeline is the last).
    let mut traces = traces.into_inner().unwrap_or_default();
    if traces.is_empty() {
        traces.push(Vec::new());
    }
    let chosen = match (&sized, &result.regions) {
        (_, Some(regions)) => (regions.refinement.as_ref())
            .map(|r| (traces.len() + r.chosen).checked_sub(r.runs.len())),
        (Some(r), None) => Some(Some(r.chosen)),
        (None, None) => None,
    };
    let kept = (chosen.flatten())
        .filter(|&c| c < traces.len())
        .unwrap_or(traces.len() - 1);
    let trace = traces.swap_remove(kept);
    if let Some(path) = &job.report {
        let html = crate::report::html(&crate::report::Input {
            name: &job.stem,
            image: &image,
            rgba: &rgba,
            result: &result,
            metrics: &m,
            trace: &trace,
            warnings: &warnings,
            command: &s.command,
            options: &options,
            regions,
            seconds: start.elapsed().as_secs_f64(),
        })
        .map_err(CliError::into_work)?;
        files.push((path.clone(), html.into_bytes()));
        notes.push(format!("wrote {}", path.display()));
    }
    crate::output::write_all(&files)?;
    let mut said = Vec::new();
    for (k, o) in result.objects.iter().enumerate() {
        if let Some(a) = &o.adaptive {
            let who = if several {
                format!("object {}: ", k + 1)
            } else {
                String::new()
            };
            // A target not reached is said with how far it got.
            let short = match options.adaptive.and_then(|x| x.target_psnr) {
                Some(t) if a.psnr.1 < t => format!(
                    "; target {t:.2} dB not reached: {:.2} dB at {} points, {:.2} dB short",
                    a.psnr.1,
                    o.points,
                    t - a.psnr.1
                ),
                _ => String::new(),
            };
            let kept = match (a.uniform, a.stop) {
                (false, _) => String::new(),
                (true, StopReason::TargetReached) => format!(
                    "; the uniform {}x{} grid reaches the target with fewer points and is kept",
                    o.grid.0, o.grid.1
                ),
                (true, _) => format!(
                    "; the uniform {}x{} grid drew it better and is kept",
                    o.grid.0, o.grid.1
                ),
            };
            // A start over the point budget is brought down to it.
            let how = if a.reduced {
                "brought down to the point budget"
            } else {
                "refined"
            };
            said.push(format!(
                "{who}{how} from {}x{} to {}x{} in {} steps ({} + {} lines), {:.2} -> {:.2} dB; stopped: {}{short}{kept}",
                a.start.0, a.start.1, o.grid.0, o.grid.1, a.steps, a.lines.0, a.lines.1, a.psnr.0, a.psnr.1, a.stop
            ));
        }
    }
    if let Some(r) = &sized {
        said.push(size_kept(r));
    }
    // A photo cut into regions meets a target or budget as one artwork.
    // (A size budget's runs are said above.)
    let refined = result.regions.as_ref().filter(|r| r.refinement.is_some());
    if let Some(r) = refined.filter(|_| sized.is_none()) {
        said.push(artwork_refined(r, &options, art.point_count()));
    }
    let what = match (&result.regions, &result.objects[..]) {
        (Some(r), [bg, ..]) => format!(
            "{} mesh{}: {}x{} background mesh, {} region mesh{}{} ({} region{} found{}, {} mask{} large enough{}{}{}{})",
            art.meshes.len(),
            if art.meshes.len() == 1 { "" } else { "es" },
            bg.grid.0,
            bg.grid.1,
            r.kept,
            if r.kept == 1 { "" } else { "es" },
            match r.spots.1 {
                0 => String::new(),
                1 => " and 1 spot".to_string(),
                n => format!(" and {n} spots"),
            },
            r.segments,
            if r.segments == 1 { "" } else { "s" },
            // A dark or faded photo's regions are found on its contrast stretched.
            match r.contrast_gain > 1.0 {
                true => format!(" with the contrast stretched {:.1}x", r.contrast_gain),
                false => String::new(),
            },
            r.candidates,
            // A region opened into parts gives a mask for each.
            if r.candidates == 1 { "" } else { "s" },
            // The detail's cap on regions.
            match (r.over_cap, s.regions.as_ref().map(|o| o.max_regions)) {
                (0, _) | (_, None) => String::new(),
                (n, Some(cap)) => {
                    format!(", {n} smaller left out (at most {cap} regions at this --detail)")
                }
            },
            // Fitted region meshes that drew the photo no better than what lies under them.
            match r.fitted - r.kept.min(r.fitted) {
                0 => String::new(),
                n => format!(", {n} of {} fitted meshes dropped", r.fitted),
            },
            // Regions the background already drew within their points' cost.
            match r.unfitted {
                0 => String::new(),
                n => format!(", {n} left to the background unfitted"),
            },
            r.work_size
                .map(|(w, h)| format!(", at {w}x{h}"))
                .unwrap_or_default()
        ),
        (_, objects) => match objects {
            [o] => format!("{}x{} mesh", o.grid.0, o.grid.1),
            [o, rest @ ..] if rest.iter().all(|r| r.grid == o.grid) => {
                format!("{} {}x{} meshes", result.objects.len(), o.grid.0, o.grid.1)
            }
            all => format!("{} meshes", all.len()),
        },
    };
    let splits: Vec<usize> = result
        .objects
        .iter()
        .filter_map(|o| o.part.as_ref().filter(|p| p.index == 0).map(|p| p.parts))
        .collect();
    let what = match splits[..] {
        [] => what,
        [n] => format!("{what}, one object split into {n} parts"),
        _ => format!("{what}, {} objects split into parts", splits.len()),
    };
    let done = Done {
        stem: job.stem.clone(),
        what,
        points: art.point_count(),
        iterations: result.iterations(),
        seconds: start.elapsed().as_secs_f64(),
        metrics: m,
        mesh: job.mesh.clone(),
        mesh_size,
        png: job.png.clone(),
    };
    Ok((done, notes, warnings, said))
}

/// The line saying how `--max-bytes` was kept: the runs' points and bytes, the one kept.
fn size_kept(r: &SizeRefinement) -> String {
    let runs: Vec<String> = r
        .runs
        .iter()
        .map(|x| format!("{} points {} B {:.2} dB", x.points, x.size, x.psnr))
        .collect();
    let kept = r.runs[r.chosen];
    let unsplit = match r.unsplit {
        Some(k) => format!(
            "; every artwork with the objects split by their shapes was over it (the smallest {} B), so from run {} each object is one mesh, as with --no-split",
            r.runs[..k].iter().map(|x| x.size).min().unwrap_or(0),
            k + 1
        ),
        None => String::new(),
    };
    format!(
        "kept within --max-bytes {}: {} B, {} points, {:.2} dB (run {} of {}: {}){unsplit}",
        r.limit,
        kept.size,
        kept.points,
        kept.psnr,
        r.chosen + 1,
        r.runs.len(),
        runs.join("; ")
    )
}

/// What a target or budget did to a photo cut into regions: the artworks made, the one
/// kept, why it stopped, and how far a target not reached is.
fn artwork_refined(r: &RegionReport, options: &VectorizeOptions, points: usize) -> String {
    let asked = options.adaptive.as_ref();
    let Some(a) = &r.refinement else {
        return String::new();
    };
    let (first, kept) = (a.runs[0], a.runs[a.chosen]);
    let target = asked.and_then(|x| x.target_psnr);
    let made = match (target, a.runs.len()) {
        (None, _) if a.chosen == 0 => format!(
            "the detail's artwork ({points} points, {:.2} dB) is within the budget of {} and \
             drew the photo better than the budget's shares",
            kept.1,
            asked.and_then(|x| x.max_points).unwrap_or(points),
        ),
        (None, _) => format!(
            "{points} points for a budget of {}, shared by where the detail's {} points left \
             the error: {:.2} -> {:.2} dB",
            asked.and_then(|x| x.max_points).unwrap_or(points),
            first.0,
            first.1,
            kept.1
        ),
        (Some(_), 1) => format!("the detail's artwork: {points} points, {:.2} dB", kept.1),
        (Some(_), n) => format!(
            "the artwork refined in {n} runs: {} -> {points} points, {:.2} -> {:.2} dB",
            first.0, first.1, kept.1
        ),
    };
    // Without --max-points the artwork stops at the fit's limit on one mesh.
    let ceiling = match (a.stop, asked.and_then(|x| x.max_points)) {
        (StopReason::MaxPoints, None) => format!(
            " (at most {} points without --max-points: raise it for more)",
            options.fit.max_points
        ),
        _ => String::new(),
    };
    let short = match target {
        Some(t) if kept.1 < t => format!(
            "; target {t:.2} dB not reached: {:.2} dB at {points} points, {:.2} dB short{ceiling}",
            kept.1,
            t - kept.1
        ),
        _ => String::new(),
    };
    let stop = match target {
        Some(_) => format!("; stopped: {}", a.stop),
        None => String::new(),
    };
    format!("{made}{stop}{short}")
}

/// Whether there are guides: they are drawn on one object (the frame, or a boundary), so
/// the photo is not cut into regions.
pub(super) fn places_objects(g: &Guides) -> bool {
    *g != Guides::default()
}

/// Whether the image's alpha channel cuts an object out: transparent parts larger than
/// specks ([`ogm_mesh::pipeline::alpha_cutout`]; rounded corners do not).
pub(super) fn has_cutout(image: &Image) -> bool {
    ogm_mesh::pipeline::alpha_cutout(image).is_some()
}

/// The artwork rendered at scale 1 as 8-bit RGBA, and its error against `image` on
/// `coverage`: rendered in runs of rows, so that no float copy of the whole render is held
/// (a 48-megapixel photo's would take 768 MB).
fn render_and_compare(
    art: &Artwork,
    image: &Image,
    coverage: Option<&[bool]>,
) -> Result<(Vec<u8>, Metrics), CliError> {
    let (w, h) = (art.width as usize, art.height as usize);
    let mut rgba = Vec::with_capacity(w * h * 4);
    let m = compare_render(&art.meshes, image, coverage, |rows| {
        rgba.extend(rows.iter().map(|&s| ogm_raster::quantize_u8(s)));
    })?;
    Ok((rgba, m))
}

/// The share of the image that `mask` covers if it looks inverted — the object on every
/// pixel of the image's border and on more than half the image, the background only inside
/// (black on white: the mask of a photo's object drawn the wrong way round) — else `None`.
fn inverted_share(mask: &Mask) -> Option<f64> {
    let (w, h) = (mask.width(), mask.height());
    let border = (0..w)
        .flat_map(|x| [(x, 0), (x, h - 1)])
        .chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]));
    let share = mask.count() as f64 / (w * h) as f64;
    (share > 0.5 && share < 1.0 && border.into_iter().all(|(x, y)| mask.get(x, y))).then_some(share)
}

/// A label image stored as JPEG is refused: its compression shifts the colours along every
/// edge and in flat areas by a level or two, and each shifted colour is a label of its own
/// (a two-disk label image saved at quality 90 had 1,854 colours; with its blends resolved,
/// the near-black ones became objects that folded over 15 %).
fn refuse_lossy_labels(path: &Path) -> Result<(), CliError> {
    use std::io::Read;
    let mut magic = [0u8; 3];
    let jpeg = std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok_and(|()| magic == [0xFF, 0xD8, 0xFF]);
    match jpeg {
        true => Err(CliError(format!(
            "{}: a JPEG label image: its compression adds colours, each a label; save the \
             labels without loss (PNG, TIFF, BMP, GIF)",
            path.display()
        ))),
        false => Ok(()),
    }
}

/// A library error about the `k`-th `--mask` named by its file.
pub(super) fn mask_error(e: MeshError, masks: &[PathBuf]) -> CliError {
    let file = |s: &ObjectSource| match s {
        ObjectSource::Mask(k) => masks.get(*k).map(|p| p.display().to_string()),
        ObjectSource::Label(_)
        | ObjectSource::Region(_)
        | ObjectSource::Spot(_)
        | ObjectSource::Alpha => None,
    };
    match &e {
        MeshError::EmptyMask { mask } => match file(mask) {
            Some(f) => CliError(format!("{f}: the mask is empty (no pixel >= 128 of 255: white on black, or opaque on transparent)")),
            None => CliError::from_mesh(&e),
        },
        MeshError::InObject {
            object,
            from: Some(from),
            source,
        } => match file(from) {
            Some(f) => CliError {
                msg: format!("object {} ({f}): {source}", object + 1),
                code: CliError::from_mesh(source).code,
            },
            None => CliError::from_mesh(&e),
        },
        _ => CliError::from_mesh(&e),
    }
}

/// An invalid option named by its flag rather than its library field.
pub(super) fn flag_error(e: ogm_mesh::MeshError) -> CliError {
    match e {
        ogm_mesh::MeshError::InvalidOption {
            name,
            value,
            expected,
        } => {
            let flag = match name {
                "init.cols" | "init.rows" => "--grid",
                "fit.iterations" => "--iterations",
                "fit.lambda" => "--lambda",
                "fit.beta" => "--beta",
                "fit.outline" => "--outline",
                "fit.levels" => "--levels",
                "adaptive.target_psnr" => "--target-psnr",
                "adaptive.max_points" => "--max-points",
                "regions.work_pixels" => "--work-pixels",
                other => other,
            };
            let what = if flag == "--grid" {
                format!("{} {value}", &name[5..])
            } else {
                value
            };
            CliError(format!("{flag} {what}: {expected}"))
        }
        e => CliError::from(e),
    }
}
