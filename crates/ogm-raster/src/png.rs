//! PNG encoding, the project's one: whole 8-bit images ([`encode_png_u8`]) and images
//! streamed row by row ([`PngRows`]) for outputs too large to hold.

use std::io::Write;
use std::sync::{Arc, Mutex};

use crate::RasterError;

/// The PNG colour type of 1, 3 or 4 channels.
fn color_type(channels: usize) -> Result<png::ColorType, RasterError> {
    match channels {
        1 => Ok(png::ColorType::Grayscale),
        3 => Ok(png::ColorType::Rgb),
        4 => Ok(png::ColorType::Rgba),
        n => Err(RasterError::Channels {
            expected: "1, 3 or 4 channels",
            found: n,
        }),
    }
}

fn size(width: usize, height: usize) -> Result<(u32, u32), RasterError> {
    match (u32::try_from(width), u32::try_from(height)) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 => Ok((w, h)),
        _ => Err(RasterError::Size(format!(
            "a PNG cannot be {width}x{height} pixels"
        ))),
    }
}

/// How hard a PNG is compressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PngCompression {
    /// The `png` crate's balanced DEFLATE (the default): smaller files.
    #[default]
    Balanced,
    /// Its fast DEFLATE (`fdeflate`): measured on a 600×400 RGBA render of a fitted
    /// artwork, 3 ms instead of 82 ms for a file 20 % larger (298 against 248 KB); for
    /// previews written at the end of a run.
    Fast,
}

fn encoder<W: Write>(
    out: W,
    width: usize,
    height: usize,
    channels: usize,
    compression: PngCompression,
) -> Result<png::Encoder<'static, W>, RasterError> {
    let (w, h) = size(width, height)?;
    let mut e = png::Encoder::new(out, w, h);
    e.set_color(color_type(channels)?);
    e.set_depth(png::BitDepth::Eight);
    e.set_compression(match compression {
        PngCompression::Balanced => png::Compression::Balanced,
        PngCompression::Fast => png::Compression::Fast,
    });
    e.set_filter(png::Filter::Adaptive);
    Ok(e)
}

fn encode_error(e: png::EncodingError) -> RasterError {
    RasterError::Encode { source: e }
}

/// Encodes 8-bit samples (`width × height × channels`, row-major; 1, 3 or 4 channels) as
/// a PNG.
///
/// # Errors
/// [`RasterError::Channels`], [`RasterError::Size`] for a size PNG cannot hold or data of
/// the wrong length, [`RasterError::Encode`].
pub fn encode_png_u8(
    width: usize,
    height: usize,
    channels: usize,
    data: &[u8],
) -> Result<Vec<u8>, RasterError> {
    encode_png_u8_with(width, height, channels, data, PngCompression::Balanced)
}

/// [`encode_png_u8`] at the given compression.
///
/// # Errors
/// As [`encode_png_u8`].
pub fn encode_png_u8_with(
    width: usize,
    height: usize,
    channels: usize,
    data: &[u8],
    compression: PngCompression,
) -> Result<Vec<u8>, RasterError> {
    if data.len() != width * height * channels {
        return Err(RasterError::Size(format!(
            "{} samples for a {width}x{height} image of {channels} channels",
            data.len()
        )));
    }
    let mut out = Vec::new();
    let mut w = encoder(&mut out, width, height, channels, compression)?
        .write_header()
        .map_err(encode_error)?;
    w.write_image_data(data).map_err(encode_error)?;
    w.finish().map_err(encode_error)?;
    Ok(out)
}

/// A PNG written row by row: memory stays a few rows whatever the image's size.
pub struct PngRows<W: Write + 'static> {
    stream: png::StreamWriter<'static, Latched<W>>,
    /// The first error of the writer, kept past the encoder that owns it.
    error: Arc<Mutex<Option<std::io::Error>>>,
    row_len: usize,
    rows_left: usize,
}

/// The output of a [`PngRows`], keeping its first error: the `png` crate writes the last
/// image chunk and the IEND chunk as its writers are dropped, and drops their errors, so a
/// disk that fills in the last few kilobytes would go unnoticed. The writer given is
/// flushed (and any error kept) when this is dropped, last.
struct Latched<W: Write> {
    inner: W,
    error: Arc<Mutex<Option<std::io::Error>>>,
}

impl<W: Write> Latched<W> {
    fn keep<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        // An interrupted write is retried by the encoder (`write_all`), not a failure.
        let failed = r.as_ref().err();
        if let Some(e) = failed.filter(|e| e.kind() != std::io::ErrorKind::Interrupted) {
            let mut first = self.error.lock().unwrap_or_else(|p| p.into_inner());
            if first.is_none() {
                *first = Some(std::io::Error::new(e.kind(), e.to_string()));
            }
        }
        r
    }
}

impl<W: Write> Write for Latched<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.inner.write(buf);
        self.keep(r)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl<W: Write> Drop for Latched<W> {
    fn drop(&mut self) {
        let r = self.inner.flush();
        let _ = self.keep(r);
    }
}

