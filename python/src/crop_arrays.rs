//! `Crops`: a batch of crops in buffers of its own, which NumPy arrays view without copying;
//! `Replay.sample` fills it again in place.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use sacnav_shared::{CropBatch, FrameHeader, FrameLayout, LIDAR_RAYS, validate_frame};

use crate::array_view::array_over;

/// `B` crops of `T` consecutive steps, each modality one buffer of shape `B × T × …` (see
/// [`CropBatch`]), with where each crop came from.
#[pyclass(module = "sacnav._sacnav")]
#[derive(Debug)]
pub struct Crops {
    pub(crate) batch: CropBatch,
    pub(crate) layout: FrameLayout,
}

impl Crops {
    pub(crate) fn new(layout: &FrameLayout, batch: usize, crop_len: usize) -> Self {
        Self {
            batch: CropBatch::new(layout, batch, crop_len),
            layout: layout.clone(),
        }
    }
}

/// Offset in floats (or u32s) of a header field.
macro_rules! field_words {
    ($field:ident) => {
        std::mem::offset_of!(FrameHeader, $field) / 4
    };
}

#[pymethods]
impl Crops {
    /// Crops, B.
    #[getter]
    fn batch_size(&self) -> usize {
        self.batch.batch()
    }

    /// Steps per crop, T.
    #[getter]
    fn crop_len(&self) -> usize {
        self.batch.crop_len()
    }

