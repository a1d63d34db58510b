//! Episode GIFs: frames read back by the `gif` decoder as they were drawn.

use sacnav_eval::{EpisodeGif, EpisodeGifError};
use sacnav_sim::home::Canvas;

/// Decodes a GIF into its full frames as palette colours, each laid over the one before.
pub(crate) fn decode(bytes: &[u8]) -> Vec<(u16, Vec<u8>)> {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(bytes).unwrap();
    let (w, h) = (d.width() as usize, d.height() as usize);
    let mut screen = vec![0u8; w * h * 4];
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        for y in 0..f.height as usize {
            for x in 0..f.width as usize {
                let src = (y * f.width as usize + x) * 4;
                if f.buffer[src + 3] == 0 {
                    continue;
                }
                let dst = ((y + f.top as usize) * w + x + f.left as usize) * 4;
                screen[dst..dst + 4].copy_from_slice(&f.buffer[src..src + 4]);
            }
        }
        out.push((f.delay, screen.clone()));
    }
    out
}

#[test]
fn frames_read_back_as_drawn_in_palette_colours() {
    let colours = [[255, 0, 0], [0, 0, 255], [255, 255, 255], [127, 127, 127]];
    let mut frames = Vec::new();
    let mut c = Canvas::new(20, 10, [0; 3]);
    frames.push(c.clone());
    for (k, col) in colours.iter().enumerate() {
        c.fill(k as isize * 4, 2, k as isize * 4 + 2, 6, *col);
        frames.push(c.clone());
    }
    // A frame the same as the one before it is still a frame.
    frames.push(c.clone());
    let mut gif = EpisodeGif::new(Vec::new(), 20, 10).unwrap();
    for (i, f) in frames.iter().enumerate() {
        gif.push(f, 10 + i as u16).unwrap();
    }
    let bytes = gif.finish().unwrap();
    let decoded = decode(&bytes);
    assert_eq!(decoded.len(), frames.len());
    for (i, ((delay, rgba), want)) in decoded.iter().zip(&frames).enumerate() {
        assert_eq!(*delay, 10 + i as u16);
        let got: Vec<u8> = rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        assert_eq!(got, want.rgb(), "frame {i}");
    }
}

#[test]
fn unchanged_pixels_cost_nothing() {
    let mut c = Canvas::new(200, 200, [0, 0, 0]);
    let gif_of = |frames: &[&Canvas]| {
        let mut gif = EpisodeGif::new(Vec::new(), 200, 200).unwrap();
        for f in frames {
            gif.push(f, 10).unwrap();
        }
        gif.finish().unwrap().len()
    };
    let first = c.clone();
    let one = gif_of(&[&first]);
    c.put(100, 100, [255, 255, 255]);
    let two = gif_of(&[&first, &c]);
    assert!(
        two - one < 60,
        "a one-pixel change took {} bytes",
        two - one
    );
    assert_eq!(
        decode(&{
            let mut gif = EpisodeGif::new(Vec::new(), 200, 200).unwrap();
            gif.push(&first, 10).unwrap();
            gif.push(&c, 10).unwrap();
            gif.finish().unwrap()
        })[1]
            .1[(100 * 200 + 100) * 4..][..3],
        [255, 255, 255]
    );
}

#[test]
fn a_frame_of_another_size_is_refused() {
    let mut gif = EpisodeGif::new(Vec::new(), 8, 8).unwrap();
    let e = gif.push(&Canvas::new(9, 8, [0; 3]), 1).unwrap_err();
    assert!(
        matches!(e, EpisodeGifError::Size { got: (9, 8), .. }),
        "{e}"
    );
}

#[test]
fn colours_come_back_near_what_was_drawn() {
    // Any colour comes back within half a step of the palette's 6-level cube.
    let mut c = Canvas::new(6, 1, [0; 3]);
    let drawn = [
        [0, 0, 0],
        [255, 255, 255],
        [255, 0, 0],
        [51, 102, 153],
        [7, 7, 7],
        [200, 30, 90],
    ];
    for (x, px) in drawn.iter().enumerate() {
        c.put(x as isize, 0, *px);
    }
    let mut gif = EpisodeGif::new(Vec::new(), 6, 1).unwrap();
    gif.push(&c, 1).unwrap();
    let frames = decode(&gif.finish().unwrap());
    for (x, px) in drawn.iter().enumerate() {
        let got = &frames[0].1[x * 4..x * 4 + 3];
        for ch in 0..3 {
            let d = (i32::from(got[ch]) - i32::from(px[ch])).abs();
            assert!(d <= 26, "{px:?} came back as {got:?}");
        }
    }
}