impl<W: Write + 'static> PngRows<W> {
    /// Starts a `width × height` 8-bit PNG of `channels` (1, 3 or 4) channels on `out`.
    ///
    /// # Errors
    /// As [`encode_png_u8`].
    pub fn new(out: W, width: usize, height: usize, channels: usize) -> Result<Self, RasterError> {
        let error = Arc::new(Mutex::new(None));
        let out = Latched {
            inner: out,
            error: Arc::clone(&error),
        };
        let stream = encoder(out, width, height, channels, PngCompression::Balanced)?
            .write_header()
            .map_err(encode_error)?
            .into_stream_writer()
            .map_err(encode_error)?;
        Ok(Self {
            stream,
            error,
            row_len: width * channels,
            rows_left: height,
        })
    }

    /// Writes whole rows of 8-bit samples.
    ///
    /// # Errors
    /// [`RasterError::Size`] for partial rows or more rows than the image has;
    /// [`RasterError::Encode`] if the writer fails.
    pub fn write_rows(&mut self, rows: &[u8]) -> Result<(), RasterError> {
        let n = rows.len() / self.row_len;
        if rows.len() % self.row_len != 0 || n > self.rows_left {
            return Err(RasterError::Size(format!(
                "{} samples are not whole rows of {} within the {} rows left",
                rows.len(),
                self.row_len,
                self.rows_left
            )));
        }
        self.stream
            .write_all(rows)
            .map_err(|e| encode_error(e.into()))?;
        self.rows_left -= n;
        Ok(())
    }

    /// Ends the PNG: the last chunks written and the writer flushed.
    ///
    /// # Errors
    /// [`RasterError::Size`] if rows are missing; [`RasterError::Encode`], also for an
    /// error of the writer in the last chunks.
    pub fn finish(self) -> Result<(), RasterError> {
        if self.rows_left > 0 {
            return Err(RasterError::Size(format!(
                "the PNG ended {} rows short",
                self.rows_left
            )));
        }
        let error = self.error;
        // Consumes the encoder, its writers and the `Latched` output, in that order.
        self.stream.finish().map_err(encode_error)?;
        let first = error.lock().unwrap_or_else(|p| p.into_inner()).take();
        match first {
            Some(e) => Err(encode_error(png::EncodingError::IoError(e))),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::rc::Rc;

    use super::*;

    /// A writer whose bytes can be read after the encoder that owns it is gone.
    #[derive(Clone, Default)]
    struct Shared(Rc<RefCell<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.borrow_mut().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// A writer that takes `room` bytes, then fails as a full disk does.
    struct Full {
        room: usize,
        buffered: Vec<u8>,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.room == 0 {
                return Err(std::io::Error::other("no space left"));
            }
            let n = buf.len().min(self.room);
            self.room -= n;
            self.buffered.extend_from_slice(&buf[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_writer_failing_in_the_last_chunks_fails_the_png() {
        // The whole PNG's length, then room for all but its last few bytes (the IEND
        // chunk, written as the encoder is dropped), and for all but its last kilobyte.
        let (w, h) = (64, 48);
        let data: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let whole = {
            let out = Shared::default();
            let mut png = PngRows::new(out.clone(), w, h, 3).unwrap();
            png.write_rows(&data).unwrap();
            png.finish().unwrap();
            let n = out.0.borrow().len();
            n
        };
        for short in [1, 12, 1024.min(whole - 100)] {
            let full = Full {
                room: whole - short,
                buffered: Vec::new(),
            };
            let mut png = PngRows::new(std::io::BufWriter::new(full), w, h, 3).unwrap();
            let written = png.write_rows(&data);
            let finished = written.and_then(|()| png.finish());
            assert!(finished.is_err(), "{short} bytes short: no error");
        }
    }

    /// A writer interrupted (a signal) on every other write, as a retry would see.
    struct Interrupted {
        odd: bool,
    }

    impl Write for Interrupted {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.odd = !self.odd;
            match self.odd {
                true => Err(std::io::ErrorKind::Interrupted.into()),
                false => Ok(buf.len()),
            }
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn an_interrupted_write_is_retried_not_a_failure() {
        let data = vec![90u8; 16 * 8 * 3];
        let mut png = PngRows::new(Interrupted { odd: false }, 16, 8, 3).unwrap();
        png.write_rows(&data).unwrap();
        png.finish().unwrap();
    }

    #[test]
    fn streamed_rows_decode_to_the_same_pixels() {
        let (w, h) = (37, 23);
        let data: Vec<u8> = (0..w * h * 4).map(|i| (i * 7 % 251) as u8).collect();
        let whole = encode_png_u8(w, h, 4, &data).unwrap();
        let buffer = Shared::default();
        let mut rows = PngRows::new(buffer.clone(), w, h, 4).unwrap();
        for chunk in data.chunks(w * 4 * 5) {
            rows.write_rows(chunk).unwrap();
        }
        rows.finish().unwrap();
        let streamed = buffer.0.borrow().clone();
        for bytes in [&whole, &streamed] {
            let back = image::load_from_memory(bytes).unwrap().to_rgba8();
            assert_eq!(back.into_raw(), data);
        }
    }

    #[test]
    fn short_and_ragged_streams_are_errors() {
        let mut rows = PngRows::new(Shared::default(), 4, 3, 3).unwrap();
        assert!(rows.write_rows(&[0; 5]).is_err(), "a partial row");
        rows.write_rows(&[0; 12]).unwrap();
        assert!(rows.finish().is_err(), "two rows missing");
        assert!(encode_png_u8(4, 3, 2, &[0; 24]).is_err(), "two channels");
    }
}
