//! Camera frames: an image stream's frame references checked, and with
//! `embed_images` read and encoded, and the per-step track of chosen frames
//! that a dataset keeps for each image group.
//!
//! A frame is never interpolated: alignment picks one whole frame per step
//! (`align = "nearest"` or `"previous"`), and the dataset keeps its stamp and
//! its reference (a file path relative to the session, or `topic#index` in
//! a bag), or its encoded bytes. Decoding and encoding go through the
//! `image` crate: PNG and JPEG bytes are kept as they were recorded; any
//! other format (the dumper's PPM) is stored as PNG, which is lossless.

use std::io::Cursor;
use std::path::{Component, Path, PathBuf};

use image::ImageFormat;
use serde::Serialize;

use crate::error::{Error, Result};

/// One image group's frames along one sequence: per step, the chosen
/// frame's stamp and reference, and its encoded bytes when embedded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameTrack {
    /// The image group, the prefix of its columns.
    pub group: String,
    /// The chosen frame's stamp per step, unix ns (`group.stamp_ns`).
    pub stamp_ns: Vec<i64>,
    /// The chosen frame's reference per step (`group.frame`).
    pub frame: Vec<String>,
    /// The chosen frame's encoded bytes per step (`group.image`), PNG or
    /// JPEG, when the dataset embeds its images.
    pub image: Option<Vec<Vec<u8>>>,
}

/// Height, width and channels of a stream's frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct FrameShape {
    /// Rows, pixels.
    pub height: u32,
    /// Columns, pixels.
    pub width: u32,
    /// Values per pixel: 1 (grey), 3 (RGB) or 4 (RGBA).
    pub channels: u8,
}

/// An image stream read from a recording, with its frames checked.
#[derive(Debug, Clone, Default)]
pub struct FrameStream {
    /// Sample stamps, unix ns, increasing.
    pub stamp_ns: Vec<i64>,
    /// Each frame's reference (path relative to the session, or `topic#index`).
    pub refs: Vec<String>,
    /// Each frame's encoded bytes, when embedding.
    pub encoded: Option<Vec<Vec<u8>>>,
    /// The frames' shape (every frame of a stream has the same).
    pub shape: Option<FrameShape>,
    /// Frames skipped under setting `lenient`: `(reference, why)`.
    pub skipped: Vec<(String, String)>,
    /// Bytes of the frames as recorded (files or messages), for throughput.
    pub raw_bytes: u64,
    /// Sample indices kept, into the stream as recorded (for its `seq`).
    pub kept: Vec<usize>,
    /// Each kept frame's cell means ([`cell_means`]), when asked for.
    pub features: Option<Vec<Vec<f64>>>,
}

impl FrameStream {
    /// The track of the frames chosen at the steps (`chosen[k]`: index of
    /// the frame picked at step k).
    /// The feature values of the frames `chosen`, frame after frame (empty
    /// when the stream has none).
    pub fn features_at(&self, chosen: &[usize]) -> Vec<f64> {
        self.features
            .as_ref()
            .map(|f| chosen.iter().flat_map(|&i| f[i].iter().copied()).collect())
            .unwrap_or_default()
    }

    /// The track of the frames `chosen` (indices into this stream), one per step.
    pub fn track(&self, group: &str, chosen: &[usize]) -> FrameTrack {
        FrameTrack {
            group: group.to_owned(),
            stamp_ns: chosen.iter().map(|&i| self.stamp_ns[i]).collect(),
            frame: chosen.iter().map(|&i| self.refs[i].clone()).collect(),
            image: self
                .encoded
                .as_ref()
                .map(|e| chosen.iter().map(|&i| e[i].clone()).collect()),
        }
    }
}

/// What a frame is as stored: where it is, and for errors, where it was named.
pub struct FrameSource<'a> {
    /// The reference kept in the dataset.
    pub reference: String,
    /// Where the frame was named (`data.log line 12`, `topic /cam message 3`).
    pub named_at: String,
    /// Its bytes or its file.
    pub data: FrameData<'a>,
}

/// A frame's bytes: in a file (yarp), or in a message (ROS).
pub enum FrameData<'a> {
    /// A file on disk.
    File(PathBuf),
    /// Encoded bytes (a `CompressedImage`'s data).
    Encoded(&'a [u8]),
    /// Raw pixels (a `sensor_msgs/Image`), already decoded.
    Raw(image::DynamicImage),
    /// A frame already found unusable, and why (skipped under `lenient`).
    Invalid(String),
}

