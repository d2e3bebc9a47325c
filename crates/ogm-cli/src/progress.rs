//! Progress of `ogm vectorize` on a terminal (indicatif): a line per image being worked on,
//! a line per object of it being fitted (level, LM iteration, energy; refinement step,
//! points and PSNR), and with several images a bar of images done. Nothing is drawn when
//! stderr is not a terminal, with `--quiet`, or with `-v` (whose lines are the progress).

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Duration;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use ogm_mesh::pipeline::Event;

/// The progress display of one run (hidden when it must not draw).
pub(crate) struct Progress {
    multi: MultiProgress,
    images: Option<ProgressBar>,
    batch: bool,
}

impl Progress {
    /// A display for `images` images, drawn on stderr if `draw` and stderr is a terminal.
    pub(crate) fn new(draw: bool, images: usize) -> Self {
        let target = if draw && std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let multi = MultiProgress::with_draw_target(target);
        let bar = (images > 1).then(|| {
            let bar = multi.add(ProgressBar::new(images as u64));
            bar.set_style(
                ProgressStyle::with_template("{bar:30} {pos}/{len} images, {elapsed}")
                    .expect("a valid template"),
            );
            bar.enable_steady_tick(Duration::from_millis(500));
            bar
        });
        Progress {
            multi,
            images: bar,
            batch: images > 1,
        }
    }

    /// Whether this run is a batch (more than one image).
    pub(crate) fn batch(&self) -> bool {
        self.batch
    }

    /// Whether anything is drawn.
    pub(crate) fn is_hidden(&self) -> bool {
        self.multi.is_hidden()
    }

    /// Runs `f` (which prints) with the bars cleared from the screen meanwhile.
    pub(crate) fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        self.multi.suspend(f)
    }

    /// The display of one image's work.
    pub(crate) fn job(&self, name: &str) -> JobProgress<'_> {
        let bar = self.spinner(format!("{name}: reading"), None);
        JobProgress {
            progress: self,
            name: name.to_string(),
            bar,
            objects: Mutex::new(Vec::new()),
            runs: std::sync::atomic::AtomicUsize::new(0),
        }
    }

    /// A spinner line: after `after` if given, else above the images bar (or last).
    fn spinner(&self, msg: String, after: Option<&ProgressBar>) -> ProgressBar {
        let bar = match (after, &self.images) {
            (Some(a), _) => self.multi.insert_after(a, ProgressBar::new_spinner()),
            (None, Some(images)) => self.multi.insert_before(images, ProgressBar::new_spinner()),
            (None, None) => self.multi.add(ProgressBar::new_spinner()),
        };
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").expect("a valid template"),
        );
        bar.set_message(msg);
        bar.enable_steady_tick(Duration::from_millis(120));
        bar
    }

    /// One image finished (well or not).
    fn image_done(&self) {
        if let Some(b) = &self.images {
            b.inc(1);
        }
    }

    /// Removes every bar.
    pub(crate) fn finish(&self) {
        if let Some(b) = &self.images {
            b.finish_and_clear();
        }
        let _ = self.multi.clear();
    }
}

/// The lines of one image: its own, and one per object while objects are fitted.
pub(crate) struct JobProgress<'a> {
    progress: &'a Progress,
    name: String,
    bar: ProgressBar,
    objects: Mutex<Vec<ProgressBar>>,
    /// The pipeline's runs so far (each starts with `Event::Initialised`).
    runs: std::sync::atomic::AtomicUsize,
}

impl JobProgress<'_> {
    /// What the image's line says now.
    pub(crate) fn stage(&self, what: &str) {
        self.bar.set_message(format!("{}: {what}", self.name));
    }

    /// Shows a pipeline event.
    pub(crate) fn event(&self, event: &Event<'_>) {
        if self.progress.is_hidden() {
            return;
        }
        let Ok(mut objects) = self.objects.lock() else {
            return;
        };
        match *event {
            Event::Initialised { objects: n } => {
                // A size budget's next run (`--max-bytes`) starts over: its objects'
                // lines replace the last run's.
                for bar in objects.drain(..) {
                    bar.finish_and_clear();
                }
                let run = 1 + self.runs.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                match run {
                    1 => self.stage(&format!("fitting {n} object(s)")),
                    _ => self.stage(&format!("run {run}: fitting {n} object(s)")),
                }
                // Each object's line below the image's, in paint order.
                let mut last = self.bar.clone();
                for k in 0..n {
                    let bar = self
                        .progress
                        .spinner(format!("  object {}: starting", k + 1), Some(&last));
                    bar.disable_steady_tick();
                    last = bar.clone();
                    objects.push(bar);
                }
            }
            Event::Iteration { object, progress } => {
                if let Some(bar) = objects.get(object) {
                    let it = progress.iteration;
                    bar.set_message(format!(
                        "  object {}: level {} iteration {} energy {:.4e}",
                        object + 1,
                        progress.level,
                        it.iteration,
                        it.cost
                    ));
                    bar.tick();
                }
            }
            Event::Refined {
                object,
                step,
                points,
                psnr,
            } => {
                match objects.get(object) {
                    // A photo cut into regions refines the whole artwork after its fits.
                    Some(bar) if bar.is_finished() => self.stage(&format!(
                        "refinement run {step}, {points} points, PSNR {psnr:.2} dB"
                    )),
                    Some(bar) => {
                        bar.set_message(format!(
                            "  object {}: refinement step {step}, {points} points, PSNR {psnr:.2} dB",
                            object + 1
                        ));
                        bar.tick();
                    }
                    None => {}
                }
            }
            Event::Fitted { object } => {
                if let Some(bar) = objects.get(object) {
                    bar.finish_and_clear();
                }
            }
            _ => {}
        }
    }

    /// The image is done: its lines go.
    pub(crate) fn finish(self) {
        if let Ok(objects) = self.objects.lock() {
            for b in objects.iter() {
                b.finish_and_clear();
            }
        }
        self.bar.finish_and_clear();
        self.progress.image_done();
    }
}