    /// The arrays, views of this batch's own buffers (no copy; `torch.from_numpy` copies
    /// nothing either): the modalities the layout carries (`rgb` (B, T, H, W, 3) uint8,
    /// `depth` (B, T, H, W) float32, `mask` (B, T, H, W) uint8, `lidar` (B, T, 222, 3)
    /// float32, `state` (B, T, S) float32), `valid` (B, T) uint8 (1: a real step, 0:
    /// padding), and from each step's header `action` and `prev_action` (B, T, 2), `reward`,
    /// `geodesic` (B, T) float32, `pose` (B, T, 3) float32, `flags` (B, T) uint16 (the
    /// `FLAG_*` bits), `goal`, `step`, `collector_id` (B, T) uint32, `episode_id` (B, T)
    /// uint64. Header fields are strided views of the headers.
    fn arrays<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let owner = slf.as_any();
        let this = slf.borrow();
        let c = &this.batch;
        let (b, t) = (c.batch(), c.crop_len());
        let (w, h) = this.layout.image_size();
        let d = PyDict::new(py);
        // SAFETY (every view below): each buffer of the batch is allocated once, never
        // resized, and lives as long as this object, which every array holds as its base;
        // shapes and strides stay inside each buffer (header fields: offsets inside the
        // 128-byte, 8-aligned header, B × T headers).
        if !c.rgb.is_empty() {
            let a = unsafe {
                array_over::<u8>(
                    owner,
                    c.rgb.as_ptr(),
                    &[b, t, h, w, 3],
                    &[t * h * w * 3, h * w * 3, w * 3, 3, 1],
                    true,
                )?
            };
            d.set_item("rgb", a)?;
        }
        if !c.depth.is_empty() {
            let a = unsafe {
                array_over::<f32>(
                    owner,
                    c.depth.as_ptr(),
                    &[b, t, h, w],
                    &[t * h * w, h * w, w, 1],
                    true,
                )?
            };
            d.set_item("depth", a)?;
        }
        if !c.mask.is_empty() {
            let a = unsafe {
                array_over::<u8>(
                    owner,
                    c.mask.as_ptr(),
                    &[b, t, h, w],
                    &[t * h * w, h * w, w, 1],
                    true,
                )?
            };
            d.set_item("mask", a)?;
        }
        if !c.lidar.is_empty() {
            let r = LIDAR_RAYS * 3;
            let a = unsafe {
                array_over::<f32>(
                    owner,
                    c.lidar.as_ptr(),
                    &[b, t, LIDAR_RAYS, 3],
                    &[t * r, r, 3, 1],
                    true,
                )?
            };
            d.set_item("lidar", a)?;
        }
        if !c.state.is_empty() {
            let s = this.layout.state_len();
            let a = unsafe {
                array_over::<f32>(owner, c.state.as_ptr(), &[b, t, s], &[t * s, s, 1], true)?
            };
            d.set_item("state", a)?;
        }
        let valid = unsafe { array_over::<u8>(owner, c.valid.as_ptr(), &[b, t], &[t, 1], true)? };
        d.set_item("valid", valid)?;
        let words = FrameHeader::SIZE / 4;
        let f32s = c.headers.as_ptr().cast::<f32>();
        let u32s = c.headers.as_ptr().cast::<u32>();
        for (name, at, cols) in [
            ("action", field_words!(action), 2),
            ("prev_action", field_words!(prev_action), 2),
            ("pose", field_words!(pose), 3),
        ] {
            let a = unsafe {
                array_over::<f32>(
                    owner,
                    f32s.add(at),
                    &[b, t, cols],
                    &[t * words, words, 1],
                    true,
                )?
            };
            d.set_item(name, a)?;
        }
        for (name, at) in [
            ("reward", field_words!(reward)),
            ("geodesic", field_words!(geodesic)),
        ] {
            let a = unsafe {
                array_over::<f32>(owner, f32s.add(at), &[b, t], &[t * words, words], true)?
            };
            d.set_item(name, a)?;
        }
        for (name, at) in [
            ("goal", field_words!(goal_class)),
            ("step", field_words!(step)),
            ("collector_id", field_words!(collector_id)),
        ] {
            let a = unsafe {
                array_over::<u32>(owner, u32s.add(at), &[b, t], &[t * words, words], true)?
            };
            d.set_item(name, a)?;
        }
        let halves = FrameHeader::SIZE / 2;
        let flags = unsafe {
            array_over::<u16>(
                owner,
                c.headers
                    .as_ptr()
                    .cast::<u16>()
                    .add(std::mem::offset_of!(FrameHeader, flags) / 2),
                &[b, t],
                &[t * halves, halves],
                true,
            )?
        };
        d.set_item("flags", flags)?;
        let quads = FrameHeader::SIZE / 8;
        let episode = unsafe {
            array_over::<u64>(
                owner,
                c.headers
                    .as_ptr()
                    .cast::<u64>()
                    .add(std::mem::offset_of!(FrameHeader, episode_id) / 8),
                &[b, t],
                &[t * quads, quads],
                true,
            )?
        };
        d.set_item("episode_id", episode)?;
        Ok(d)
    }

    /// Where each crop came from: a list of dicts (`seq`, `collector_id`, `episode_id`,
    /// `first_step`, `len` valid steps, `ends_unroll`).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.batch
            .crops
            .iter()
            .map(|c| {
                let d = PyDict::new(py);
                d.set_item("seq", c.seq)?;
                d.set_item("collector_id", c.collector_id)?;
                d.set_item("episode_id", c.episode_id)?;
                d.set_item("first_step", c.first_step)?;
                d.set_item("len", c.len)?;
                d.set_item("ends_unroll", c.ends_unroll)?;
                Ok(d)
            })
            .collect()
    }

    /// The store's checks of every valid step (magic, layout, collector id, finite floats,
    /// goal class, checksum), and that each crop's steps are consecutive steps of one episode
    /// of one collector: a list of problems, empty when all hold.
    fn check(&self) -> Vec<String> {
        let (bs, ts) = (self.batch.batch(), self.batch.crop_len());
        let mut problems = Vec::new();
        for b in 0..bs {
            let info = self.batch.crops[b];
            for t in 0..ts {
                let i = b * ts + t;
                if self.batch.valid[i] == 0 {
                    continue;
                }
                let h = &self.batch.headers[i];
                let body = self.batch.body_of(&self.layout, b, t);
                if let Err(e) = validate_frame(&self.layout, h.collector_id, h, &body) {
                    problems.push(format!("crop {b} step {t}: {e}"));
                }
                if h.collector_id != info.collector_id
                    || h.episode_id != info.episode_id
                    || h.step != info.first_step + t as u32
                {
                    problems.push(format!(
                        "crop {b} step {t}: collector {} episode {} step {}, expected collector {} episode {} step {}",
                        h.collector_id,
                        h.episode_id,
                        h.step,
                        info.collector_id,
                        info.episode_id,
                        info.first_step + t as u32
                    ));
                }
            }
        }
        problems
    }

    /// Step `t` of crop `b` exactly as it was stored: its 128 header bytes and its body.
    fn frame_bytes(&self, b: usize, t: usize) -> PyResult<(Vec<u8>, Vec<u8>)> {
        let (bs, ts) = (self.batch.batch(), self.batch.crop_len());
        if b >= bs || t >= ts {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "step ({b}, {t}) is outside a batch of {bs} crops of {ts} steps"
            )));
        }
        let header = bytemuck::bytes_of(&self.batch.headers[b * ts + t]).to_vec();
        Ok((header, self.batch.body_of(&self.layout, b, t)))
    }
}