/// Checks the frames of one stream and, with `embed`, reads and encodes
/// them. A frame that is missing or does not decode, or whose size differs
/// from the stream's first frame, is an error naming it, or with `lenient` a
/// skip recorded in [`FrameStream::skipped`].
///
/// With `grid`, every kept frame is also decoded and reduced to its
/// [`cell_means`], the values of an image group's feature channels.
pub fn check_frames<'a>(
    stamp_ns: &[i64],
    sources: impl Iterator<Item = FrameSource<'a>>,
    embed: bool,
    lenient: bool,
    grid: Option<usize>,
) -> Result<FrameStream> {
    let mut out = FrameStream {
        encoded: embed.then(Vec::new),
        features: grid.map(|_| Vec::new()),
        ..FrameStream::default()
    };
    for (index, (source, &stamp)) in sources.zip(stamp_ns).enumerate() {
        match frame(&source, embed) {
            Ok((shape, encoded, raw_bytes)) => {
                if let Some(first) = out.shape
                    && first != shape
                {
                    let problem = format!(
                        "it is {}x{}x{} but the stream's frames are {}x{}x{} (height x width x channels)",
                        shape.height,
                        shape.width,
                        shape.channels,
                        first.height,
                        first.width,
                        first.channels
                    );
                    skip_or_fail(&mut out, &source, problem, lenient)?;
                    continue;
                }
                let features = match grid {
                    Some(n) => match decoded(&source) {
                        Ok(img) => Some(cell_means(&img, n)),
                        Err(problem) => {
                            skip_or_fail(&mut out, &source, problem, lenient)?;
                            continue;
                        }
                    },
                    None => None,
                };
                if let (Some(all), Some(one)) = (out.features.as_mut(), features) {
                    all.push(one);
                }
                out.shape = Some(shape);
                out.raw_bytes += raw_bytes;
                out.stamp_ns.push(stamp);
                out.refs.push(source.reference);
                out.kept.push(index);
                if let (Some(all), Some(one)) = (out.encoded.as_mut(), encoded) {
                    all.push(one);
                }
            }
            Err(problem) => skip_or_fail(&mut out, &source, problem, lenient)?,
        }
    }
    Ok(out)
}

fn skip_or_fail(
    out: &mut FrameStream,
    source: &FrameSource<'_>,
    problem: String,
    lenient: bool,
) -> Result<()> {
    if !lenient {
        return Err(Error::Frame {
            frame: match &source.data {
                FrameData::File(path) => path.display().to_string(),
                _ => source.reference.clone(),
            },
            named_at: source.named_at.clone(),
            problem,
        });
    }
    out.skipped.push((source.reference.clone(), problem));
    Ok(())
}

/// One frame's shape, its encoded bytes when `embed`, and its size as stored.
fn frame(
    source: &FrameSource<'_>,
    embed: bool,
) -> std::result::Result<(FrameShape, Option<Vec<u8>>, u64), String> {
    match &source.data {
        FrameData::File(path) if !embed => {
            // One open: the size, the first bytes (for a PPM's size check),
            // then the decoder reads the header from the start again.
            use std::io::{Read, Seek};
            let cannot = |e: std::io::Error| format!("cannot read it: {e}");
            let mut file = std::fs::File::open(path).map_err(cannot)?;
            let size = file.metadata().map_err(cannot)?.len();
            let mut head = [0u8; 512];
            let n = file.read(&mut head).map_err(cannot)?;
            file.rewind().map_err(cannot)?;
            let reader = image::io::Reader::new(std::io::BufReader::new(file))
                .with_guessed_format()
                .map_err(cannot)?;
            let pnm = reader.format() == Some(ImageFormat::Pnm);
            let shape = header_shape(reader).map_err(|e| format!("it does not decode: {e}"))?;
            // A PPM/PGM's size follows from its header: one cut off mid-write
            // (a dumper killed while saving) is found without reading the pixels.
            if pnm {
                check_pnm_size(&head[..n], size)?;
            }
            Ok((shape, None, size))
        }
        FrameData::File(path) => {
            let bytes = std::fs::read(path).map_err(|e| format!("cannot read it: {e}"))?;
            let size = bytes.len() as u64;
            let (shape, encoded) = encode(&bytes)?;
            Ok((shape, Some(encoded), size))
        }
        FrameData::Encoded(bytes) => {
            let size = bytes.len() as u64;
            if embed {
                let (shape, encoded) = encode(bytes)?;
                Ok((shape, Some(encoded), size))
            } else {
                let reader = image::io::Reader::new(Cursor::new(*bytes))
                    .with_guessed_format()
                    .map_err(|e| format!("cannot read it: {e}"))?;
                let shape = header_shape(reader).map_err(|e| format!("it does not decode: {e}"))?;
                Ok((shape, None, size))
            }
        }
        FrameData::Invalid(problem) => Err(problem.clone()),
        FrameData::Raw(img) => {
            let shape = shape_of(img);
            let size = img.as_bytes().len() as u64;
            let encoded = embed.then(|| png(img)).transpose()?;
            Ok((shape, encoded, size))
        }
    }
}

