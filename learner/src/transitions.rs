//! Transitions `(o, a, r, o′, done)` with weights, cut from a batch of crops and uploaded
//! once per modality.

use burn::tensor::{Device, Tensor, TensorData};
use sacnav_shared::CropBatch;
use sacnav_shared::{ActionBound, FrameFlags, MIN_CROP_LEN};

use sacnav_policy::StateInput;

/// Why a crop batch cannot become transitions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransitionError {
    /// The frame layout carries no state vector.
    #[error("the frame layout has no state vector (set layout.state)")]
    NoState,
    /// The action ranges do not fit the header's two action components.
    #[error("action ranges {0:?}: give 1 or 2 finite ranges with low < high")]
    BadBounds(Vec<ActionBound>),
    /// A crop holds no transition after its burn-in.
    #[error(
        "crops of {steps} step(s) with a burn-in of {burn_in} hold no transition: \
         a crop needs at least {MIN_CROP_LEN} steps after its burn-in"
    )]
    CropTooShort {
        /// Steps per crop.
        steps: usize,
        /// Warm-up steps.
        burn_in: usize,
    },
}

/// `N = B × T` transitions on a device: step `t` of crop `b` is row `b·T + t`; the next
/// observation of a row is the next row of its crop (the SAC update shifts the features).
///
/// A row has weight 1 when it is a real step that is not truncated and either is terminal or
/// has its next step in the same crop, else 0 (padding, the step before a truncation whose
/// next observation was never stored, the last step of a crop). An n-step target goes on
/// from a row to the next while the next has a target of its own (`cont`).
#[derive(Debug, Clone)]
pub struct Transitions<I> {
    /// Observations of every step, for the encoders.
    pub input: I,
    /// Actions scaled into [−1, 1], `[N, A]`.
    pub act: Tensor<2>,
    /// Rewards `[N, 1]`.
    pub reward: Tensor<2>,
    /// 0 for terminal steps (no bootstrap), else 1, `[N, 1]`.
    pub not_done: Tensor<2>,
    /// 1 where the next row of the crop is a real step with a target of its own (not
    /// truncated, terminal or followed by a step), else 0, `[N, 1]`.
    pub cont: Tensor<2>,
    /// Weights `[N, 1]`.
    pub weight: Tensor<2>,
    /// Sum of the weights.
    pub weight_sum: f32,
    /// Crops, `B`.
    pub batch: usize,
    /// Steps per crop, `T`.
    pub crop_len: usize,
}

impl<I> Transitions<I> {
    /// Rows, `N = B × T`.
    pub fn len(&self) -> usize {
        self.batch * self.crop_len
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Actions, rewards, episode ends and weights of `crops` on `device`, with `input` as the
    /// observations. `bounds[i]` is the range of action component `i` (the header holds the
    /// action in the environment's units; it is mapped into [−1, 1] by
    /// [`ActionBound::normalize`], the inverse of the map the policy acts through).
    pub fn with_input(
        crops: &CropBatch,
        bounds: &[ActionBound],
        input: I,
        device: &Device,
    ) -> Result<Self, TransitionError> {
        Self::with_burn_in(crops, bounds, input, device, 0)
    }

    /// The same, the first `burn_in` steps of each crop weighted 0: they only warm up a
    /// recurrent encoder (which must be told so, e.g. [`sacnav_policy::NavInput::with_burn_in`]).
    pub fn with_burn_in(
        crops: &CropBatch,
        bounds: &[ActionBound],
        input: I,
        device: &Device,
        burn_in: usize,
    ) -> Result<Self, TransitionError> {
        if bounds.is_empty() || bounds.len() > 2 || bounds.iter().any(|b| !b.is_valid()) {
            return Err(TransitionError::BadBounds(bounds.to_vec()));
        }
        let (b, t) = (crops.batch(), crops.crop_len());
        if t < burn_in + 2 {
            return Err(TransitionError::CropTooShort { steps: t, burn_in });
        }
        let n = b * t;
        let a = bounds.len();
        let mut act = Vec::with_capacity(n * a);
        let mut reward = Vec::with_capacity(n);
        let mut not_done = Vec::with_capacity(n);
        // Whether row i is a real step with a target: not truncated, and terminal or
        // followed by a real step of the same crop.
        let has_next = |i: usize| (i % t) + 1 < t && crops.valid[i + 1] == 1;
        let has_target = |i: usize| {
            let flags = crops.headers[i].flags;
            crops.valid[i] == 1
                && flags & FrameFlags::TRUNCATED == 0
                && (flags & FrameFlags::TERMINAL != 0 || has_next(i))
        };
        let mut weight = Vec::with_capacity(n);
        let mut cont = Vec::with_capacity(n);
        for i in 0..n {
            let h = &crops.headers[i];
            for (k, bound) in bounds.iter().enumerate() {
                act.push(bound.normalize(h.action[k]));
            }
            reward.push(h.reward);
            let terminal = h.flags & FrameFlags::TERMINAL != 0;
            not_done.push(if terminal { 0.0 } else { 1.0 });
            let trained = i % t >= burn_in;
            weight.push(if trained && has_target(i) { 1.0 } else { 0.0 });
            cont.push(if has_next(i) && has_target(i + 1) {
                1.0
            } else {
                0.0
            });
        }
        let weight_sum = weight.iter().sum();
        let column = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, [n, 1]), device);
        Ok(Self {
            input,
            act: Tensor::from_data(TensorData::new(act, [n, a]), device),
            reward: column(reward),
            not_done: column(not_done),
            cont: column(cont),

            weight: column(weight),
            weight_sum,
            batch: b,
            crop_len: t,
        })
    }
}

impl Transitions<StateInput> {
    /// Transitions over the state vectors of `crops` (one upload of the state buffer).
    pub fn from_crops(
        crops: &CropBatch,
        bounds: &[ActionBound],
        device: &Device,
    ) -> Result<Self, TransitionError> {
        let n = crops.batch() * crops.crop_len();
        if crops.state.is_empty() || n == 0 {
            return Err(TransitionError::NoState);
        }
        let s = crops.state.len() / n;
        let obs = Tensor::<2>::from_data(TensorData::new(crops.state.clone(), [n, s]), device);
        Self::with_input(crops, bounds, StateInput { obs }, device)
    }
}

/// Features of the next step of each row, `[B·T, F]`: row `b·T + t` gets row `b·T + t + 1`,
/// the last step of a crop gets zeros (its weight is 0 unless it is terminal, and a terminal
/// step does not bootstrap).
pub fn next_step_features(features: Tensor<2>, batch: usize, crop_len: usize) -> Tensor<2> {
    let [n, f] = features.dims();
    let device = features.device();
    let steps = features.reshape([batch, crop_len, f]);
    Tensor::cat(
        vec![
            steps.narrow(1, 1, crop_len - 1),
            Tensor::zeros([batch, 1, f], &device),
        ],
        1,
    )
    .reshape([n, f])
}
