//! Animated GIFs of episodes: one fixed palette for every frame, and each frame only the
//! pixels that changed since the one before it.

use std::io::Write;

use sacnav_sim::home::Canvas;

/// Levels of each channel in the colour cube of the palette.
const CUBE: usize = 6;
/// Grey levels after the cube.
const GREYS: usize = 39;
/// The palette index that stands for "as the frame before".
const TRANSPARENT: u8 = 255;

/// Why a GIF could not be written.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeGifError {
    /// The frame is larger than a GIF holds, or not the size of the first.
    #[error("a frame of {got:?} pixels in a GIF of {want:?}")]
    Size {
        /// The GIF's size.
        want: (usize, usize),
        /// The frame's.
        got: (usize, usize),
    },
    /// The encoder or the file failed.
    #[error(transparent)]
    Encode(#[from] gif::EncodingError),
}

/// An animated GIF being written: [`EpisodeGif::push`] each frame, then [`EpisodeGif::finish`].
pub struct EpisodeGif<W: Write> {
    encoder: gif::Encoder<W>,
    size: (usize, usize),
    previous: Option<Vec<u8>>,
}

impl<W: Write> std::fmt::Debug for EpisodeGif<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EpisodeGif")
            .field("size", &self.size)
            .field("frames_started", &self.previous.is_some())
            .finish()
    }
}

impl<W: Write> EpisodeGif<W> {
    /// A GIF of `width` × `height` frames written to `out`, looping for ever.
    pub fn new(out: W, width: usize, height: usize) -> Result<Self, EpisodeGifError> {
        let (Ok(w), Ok(h)) = (u16::try_from(width), u16::try_from(height)) else {
            return Err(EpisodeGifError::Size {
                want: (usize::from(u16::MAX), usize::from(u16::MAX)),
                got: (width, height),
            });
        };
        let mut encoder = gif::Encoder::new(out, w, h, &palette())?;
        encoder.set_repeat(gif::Repeat::Infinite)?;
        Ok(Self {
            encoder,
            size: (width, height),
            previous: None,
        })
    }

    /// Adds `frame`, shown for `delay_cs` hundredths of a second: the box around the pixels
    /// that changed, those that did not left transparent.
    pub fn push(&mut self, frame: &Canvas, delay_cs: u16) -> Result<(), EpisodeGifError> {
        let got = (frame.width(), frame.height());
        if got != self.size {
            return Err(EpisodeGifError::Size {
                want: self.size,
                got,
            });
        }
        let (w, h) = self.size;
        let indices: Vec<u8> = frame.rgb().chunks_exact(3).map(nearest).collect();
        let (left, top, right, bottom) = match &self.previous {
            None => (0, 0, w, h),
            Some(prev) => changed_box(prev, &indices, w, h).unwrap_or((0, 0, 1, 1)),
        };
        let mut buffer = Vec::with_capacity((right - left) * (bottom - top));
        for y in top..bottom {
            for x in left..right {
                let i = y * w + x;
                let same = self.previous.as_ref().is_some_and(|p| p[i] == indices[i]);
                buffer.push(if same { TRANSPARENT } else { indices[i] });
            }
        }
        // The box is inside the frame, whose sides fit u16 (checked in `new`).
        let gif_frame = gif::Frame {
            delay: delay_cs,
            dispose: gif::DisposalMethod::Keep,
            transparent: self.previous.as_ref().map(|_| TRANSPARENT),
            left: left as u16,
            top: top as u16,
            width: (right - left) as u16,
            height: (bottom - top) as u16,
            buffer: buffer.into(),
            ..gif::Frame::default()
        };
        self.encoder.write_frame(&gif_frame)?;
        self.previous = Some(indices);
        Ok(())
    }

    /// Ends the file and gives the writer back.
    pub fn finish(self) -> Result<W, EpisodeGifError> {
        Ok(self.encoder.into_inner()?)
    }
}

/// The palette: a 6 × 6 × 6 colour cube, 39 greys, and black for the transparent index.
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..CUBE {
        for g in 0..CUBE {
            for b in 0..CUBE {
                p.extend([r, g, b].map(|v| (v * 255 / (CUBE - 1)) as u8));
            }
        }
    }
    for k in 0..GREYS {
        p.extend([(k * 255 / (GREYS - 1)) as u8; 3]);
    }
    p.extend([0; 3]);
    p
}

/// The palette index nearest to an RGB pixel: a grey when the channels are equal, else the
/// nearest corner of the cube.
fn nearest(px: &[u8]) -> u8 {
    let level = |v: u8, levels: usize| (usize::from(v) * (levels - 1) + 127) / 255;
    if px[0] == px[1] && px[1] == px[2] {
        return (CUBE * CUBE * CUBE + level(px[0], GREYS)) as u8;
    }
    let [r, g, b] = [px[0], px[1], px[2]].map(|v| level(v, CUBE));
    (r * CUBE * CUBE + g * CUBE + b) as u8
}

/// The smallest box (left, top, right, bottom; right and bottom excluded) holding every pixel
/// that differs; `None` when none does.
fn changed_box(a: &[u8], b: &[u8], w: usize, h: usize) -> Option<(usize, usize, usize, usize)> {
    let (mut l, mut t, mut r, mut bt) = (w, h, 0, 0);
    for y in 0..h {
        let row = y * w..(y + 1) * w;
        let (ra, rb) = (&a[row.clone()], &b[row]);
        if ra == rb {
            continue;
        }
        let first = ra.iter().zip(rb).position(|(x, y)| x != y).unwrap_or(0);
        let last = ra.iter().zip(rb).rposition(|(x, y)| x != y).unwrap_or(0);
        l = l.min(first);
        r = r.max(last + 1);
        t = t.min(y);
        bt = y + 1;
    }
    (r > l).then_some((l, t, r, bt))
}