/// A frame's pixels, decoded (for its feature channels).
fn decoded(source: &FrameSource<'_>) -> std::result::Result<image::DynamicImage, String> {
    match &source.data {
        FrameData::File(path) => {
            let bytes = std::fs::read(path).map_err(|e| format!("cannot read it: {e}"))?;
            decode(&bytes)
        }
        FrameData::Encoded(bytes) => decode(bytes),
        FrameData::Raw(img) => Ok(img.clone()),
        FrameData::Invalid(problem) => Err(problem.clone()),
    }
}

/// The names of an image group's feature channels for a `grid x grid`
/// split of each frame: `r`, `g`, `b` for the whole frame, else `r_0_0`,
/// `g_0_0`, `b_0_0`, `r_0_1`, ... cell by cell, row by row.
pub fn feature_names(grid: usize) -> Vec<String> {
    if grid <= 1 {
        return ["r", "g", "b"].iter().map(|c| (*c).to_owned()).collect();
    }
    let mut names = Vec::with_capacity(grid * grid * 3);
    for i in 0..grid {
        for j in 0..grid {
            for c in ["r", "g", "b"] {
                names.push(format!("{c}_{i}_{j}"));
            }
        }
    }
    names
}

/// The mean red, green and blue (0 to 1) of each cell of a `grid x grid`
/// split of `img` (gray frames give r = g = b), in [`feature_names`] order.
/// Cell `i, j` holds rows `i h / grid .. (i + 1) h / grid`, and likewise
/// columns.
pub fn cell_means(img: &image::DynamicImage, grid: usize) -> Vec<f64> {
    let rgb = img.to_rgb8();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let n = grid.max(1);
    let mut out = Vec::with_capacity(n * n * 3);
    for i in 0..n {
        for j in 0..n {
            let (r0, r1) = (i * h / n, ((i + 1) * h / n).max(i * h / n + 1).min(h));
            let (c0, c1) = (j * w / n, ((j + 1) * w / n).max(j * w / n + 1).min(w));
            let mut sum = [0u64; 3];
            let mut count = 0u64;
            for y in r0..r1 {
                for x in c0..c1 {
                    let p = rgb.get_pixel(x as u32, y as u32).0;
                    for k in 0..3 {
                        sum[k] += u64::from(p[k]);
                    }
                    count += 1;
                }
            }
            let count = count.max(1) as f64 * 255.0;
            out.extend(sum.iter().map(|s| *s as f64 / count));
        }
    }
    out
}

/// Fails when a binary PPM/PGM file (`P5`, `P6`) of `size` bytes, starting
/// with `head`, is shorter than its header says: `width x height x channels`
/// samples of 1 byte (maxval < 256) or 2.
fn check_pnm_size(head: &[u8], size: u64) -> std::result::Result<(), String> {
    let Some((header, samples, bytes_per)) = pnm_layout(head) else {
        return Ok(()); // Not P5/P6 with a plain header: the decoder has judged it.
    };
    let want = header as u64 + samples * bytes_per;
    if size < want {
        return Err(format!(
            "it is cut off: {size} bytes, where its header promises {want} (a write that did not finish)"
        ));
    }
    Ok(())
}

/// Header length, samples and bytes per sample of a binary PPM/PGM's
/// start, or `None` if it is not one (comments are not handled: the dumper
/// writes none).
fn pnm_layout(bytes: &[u8]) -> Option<(usize, u64, u64)> {
    let channels = match bytes.get(..2)? {
        b"P6" => 3,
        b"P5" => 1,
        _ => return None,
    };
    let mut at = 2;
    let mut fields = [0u64; 3];
    for field in &mut fields {
        while bytes.get(at)?.is_ascii_whitespace() {
            at += 1;
        }
        let start = at;
        while bytes.get(at)?.is_ascii_digit() {
            at += 1;
        }
        *field = std::str::from_utf8(&bytes[start..at]).ok()?.parse().ok()?;
    }
    // One whitespace byte ends the header.
    bytes.get(at)?.is_ascii_whitespace().then_some(())?;
    let [w, h, maxval] = fields;
    let bytes_per = if maxval < 256 { 1 } else { 2 };
    Some((at + 1, w.checked_mul(h)?.checked_mul(channels)?, bytes_per))
}

/// The shape from the header alone: dimensions, and the channel count of
/// the decoder's colour type (no pixel is decoded).
fn header_shape<R: std::io::BufRead + std::io::Seek>(
    reader: image::io::Reader<R>,
) -> image::ImageResult<FrameShape> {
    let format = reader.format();
    let inner = reader.into_inner();
    match format {
        Some(ImageFormat::Png) => Ok(decoder_shape(&image::codecs::png::PngDecoder::new(inner)?)),
        Some(ImageFormat::Jpeg) => Ok(decoder_shape(&image::codecs::jpeg::JpegDecoder::new(
            inner,
        )?)),
        Some(ImageFormat::Pnm) => Ok(decoder_shape(&image::codecs::pnm::PnmDecoder::new(inner)?)),
        Some(ImageFormat::Bmp) => Ok(decoder_shape(&image::codecs::bmp::BmpDecoder::new(inner)?)),
        _ => Err(image::ImageError::Unsupported(
            image::error::UnsupportedError::from_format_and_kind(
                image::error::ImageFormatHint::Unknown,
                image::error::UnsupportedErrorKind::Format(image::error::ImageFormatHint::Unknown),
            ),
        )),
    }
}

/// A decoder's dimensions and colour type, as a shape.
fn decoder_shape<'a>(d: &impl image::ImageDecoder<'a>) -> FrameShape {
    let (width, height) = d.dimensions();
    FrameShape {
        height,
        width,
        channels: d.color_type().channel_count(),
    }
}

fn shape_of(img: &image::DynamicImage) -> FrameShape {
    FrameShape {
        height: img.height(),
        width: img.width(),
        channels: img.color().channel_count(),
    }
}

/// Decodes `bytes` fully (so a frame that does not decode is found), and
/// gives the bytes to store: PNG and JPEG as they are, others as PNG.
fn encode(bytes: &[u8]) -> std::result::Result<(FrameShape, Vec<u8>), String> {
    let format = image::guess_format(bytes).map_err(|e| format!("it does not decode: {e}"))?;
    let img = image::load_from_memory_with_format(bytes, format)
        .map_err(|e| format!("it does not decode: {e}"))?;
    let shape = shape_of(&img);
    match format {
        ImageFormat::Png | ImageFormat::Jpeg => Ok((shape, bytes.to_vec())),
        _ => Ok((shape, png(&img)?)),
    }
}

fn png(img: &image::DynamicImage) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::new();
    img.write_to(&mut Cursor::new(&mut out), ImageFormat::Png)
        .map_err(|e| format!("cannot encode it as PNG: {e}"))?;
    Ok(out)
}

/// A frame file named in a port's data.log, joined to its folder: refused
/// when the name leaves the folder (an absolute path, or a `..` part).
pub fn frame_file(port_dir: &Path, name: &str) -> std::result::Result<PathBuf, String> {
    let rel = Path::new(name);
    let inside = !name.is_empty()
        && rel
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if !inside {
        return Err(format!(
            "frame `{name}` leaves its port folder: a frame must be a file inside {}",
            port_dir.display()
        ));
    }
    Ok(port_dir.join(rel))
}

/// Decodes stored frame bytes (a dataset's `group.image` cell) to pixels.
pub fn decode(bytes: &[u8]) -> std::result::Result<image::DynamicImage, String> {
    image::load_from_memory(bytes).map_err(|e| format!("does not decode: {e}"))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn cell_means_split_a_frame_into_its_grid() {
        // 4 x 2 pixels: the left half red, the right half blue.
        let img = image::RgbImage::from_fn(4, 2, |x, _| {
            if x < 2 {
                image::Rgb([255, 0, 0])
            } else {
                image::Rgb([0, 0, 255])
            }
        });
        let img = image::DynamicImage::ImageRgb8(img);
        assert_eq!(cell_means(&img, 1), [0.5, 0.0, 0.5]);
        let cells = cell_means(&img, 2);
        assert_eq!(cells.len(), feature_names(2).len());
        // Row 0: red, blue; row 1: red, blue.
        assert_eq!(
            cells,
            [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        );
        assert_eq!(feature_names(2)[..4], ["r_0_0", "g_0_0", "b_0_0", "r_0_1"]);
        // A grid finer than the frame still gives every cell a pixel.
        assert_eq!(cell_means(&img, 8).len(), 8 * 8 * 3);
    }

    #[test]
    fn frame_names_stay_in_their_folder() {
        let dir = Path::new("/s/cam/left");
        assert_eq!(
            frame_file(dir, "00000001.ppm").unwrap(),
            dir.join("00000001.ppm")
        );
        assert!(frame_file(dir, "sub/00000001.ppm").is_ok());
        for bad in ["../x.ppm", "/etc/passwd", "a/../../b.ppm", ""] {
            let err = frame_file(dir, bad).unwrap_err();
            assert!(err.contains("leaves its port folder"), "{bad}: {err}");
        }
    }

    #[test]
    fn a_pnm_header_gives_the_file_size() {
        assert_eq!(pnm_layout(b"P6\n320 240\n255\n..."), Some((15, 230_400, 1)));
        assert_eq!(pnm_layout(b"P5 2 3 65535 "), Some((13, 6, 2)));
        assert_eq!(pnm_layout(b"P6\n320"), None);
        assert_eq!(pnm_layout(b"\x89PNG"), None);
    }

    #[test]
    fn ppm_is_stored_as_png_with_the_same_pixels() {
        let mut ppm = b"P6\n2 1\n255\n".to_vec();
        ppm.extend_from_slice(&[1, 2, 3, 250, 251, 252]);
        let (shape, png) = encode(&ppm).unwrap();
        assert_eq!((shape.height, shape.width, shape.channels), (1, 2, 3));
        assert_eq!(image::guess_format(&png).unwrap(), ImageFormat::Png);
        assert_eq!(decode(&png).unwrap().to_rgb8().into_raw(), ppm[11..]);
        let header = image::io::Reader::new(Cursor::new(&ppm[..]))
            .with_guessed_format()
            .unwrap();
        assert_eq!(header_shape(header).unwrap(), shape);
    }
}

/// A raw `sensor_msgs/Image` as pixels: `rgb8`, `bgr8`, `rgba8`, `bgra8`
/// and `mono8` (rows `step` bytes apart); other encodings are refused.
pub fn raw_pixels(
    raw: &mtdata_ingest::ros::RawImage,
    data: &[u8],
) -> std::result::Result<image::DynamicImage, String> {
    let channels = match raw.encoding.as_str() {
        "rgb8" | "bgr8" => 3,
        "rgba8" | "bgra8" => 4,
        "mono8" | "8UC1" => 1,
        other => {
            return Err(format!(
                "image encoding `{other}` is not supported (rgb8, bgr8, rgba8, bgra8, mono8 are)"
            ));
        }
    };
    let (w, h) = (raw.width as usize, raw.height as usize);
    let row = w * channels;
    let step = raw.step as usize;
    if step < row || data.len() < step * h.saturating_sub(1) + row {
        return Err(format!(
            "a {}x{} {} image needs {} bytes in rows of at least {row}, but it has {} bytes and step {step}",
            raw.width,
            raw.height,
            raw.encoding,
            step * h.saturating_sub(1) + row,
            data.len()
        ));
    }
    let mut pixels = Vec::with_capacity(row * h);
    for r in 0..h {
        pixels.extend_from_slice(&data[r * step..r * step + row]);
    }
    if raw.encoding.starts_with("bgr") {
        pixels.chunks_exact_mut(channels).for_each(|p| p.swap(0, 2));
    }
    let too_big = || format!("a {}x{} image is too large", raw.width, raw.height);
    Ok(match channels {
        3 => image::DynamicImage::ImageRgb8(
            image::RgbImage::from_raw(raw.width, raw.height, pixels).ok_or_else(too_big)?,
        ),
        4 => image::DynamicImage::ImageRgba8(
            image::RgbaImage::from_raw(raw.width, raw.height, pixels).ok_or_else(too_big)?,
        ),
        _ => image::DynamicImage::ImageLuma8(
            image::GrayImage::from_raw(raw.width, raw.height, pixels).ok_or_else(too_big)?,
        ),
    })
}
